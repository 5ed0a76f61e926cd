"""3D Gaussian splats (the standard 3DGS PLY) and plain point clouds: reading, rigged and posed writing.

A rigged splat file is the input PLY with every original property kept, plus ``joint_0..3`` / ``weight_0..3``
per splat, and a ``.skeleton.json`` beside it with the joints (names, parents, bind matrices, tails).
"""

from __future__ import annotations

import io as _io
import json
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from plyfile import PlyData, PlyElement, PlyParseError

from ..geometry.rotations import matrix_to_quat, quat_multiply
from ..geometry.skinning import posed_splats
from ..rigs import Rig
from .errors import InputError
from .files import write_atomic
from .mesh import Frame, axis_to_y_up, checked_vertices, guess_unit, guessed_up, unit_normals

GAUSSIAN_FIELDS = ("x", "y", "z", "opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3")
SH_C0 = 0.28209479177387814  # degree-0 spherical harmonic, maps f_dc to colour


@dataclass(frozen=True, eq=False)
class Splats:
    positions: np.ndarray               # (N, 3) float64, Y-up
    frame: Frame
    rotations: np.ndarray | None = None # (N, 4) unit quaternions (w, x, y, z); None for a plain point cloud
    scales: np.ndarray | None = None    # (N, 3) linear scales (exp of the file's log scales)
    opacities: np.ndarray | None = None # (N,) in [0, 1] (sigmoid of the file's logits)
    colors: np.ndarray | None = None    # (N, 3) in [0, 1]
    normals: np.ndarray | None = None   # (N, 3), only when the file has them
    properties: np.ndarray | None = None  # (N,) structured array of every original PLY property, for re-export
    rig: Rig | None = None

    @property
    def n_splats(self) -> int:
        return len(self.positions)

    @property
    def points(self) -> np.ndarray:
        """(N, 3) the positions that get weights: the splat centres."""
        return self.positions

    @property
    def is_gaussian(self) -> bool:
        return self.rotations is not None

    def subset(self, keep: np.ndarray) -> "Splats":
        """The splats indexed by ``keep`` (a bool mask or indices), every per-splat field with them."""
        fields = ("positions", "rotations", "scales", "opacities", "colors", "normals", "properties")
        return replace(self, **{f: getattr(self, f)[keep] for f in fields if getattr(self, f) is not None}, rig=None)


def is_splat_ply(data: bytes) -> bool:
    """True when a PLY header declares the 3DGS per-vertex properties and no faces."""
    header = data[: data.find(b"end_header")].decode("latin-1", "replace")
    props = {line.split()[-1] for line in header.splitlines() if line.startswith("property")}
    return set(GAUSSIAN_FIELDS) <= props and "element face" not in header.replace("element face 0", "")


def read_points(path: Path, data: bytes, min_opacity: float = 0.0) -> Splats:
    """Splats from a 3DGS PLY, or a plain point cloud from a vertex-only PLY or an .xyz/.pts text file.

    Splats with opacity below ``min_opacity`` (0..1) are dropped (floaters that would mislead the rigger).
    """
    if path.suffix.lower() != ".ply":
        try:
            xyz = np.loadtxt(_io.BytesIO(data), ndmin=2)[:, :3]
        except ValueError as err:
            raise InputError(f"{path}: cannot parse point cloud ({err})") from None
        return Splats(positions=checked_vertices(path, xyz), frame=Frame(str(path), "points", unit=guess_unit(xyz)))
    try:
        vertex = PlyData.read(_io.BytesIO(data))["vertex"].data
    except (PlyParseError, KeyError, ValueError, IndexError, EOFError) as err:
        raise InputError(f"{path}: corrupt PLY ({type(err).__name__}: {str(err)[:100]})") from None
    names = set(vertex.dtype.names)
    if not {"x", "y", "z"} <= names:
        raise InputError(f"{path}: PLY vertices have no x, y, z")
    gaussian = set(GAUSSIAN_FIELDS) <= names
    if gaussian and min_opacity > 0:
        vertex = vertex[_sigmoid(vertex["opacity"].astype(np.float64)) >= min_opacity]
        if len(vertex) == 0:
            raise InputError(f"{path}: no splat has opacity >= {min_opacity}")
    xyz = checked_vertices(path, np.stack([vertex[a] for a in "xyz"], 1))
    up = guessed_up(xyz)
    turn = axis_to_y_up(up)[:3, :3]
    fields = {"positions": xyz @ turn.T}
    if gaussian:
        q = np.stack([vertex[f"rot_{i}"] for i in range(4)], 1).astype(np.float64)
        q = q / np.maximum(np.linalg.norm(q, axis=1, keepdims=True), 1e-12)
        fields["rotations"] = quat_multiply(matrix_to_quat(turn)[None], q)
        fields["scales"] = np.exp(np.stack([vertex[f"scale_{i}"] for i in range(3)], 1).astype(np.float64))
        fields["opacities"] = _sigmoid(vertex["opacity"].astype(np.float64))
        if {"f_dc_0", "f_dc_1", "f_dc_2"} <= names:
            fields["colors"] = np.clip(0.5 + SH_C0 * np.stack([vertex[f"f_dc_{i}"] for i in range(3)], 1), 0, 1)
    elif {"red", "green", "blue"} <= names:
        fields["colors"] = np.stack([vertex[c] for c in ("red", "green", "blue")], 1) / 255.0
    if {"nx", "ny", "nz"} <= names:
        fields["normals"] = unit_normals(np.stack([vertex[c] for c in ("nx", "ny", "nz")], 1) @ turn.T)
    fmt = "splat-ply" if gaussian else "points-ply"
    return Splats(frame=Frame(str(path), fmt, up=up, unit=guess_unit(fields["positions"])), properties=np.array(vertex), **fields)


def _sigmoid(x: np.ndarray) -> np.ndarray:
    return 1 / (1 + np.exp(-x))


def posed(splats: Splats, rig: Rig, local: np.ndarray, method: str = "dqs") -> Splats:
    """Splats moved by the rig into the pose given by joint-local transforms (K, 4, 4): centres and orientations."""
    if splats.rotations is None:
        return replace(splats, positions=rig.deform(splats.positions, local, method))
    moved, rot = posed_splats(splats.positions, splats.rotations, rig.weights.astype(np.float64),
                              rig.skinning_transforms(local), method)
    return replace(splats, positions=moved, rotations=rot)


def splat_ply_bytes(splats: Splats, influences: int = 4) -> bytes:
    """Binary PLY of the splats in the file's own axes, original properties kept, rig weights added when rigged."""
    back = np.linalg.inv(axis_to_y_up(splats.frame.up))[:3, :3]
    base = splats.properties if splats.properties is not None else np.zeros(splats.n_splats, [(a, "f4") for a in "xyz"])
    out = base.copy()
    xyz = splats.positions @ back.T
    for i, a in enumerate("xyz"):
        out[a] = xyz[:, i]
    if splats.rotations is not None and "rot_0" in out.dtype.names:
        q = quat_multiply(matrix_to_quat(back)[None], splats.rotations)
        for i in range(4):
            out[f"rot_{i}"] = q[:, i]
    if splats.rig is not None:
        joints, weights = splats.rig.top_influences(influences)
        extra = [(f"joint_{i}", "u2") for i in range(influences)] + [(f"weight_{i}", "f4") for i in range(influences)]
        merged = np.zeros(len(out), out.dtype.descr + extra)
        for name in out.dtype.names:
            merged[name] = out[name]
        for i in range(influences):
            merged[f"joint_{i}"], merged[f"weight_{i}"] = joints[:, i], weights[:, i]
        out = merged
    buf = _io.BytesIO()
    PlyData([PlyElement.describe(out, "vertex")]).write(buf)
    return buf.getvalue()


def skeleton_json(rig: Rig, up: str = "Y") -> str:
    """The rig's joints as JSON (names, parents, bind matrices row-major, tails), in the file's axes."""
    back = np.linalg.inv(axis_to_y_up(up))
    bind = back @ rig.bind
    tails = rig.tails @ back[:3, :3].T
    return json.dumps({"joints": [{"name": n, "parent": int(p), "bind": m.tolist(), "tail": t.tolist()}
                                  for n, p, m, t in zip(rig.names, rig.parents, bind, tails)]}, indent=1)


def write_rigged_splats(path: str | Path, splats: Splats) -> tuple[Path, Path]:
    """The rigged splat PLY and its ``.skeleton.json`` sidecar, both written atomically."""
    if splats.rig is None:
        raise ValueError("splats carry no rig")
    path = Path(path)
    sidecar = path.with_suffix(".skeleton.json")
    write_atomic(sidecar, skeleton_json(splats.rig, splats.frame.up).encode())
    return write_atomic(path, splat_ply_bytes(splats)), sidecar


def rig_from_sidecar(splats: Splats) -> Splats:
    """Splats with the rig stored beside them (``joint_i``/``weight_i`` properties plus ``.skeleton.json``), if any."""
    sidecar = Path(splats.frame.path).with_suffix(".skeleton.json")
    props = splats.properties
    if props is None or "joint_0" not in props.dtype.names or not sidecar.is_file():
        return splats
    try:
        joints = json.loads(sidecar.read_text())["joints"]
        to_y = axis_to_y_up(splats.frame.up)
        bind = to_y @ np.array([j["bind"] for j in joints], np.float64)
        tails = np.array([j["tail"] for j in joints], np.float64) @ to_y[:3, :3].T
        parents = np.array([j["parent"] for j in joints])
        names = tuple(j["name"] for j in joints)
    except (KeyError, ValueError, TypeError, json.JSONDecodeError) as err:
        raise InputError(f"{sidecar}: corrupt skeleton sidecar ({type(err).__name__}: {err})") from None
    n_inf = sum(1 for n in props.dtype.names if n.startswith("joint_"))
    idx = np.stack([props[f"joint_{i}"] for i in range(n_inf)], 1).astype(int)
    w = np.stack([props[f"weight_{i}"] for i in range(n_inf)], 1).astype(np.float32)
    if idx.max() >= len(names):
        raise InputError(f"{splats.frame.path}: splat joint index {idx.max()} is past the {len(names)} joints of {sidecar.name}")
    W = np.zeros((len(props), len(names)), np.float32)
    np.add.at(W, (np.arange(len(props))[:, None].repeat(n_inf, 1), idx), w)
    keep = [n for n in props.dtype.names if not n.startswith(("joint_", "weight_"))]
    base = np.zeros(len(props), [(n, props.dtype[n]) for n in keep])
    for n in keep:
        base[n] = props[n]
    rig = Rig(names=names, parents=parents, bind=bind, tails=tails, weights=W)
    return replace(splats, rig=rig, properties=base)
