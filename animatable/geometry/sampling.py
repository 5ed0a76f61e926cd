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


def nearest_blend(anchors: np.ndarray, values: np.ndarray, points: np.ndarray, k: int = 4) -> np.ndarray:
    """Values (P, C) float32 at points (P, 3) blended from the values (A, C) at their k nearest anchors (A, 3) by
    inverse distance: an anchor's own value where a point lies on it. One (P, C) array at a time, so P can be millions."""
    import torch
    from scipy.spatial import cKDTree

    dist, idx = cKDTree(anchors).query(points, k, workers=-1)                 # (P, k)
    share = 1.0 / np.maximum(dist, 1e-12)
    share = torch.as_tensor(share / share.sum(1, keepdims=True), dtype=torch.float32)
    v, idx = torch.as_tensor(np.asarray(values, np.float32)), torch.as_tensor(idx)
    out = torch.zeros(len(points), values.shape[1])
    for j in range(k):
        out.addcmul_(v.index_select(0, idx[:, j]), share[:, j, None])
    return out.numpy()


def spread_subset(n: int, m: int, seed: int = 0) -> np.ndarray:
    """Sorted indices of m of n items (all of them when n <= m), drawn at random with a fixed seed: on a mesh's
    vertices it follows the vertex density, so detailed parts keep more."""
    if n <= m:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, m, replace=False))
