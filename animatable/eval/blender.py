"""Blender's automatic weights ("With Automatic Weights", bone heat) as a baseline: run in a separate Blender
process on a rigged GLB with its own skeleton, mapped back onto our vertex order."""

from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree


def have_blender() -> bool:
    return shutil.which("blender") is not None


def blender_weights(path: Path, mesh, rig, deform: list[str]):
    """Blender's automatic weights mapped onto our vertex order, Blender's weighting seconds and its wall time."""
    with tempfile.TemporaryDirectory() as tmp:
        bones, out = Path(tmp) / "bones.json", Path(tmp) / "w.npz"
        bones.write_text(json.dumps(deform))
        start = time.perf_counter()
        run = subprocess.run(["blender", "-b", "--factory-startup", "--python", str(Path(__file__).parent / "blender_auto_weights.py"),
                              "--", str(path), str(out), str(bones)], capture_output=True, text=True, check=True, timeout=1800)
        wall = time.perf_counter() - start
        if not out.exists():                                                # Blender exits 0 when its script fails
            errors = [line for line in run.stdout.splitlines() + run.stderr.splitlines() if "Error" in line]
            raise RuntimeError(f"{path}: Blender wrote no weights ({errors[-1] if errors else 'no error printed'}; "
                               "where its Python lacks numpy: apt-get install python3-numpy)")
        data = dict(np.load(out))
        pos = data["positions"]
    # Blender may place a skinned mesh by its node transform where we (and trimesh) use the skin's frame: when the
    # extents agree, undo the shift before matching vertices by position.
    lo, hi = mesh.vertices.min(0), mesh.vertices.max(0)
    if np.allclose(np.ptp(pos, axis=0), hi - lo, rtol=1e-3):
        pos = pos + (lo + hi) / 2 - (pos.min(0) + pos.max(0)) / 2
    dist, idx = cKDTree(pos).query(mesh.vertices)
    col = [rig.names.index(n) for n in deform]
    W = np.zeros((mesh.n_verts, rig.n_joints))
    W[:, col] = data["weights"][idx]
    unmatched = float((dist > 1e-4 * np.ptp(mesh.vertices[:, 1])).mean())
    total = W.sum(1, keepdims=True)
    failed = float((total[:, 0] < 1e-9).mean())
    W = np.where(total > 0, W / np.where(total > 0, total, 1), 0)
    return W, float(data["seconds"]), wall, failed, unmatched
