"""The in-memory character (`Mesh`) and the readers for plain mesh formats (OBJ, STL, mesh PLY) via trimesh.

Vertices are world-space, Y-up, in the file's own units and position; each input primitive is one `Part`, a
contiguous, never reordered slice of the vertex and face arrays, so results map back onto the file.
"""

from __future__ import annotations

import io as _io
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..rigs import Rig
from .errors import InputError

MAX_EXTENT = 1e5     # file units; a character larger than 100 km (or 100 km in cm) is a broken file
MIN_EXTENT = 1e-6


@dataclass(frozen=True, eq=False)
class Texture:
    image: bytes                    # encoded PNG/JPEG/... bytes, kept as they came
    mime: str                       # "image/png", "image/jpeg", ...
    sampler: dict = field(default_factory=dict)  # glTF sampler fields (magFilter, minFilter, wrapS, wrapT)
    tex_coord: int = 0


@dataclass(frozen=True, eq=False)
class Material:
    name: str = ""
    base_color: tuple = (1.0, 1.0, 1.0, 1.0)
    metallic: float = 0.0
    roughness: float = 1.0
    emissive: tuple = (0.0, 0.0, 0.0)
    alpha_mode: str = "OPAQUE"
    alpha_cutoff: float | None = None
    double_sided: bool = False
    unlit: bool = False
    textures: dict = field(default_factory=dict)  # slot -> Texture; slots: baseColor, metallicRoughness, normal, occlusion, emissive


@dataclass(frozen=True)
class Part:
    name: str
    vertex_start: int
    n_verts: int
    face_start: int
    n_faces: int                    # 0 for a point primitive
    material: int = -1              # index into Mesh.materials, -1 for none


@dataclass(frozen=True)
class Frame:
    """Where the file's coordinates came from, so outputs land back in the input's frame."""
    path: str
    format: str                     # "glb", "gltf", "vrm", "obj", "stl", "ply", "fbx", "splat-ply", "points-ply"
    up: str = "Y"                   # the file's up axis; vertices here are always Y-up
    unit: str = "unknown"           # "m" for glTF, a guess otherwise ("cm" when the height is 20..500 units)
    facing: str = "+Z"              # the way the file's character faces: glTF's +Z; VRM 0.x avatars face -Z

    @property
    def to_file(self) -> np.ndarray:
        """(4, 4) transform from our Y-up coordinates back to the file's axes."""
        return np.linalg.inv(axis_to_y_up(self.up))


@dataclass(frozen=True, eq=False)
class Mesh:
    vertices: np.ndarray            # (V, 3) float64, world space, Y-up
    faces: np.ndarray               # (F, 3) int64, indices into vertices
    parts: tuple[Part, ...]
    frame: Frame
    normals: np.ndarray | None = None   # (V, 3) float64, unit
    uvs: np.ndarray | None = None       # (V, 2) float64, glTF convention (origin top-left)
    colors: np.ndarray | None = None    # (V, 4) float64 in [0, 1]
    materials: tuple[Material, ...] = ()
    rig: Rig | None = None              # the skin the file already carries, if any

    @property
    def n_verts(self) -> int:
        return len(self.vertices)

    @property
    def points(self) -> np.ndarray:
        """(V, 3) the positions that get weights: the vertices."""
        return self.vertices

    def with_rig(self, rig: Rig | None) -> "Mesh":
        return replace(self, rig=rig)

    @classmethod
    def one_part(cls, vertices: np.ndarray, faces: np.ndarray, frame: Frame, name: str = "body", **fields) -> "Mesh":
        """A Mesh whose vertices and faces (none for points) are all one part, named ``name``, with the first of
        ``materials`` where given."""
        part = Part(name, 0, len(vertices), 0, len(faces), 0 if fields.get("materials") else -1)
        return cls(vertices=vertices, faces=faces, parts=(part,), frame=frame, **fields)


def axis_to_y_up(up: str) -> np.ndarray:
    """(4, 4) rotation taking a file with the given up axis ("Y" or "Z") into Y-up (+Z up -> +Y up, -Y fwd -> +Z)."""
    M = np.eye(4)
    if up == "Z":
        M[:3, :3] = [[1, 0, 0], [0, 0, 1], [0, -1, 0]]
    elif up != "Y":
        raise ValueError(f"unknown up axis {up!r}")
    return M


def guess_unit(vertices: np.ndarray) -> str:
    """"m" or "cm" from a humanoid's height, "unknown" when neither fits."""
    height = np.ptp(vertices[:, 1]) if len(vertices) else 0.0
    return "m" if 0.2 <= height <= 5 else "cm" if 20 <= height <= 500 else "unknown"


def checked_vertices(path, vertices: np.ndarray) -> np.ndarray:
    """The vertices as float64, or an InputError for NaN/Inf, no vertices or an absurd size."""
    vertices = np.asarray(vertices, np.float64)
    if vertices.ndim != 2 or vertices.shape[1] != 3 or len(vertices) == 0:
        raise InputError(f"{path}: no vertices")
    bad = ~np.isfinite(vertices).all(1)
    if bad.any():
        raise InputError(f"{path}: {bad.sum()} vertices have NaN or infinite coordinates")
    extent = np.ptp(vertices, axis=0).max()
    if not MIN_EXTENT <= extent <= MAX_EXTENT:
        raise InputError(f"{path}: absurd size (largest extent {extent:.3g} file units)")
    return vertices


def unit_normals(normals: np.ndarray | None) -> np.ndarray | None:
    """Normals (V, 3) scaled to unit length; zero or non-finite ones become +Y."""
    if normals is None:
        return None
    normals = np.nan_to_num(np.asarray(normals, np.float64))
    length = np.linalg.norm(normals, axis=1, keepdims=True)
    return np.where(length > 1e-12, normals / np.maximum(length, 1e-12), [0.0, 1.0, 0.0])


def read_trimesh(path: Path, data: bytes, fmt: str) -> Mesh:
    """OBJ, STL or mesh-PLY through trimesh, one Part per geometry, textures kept as PNG."""
    import trimesh

    try:
        scene = trimesh.load(_io.BytesIO(data), file_type=fmt, force="scene", process=False,
                             resolver=trimesh.resolvers.FilePathResolver(str(path)))
    except Exception as err:  # trimesh raises many types on a corrupt file
        raise InputError(f"{path}: cannot parse as {fmt.upper()} ({str(err).splitlines()[0][:120] or type(err).__name__})") from None
    geoms = [(name, g) for name, g in scene.geometry.items() if isinstance(g, trimesh.Trimesh)]
    if not geoms:
        raise InputError(f"{path}: mesh has no faces")
    up = "Z" if fmt in ("stl", "ply") and _looks_z_up(geoms) else "Y"
    to_y = axis_to_y_up(up)
    verts, faces, norms, uvs, parts, materials = [], [], [], [], [], []
    nv = nf = 0
    for name, g in geoms:
        world = to_y @ _node_world(scene, name)
        v = np.asarray(g.vertices, np.float64) @ world[:3, :3].T + world[:3, 3]
        f = np.asarray(g.faces, np.int64)
        verts.append(v)
        faces.append(f + nv)
        norms.append(np.asarray(g.vertex_normals) @ np.linalg.inv(world[:3, :3]))
        uv = getattr(g.visual, "uv", None)
        uvs.append(None if uv is None or len(uv) != len(v) else np.c_[uv[:, 0], 1 - uv[:, 1]])
        material = _material_from_trimesh(getattr(g.visual, "material", None))
        parts.append(Part(str(name), nv, len(v), nf, len(f), len(materials) if material else -1))
        if material:
            materials.append(material)
        nv, nf = nv + len(v), nf + len(f)
    vertices = checked_vertices(path, np.concatenate(verts))
    faces = np.concatenate(faces)
    if len(faces) == 0:
        raise InputError(f"{path}: mesh has no faces")
    all_uv = None if any(u is None for u in uvs) else np.concatenate(uvs)
    return Mesh(vertices=vertices, faces=faces, parts=tuple(parts), normals=unit_normals(np.concatenate(norms)),
                uvs=all_uv, materials=tuple(materials),
                frame=Frame(str(path), fmt, up=up, unit=guess_unit(vertices)))


def _node_world(scene, geom_name) -> np.ndarray:
    for node in scene.graph.nodes_geometry:
        matrix, name = scene.graph[node]
        if name == geom_name:
            return np.asarray(matrix, np.float64)
    return np.eye(4)


def _looks_z_up(geoms) -> bool:
    """STL and PLY carry no up axis (`guessed_up`)."""
    sizes = np.cumsum([0] + [len(g.vertices) for _, g in geoms[:-1]])
    faces = np.concatenate([np.asarray(g.faces, np.int64) + n for (_, g), n in zip(geoms, sizes)])
    return guessed_up(np.concatenate([np.asarray(g.vertices, np.float64) for _, g in geoms]), faces) == "Z"


def guessed_up(points: np.ndarray, faces: np.ndarray | None = None) -> str:
    """The up axis, "Y" or "Z", of a file that carries none (STL, PLY): the axis a ground or base lies across with
    a figure standing on it (`geometry.pedestal`; a capture's floor is often wider than the figure is tall), Y
    first; else Z where the points reach over 1.1 times as far along Z as along Y (a humanoid stands taller than it
    is deep)."""
    from ..geometry.pedestal import pedestal, point_pedestal

    for up in ("Y", "Z"):
        p = points @ axis_to_y_up(up)[:3, :3].T
        if (pedestal(p, faces) if faces is not None and len(faces) else point_pedestal(p)).any():
            return up
    ext = np.ptp(points, axis=0)
    return "Z" if ext[2] > 1.1 * ext[1] else "Y"


def _material_from_trimesh(mat) -> Material | None:
    if mat is None:
        return None
    try:
        pbr = mat.to_pbr() if hasattr(mat, "to_pbr") else mat
    except Exception:
        return None
    color = np.asarray(pbr.baseColorFactor if pbr.baseColorFactor is not None else [255] * 4, float)
    color = color / 255.0 if color.max() > 1 else color
    textures = {}
    image = getattr(pbr, "baseColorTexture", None)
    if image is not None:
        buf = _io.BytesIO()
        image.save(buf, format="PNG")
        textures["baseColor"] = Texture(buf.getvalue(), "image/png")
    return Material(name=str(getattr(mat, "name", "") or ""), base_color=tuple(float(c) for c in color),
                    metallic=float(pbr.metallicFactor or 0.0), roughness=float(pbr.roughnessFactor if pbr.roughnessFactor is not None else 1.0),
                    textures=textures)
