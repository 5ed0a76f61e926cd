"""Vertex clustering on a regular grid: the cheap decimation behind huge-mesh proxies and mesh-variety data; and the
faces left when vertices are dropped."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from .sampling import face_areas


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


def kept_faces(faces: np.ndarray, keep: np.ndarray) -> np.ndarray:
    """The faces (F', 3) whose three vertices ``keep`` (V,) marks, indexed into the kept vertices."""
    index = np.cumsum(keep) - 1
    return index[faces[keep[faces].all(1)]]


def nondegenerate(faces: np.ndarray) -> np.ndarray:
    """The faces (F', 3) whose three corners are distinct."""
    return faces[(faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])]


def surface_cell(points: np.ndarray, faces: np.ndarray, n: float) -> float:
    """The grid cell that would cut the faces' surface into about ``n`` squares."""
    return float(np.sqrt(face_areas(points, faces).sum() / n))


def grown_clusters(points: np.ndarray, cell: float, fits: Callable[[np.ndarray, np.ndarray], bool],
                   tries: int = 8) -> tuple[np.ndarray, np.ndarray]:
    """`grid_clusters` of the points with the cell grown 1.25x at a time (at most ``tries`` times) until
    ``fits(cluster, counts)``."""
    for _ in range(tries):
        cluster, counts = grid_clusters(points, cell)
        if fits(cluster, counts):
            break
        cell *= 1.25
    return cluster, counts


def clustered(points: np.ndarray, faces: np.ndarray, max_faces: int) -> tuple[np.ndarray, np.ndarray]:
    """A stand-in for the mesh made of the vertices its faces (F, 3) use, clustered on a grid so that at most about
    ``max_faces`` faces remain: (C, 3) cluster means and their faces, each with its corners in the order it had, so
    that the stand-in's inside (its winding number) is the mesh's."""
    used, faces = np.unique(faces, return_inverse=True)
    points, faces = points[used], faces.reshape(-1, 3)
    cell = surface_cell(points, faces, max_faces / 2)                       # a closed surface has ~2 faces per vertex
    cluster, counts = grown_clusters(points, cell, lambda c, _: len(nondegenerate(c[faces])) <= max_faces)
    return cluster_means(points, cluster, counts), nondegenerate(cluster[faces])
