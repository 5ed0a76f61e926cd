"""Vertex clustering on a regular grid: the cheap decimation behind huge-mesh proxies and mesh-variety data."""

from __future__ import annotations

import numpy as np


def grid_clusters(points: np.ndarray, cell: float) -> tuple[np.ndarray, np.ndarray]:
    """Cluster index (N,) of every point and the size (C,) of every cluster, one cluster per occupied grid cell."""
    g = np.floor(points / cell).astype(np.int64)
    g -= g.min(0)
    key = (g[:, 0] * (g[:, 1].max() + 1) + g[:, 1]) * (g[:, 2].max() + 1) + g[:, 2]  # one integer per cell
    _, cluster, counts = np.unique(key, return_inverse=True, return_counts=True)
    return cluster.ravel(), counts


def cluster_means(values: np.ndarray, cluster: np.ndarray, counts: np.ndarray) -> np.ndarray:
    """(C, D) mean of per-point values (N, D) over each cluster."""
    sums = [np.bincount(cluster, values[:, d], minlength=len(counts)) for d in range(values.shape[1])]
    return np.stack(sums, 1) / counts[:, None]


def nondegenerate(faces: np.ndarray) -> np.ndarray:
    """The faces (F', 3) whose three corners are distinct."""
    return faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])]


def clustered(points: np.ndarray, faces: np.ndarray, max_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """A stand-in for the mesh made of the vertices its faces (F, 3) use, clustered on a grid so that at most about
    ``max_faces`` faces remain: (C, 3) cluster means and their faces, each with its corners in the order it had, so
    that the stand-in's inside (its winding number) is the mesh's."""
    used, faces = np.unique(faces, return_inverse=True)
    points, faces = points[used], faces.reshape(-1, 3)
    tri = points[faces]
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1).sum()
    cell = np.sqrt(2 * area / max_faces)                                    # a closed surface has ~2 faces per vertex
    for _ in range(8):                                                      # grow the cell until it fits
        cluster, counts = grid_clusters(points, cell)
        small = nondegenerate(cluster[faces])
        if len(small) <= max_faces:
            break
        cell *= 1.25
    return cluster_means(points, cluster, counts), small
