"""Surface normals for meshes (area-weighted vertex normals) and point clouds (PCA of the k nearest neighbours)."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree


def vertex_normals(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(V, 3) unit vertex normals, the area-weighted sum of incident face normals; isolated vertices get +Y."""
    tri = points[faces]                                                     # (F, 3, 3)
    cross = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])          # (F, 3), length = 2 * area
    idx = faces.ravel()                                                     # (3F,) corners
    out = np.stack([np.bincount(idx, np.repeat(cross[:, c], 3), minlength=len(points)) for c in range(3)], 1)
    length = np.linalg.norm(out, axis=1, keepdims=True)
    return np.where(length > 1e-20, out / np.maximum(length, 1e-30), [0.0, 1.0, 0.0])


def point_normals(points: np.ndarray, k: int = 12) -> np.ndarray:
    """(N, 3) unit normals of a point cloud, unoriented: the least-variance direction of each k-neighbourhood."""
    k = min(k, len(points))
    _, idx = cKDTree(points).query(points, k=k)
    nbrs = points[idx] - points[idx].mean(1, keepdims=True)                 # (N, k, 3)
    cov = np.einsum("nki,nkj->nij", nbrs, nbrs)                             # (N, 3, 3)
    _, vecs = np.linalg.eigh(cov)                                           # ascending eigenvalues
    return vecs[:, :, 0]
