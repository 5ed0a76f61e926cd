"""One entry point for every input format: picks the reader from the suffix and the file's own bytes."""

from __future__ import annotations

import re
from pathlib import Path

from .errors import InputError
from .files import read_input_bytes
from .gltf import read_gltf
from .mesh import Mesh, read_trimesh
from .splats import Splats, is_splat_ply, read_points, rig_from_sidecar

MESH_SUFFIXES = {".glb", ".gltf", ".vrm", ".obj", ".ply", ".stl", ".fbx"}
POINT_SUFFIXES = {".ply", ".xyz", ".pts"}
INPUT_SUFFIXES = tuple(sorted(MESH_SUFFIXES | POINT_SUFFIXES))  # everything read_character reads


def read_character(path: str | Path, min_opacity: float = 0.0) -> Mesh | Splats:
    """A Mesh (GLB/glTF/VRM/OBJ/PLY/STL/FBX) or Splats (3DGS PLY, point cloud) from a user's file."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES | POINT_SUFFIXES:
        raise InputError(f"{path}: unknown format {suffix or '(no suffix)'} (supported: {', '.join(sorted(MESH_SUFFIXES | POINT_SUFFIXES))})")
    if suffix == ".fbx":
        from .fbx import read_fbx
        return read_fbx(path)
    data = read_input_bytes(path)
    if suffix in (".glb", ".gltf", ".vrm"):
        return read_gltf(path, data)
    if suffix == ".ply" and data[:3] != b"ply":
        raise InputError(f"{path}: not a PLY file (missing 'ply' magic)")
    if suffix in (".xyz", ".pts") or (suffix == ".ply" and (is_splat_ply(data) or not _ply_has_faces(data))):
        return rig_from_sidecar(read_points(path, data, min_opacity=min_opacity))
    return read_trimesh(path, data, suffix[1:])


def _ply_has_faces(data: bytes) -> bool:
    header = data[: data.find(b"end_header")]
    return re.search(rb"element face [1-9]", header) is not None
