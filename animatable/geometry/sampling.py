"""Area-weighted surface sampling on triangle meshes, with the barycentric coordinates to carry attributes along."""

from __future__ import annotations

import numpy as np


def face_areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F,) triangle areas."""
    tri = vertices[faces]                                                   # (F, 3, 3)
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


def sample_surface(vertices: np.ndarray, faces: np.ndarray, n: int, rng: np.random.Generator,
                   areas: np.ndarray | None = None):
    """Points (n, 3) uniform over the surface, their faces (n,) and barycentric coordinates (n, 3).

    Faces are picked by cumulative area (searchsorted), and the unit square folds into the triangle; pass ``areas``
    (F,) when they are already known.
    """
    area = face_areas(vertices, faces) if areas is None else areas
    cum = np.cumsum(area)
    face = np.minimum(np.searchsorted(cum, rng.random(n) * cum[-1], side="right"), len(faces) - 1)
    u, v = rng.random(n), rng.random(n)
    fold = u + v > 1
    u, v = np.where(fold, 1 - u, u), np.where(fold, 1 - v, v)
    bary = np.stack([1 - u - v, u, v], 1)                                   # (n, 3)
    points = np.einsum("nc,ncd->nd", bary, vertices[faces[face]])          # (n, 3)
    return points, face, bary


def face_normals(vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(F, 3) unit face normals (zero-area faces give +Y) and (F,) face areas, from one cross product."""
    tri = vertices[faces]
    n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(n, axis=1, keepdims=True)
    return np.where(length > 1e-20, n / np.maximum(length, 1e-30), [0.0, 1.0, 0.0]), 0.5 * length[:, 0]


def interpolate(values: np.ndarray, faces: np.ndarray, face: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """Per-vertex values (V, C) at sampled points given their faces (n,) and barycentric coordinates (n, 3) -> (n, C)."""
    return np.einsum("nc,ncd->nd", bary, values[faces[face]])


def spacing(tree, points: np.ndarray, n: int = 4096) -> float:
    """Median distance from a point to its nearest neighbour, over the first ``n`` of ``points`` (N, 3), with
    ``tree`` a scipy cKDTree built on them."""
    return float(np.median(tree.query(points[:n], k=2)[0][:, 1]))
