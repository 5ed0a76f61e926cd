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
