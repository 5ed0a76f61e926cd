"""Joints read off blend weights: where a parent's weight hands over to its child's, the ring of shared points
surrounds the joint, so its centroid is the joint's centre (inside the limb, whatever the limb's thickness)."""

from __future__ import annotations

import numpy as np

MIN_SUPPORT = 1.0   # sum of w_parent * w_child over the points below which a boundary is too faint to use


def boundary_centroids(points: np.ndarray, weights: np.ndarray, parents: np.ndarray,
                       chunk: int = 131_072) -> tuple[np.ndarray, np.ndarray]:
    """Centroids (K, 3) of each bone's boundary with its parent, every point (Q, 3) counted by w_parent * w_bone
    from weights (Q, K), and the support (K,) (that product's sum; 0 for roots). Row chunks bound the memory."""
    K = weights.shape[1]
    up = np.where(parents >= 0, parents, np.arange(K))                         # roots pair with themselves...
    moment, support = np.zeros((K, 3)), np.zeros(K)
    for s in range(0, len(points), chunk):
        w = np.asarray(weights[s: s + chunk], np.float64)
        shared = w[:, up] * w                                                  # (q, K)
        moment += shared.T @ points[s: s + chunk]
        support += shared.sum(0)
    support[parents < 0] = 0.0                                                 # ...and are dropped
    return moment / np.maximum(support, 1e-12)[:, None], support


def joints_from_weights(points: np.ndarray, weights: np.ndarray, parents: np.ndarray, heads: np.ndarray,
                        read: np.ndarray) -> np.ndarray:
    """(K, 3) bone heads: for bones marked ``read`` (K,) the weight-boundary centroid where the boundary is clear
    (support >= MIN_SUPPORT), else the given head (roots, bones without weight such as mitten fingers)."""
    centres, support = boundary_centroids(points, weights, parents)
    return np.where((read & (support >= MIN_SUPPORT))[:, None], centres, heads)
