"""Shared fixtures: the capsule humanoid, the glTF-Validator, the real dev set (skipped when absent)."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("ANIMATABLE_SHARED", ROOT.parent / "shared" / "data"))
VALIDATOR_JS = ROOT / "tools" / "gltf_validate.mjs"


def _node_path() -> str | None:
    for base in filter(None, [*os.environ.get("NODE_PATH", "").split(os.pathsep), str(ROOT / ".cache/node/node_modules")]):
        if (Path(base) / "gltf-validator" / "package.json").is_file():
            return base
    return None


def validate_gltf(*paths) -> list[dict]:
    """Khronos glTF-Validator reports for the files; skips (or fails under `make test`) when it is not installed."""
    node_path = _node_path()
    if node_path is None or shutil.which("node") is None:
        if os.environ.get("ANIMATABLE_REQUIRE_VALIDATOR"):
            pytest.fail("glTF-Validator not installed although make test installs it")
        pytest.skip("glTF-Validator not installed (make test installs it)")
    out = subprocess.run(["node", str(VALIDATOR_JS), *map(str, paths)], capture_output=True, text=True, check=True,
                         env={**os.environ, "NODE_PATH": node_path})
    return [json.loads(line) for line in out.stdout.splitlines()]


def assert_valid_gltf(*paths):
    for report in validate_gltf(*paths):
        assert report["errors"] == 0, report


def shared_file(*parts) -> Path:
    path = SHARED.joinpath(*parts)
    if not path.exists():
        pytest.skip(f"dev set not present ({path})")
    return path


def shared_glob(pattern: str) -> list[Path]:
    if not SHARED.is_dir():
        pytest.skip(f"dev set not present ({SHARED})")
    return sorted(SHARED.glob(pattern))


def lying_sample(out: Path) -> Path:
    """The bundled sample lying on its back (head towards +Z), rig and normals dropped, written as a GLB at ``out``:
    an input the rig stands up by 90°."""
    from dataclasses import replace

    import numpy as np

    from animatable.geometry.rotations import axis_angle_to_matrix
    from animatable.io import read_character
    from animatable.io.gltf_export import write_glb

    src = read_character(ROOT / "samples" / "mannequin.glb")
    lay = axis_angle_to_matrix(np.array([np.pi / 2, 0, 0]))
    return write_glb(out, replace(src, vertices=src.vertices @ lay.T, normals=None, rig=None))


@pytest.fixture(scope="session")
def capsule():
    from animatable.data.capsule import capsule_humanoid

    return capsule_humanoid()


@pytest.fixture(scope="session")
def capsule_body(capsule):
    """The capsule humanoid as a `data.bodies.Body`: its mesh, skin weights and bones on the standard skeleton."""
    from animatable.data.bodies import Body
    from animatable.skeleton import load_skeleton

    mesh, rig = capsule
    return Body(vertices=mesh.vertices, faces=mesh.faces, weights=rig.weights, heads=rig.heads, tails=rig.tails,
                skeleton=load_skeleton("standard"), info={})


@pytest.fixture(scope="session")
def skeleton():
    from animatable.skeleton import load_skeleton

    return load_skeleton("standard")


def disc(radius: float, thick: float, top: float, sections: int = 32):
    """A flat trimesh cylinder, axis +Y, centred on the Y axis, its top at height ``top``."""
    import numpy as np
    import trimesh

    c = trimesh.creation.cylinder(radius=radius, height=thick, sections=sections)
    c.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    return c.apply_translation([0, top - thick / 2, 0])


def sample_on_a_disc(out: Path) -> Path:
    """The bundled sample standing on a disc (radius 0.35 of its height, 0.05 thick: one more mesh in the file),
    written as a GLB at ``out``."""
    import trimesh

    scene = trimesh.load(ROOT / "samples" / "mannequin.glb", force="scene")
    lo, hi = scene.bounds
    height = hi[1] - lo[1]
    base = disc(0.35 * height, 0.05 * height, lo[1]).apply_translation([(lo[0] + hi[0]) / 2, 0, (lo[2] + hi[2]) / 2])
    scene.add_geometry(base, node_name="base", geom_name="base")
    scene.export(out)
    return out
