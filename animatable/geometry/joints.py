"""Joints read off blend weights: where a parent's weight hands over to its child's, the ring of shared points
surrounds the joint, so its centroid is the joint's centre (inside the limb, whatever the limb's thickness)."""

from __future__ import annotations

import numpy as np

MIN_SHARE = 0.1     # a point is on a boundary where parent and child each carry at least this much of its weight
MIN_POINTS = 3      # a boundary needs at least this many such points (else: faint, scattered weight, not a joint)


def boundary_centroids(points: np.ndarray, weights: np.ndarray, parents: np.ndarray,
                       chunk: int = 131_072) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Centroids (K, 3) of each bone's boundary with its parent — the points (Q, 3) where both carry at least
    MIN_SHARE of the weight (Q, K), each counted by w_parent * w_bone —, how many points (K,) that boundary has
    (0 for roots) and its RMS radius (K,) about the centroid. Row chunks bound the memory."""
    K = weights.shape[1]
    up = np.where(parents >= 0, parents, np.arange(K))                         # roots pair with themselves...
    moment, square, total, count = np.zeros((K, 3)), np.zeros(K), np.zeros(K), np.zeros(K)
    for s in range(0, len(points), chunk):
        w = np.asarray(weights[s: s + chunk], np.float64)
        on = np.minimum(w[:, up], w) >= MIN_SHARE                              # (q, K)
        shared = np.where(on, w[:, up] * w, 0.0)
        moment += shared.T @ points[s: s + chunk]
        square += shared.T @ np.einsum("qc,qc->q", points[s: s + chunk], points[s: s + chunk])
        total += shared.sum(0)
        count += on.sum(0)
    count[parents < 0] = 0                                                     # ...and are dropped
    centres = moment / np.maximum(total, 1e-12)[:, None]
    radius = np.sqrt(np.maximum(square / np.maximum(total, 1e-12) - np.einsum("kc,kc->k", centres, centres), 0.0))
    return centres, count, radius


def joints_from_weights(points: np.ndarray, weights: np.ndarray, parents: np.ndarray, heads: np.ndarray,
                        read: np.ndarray, reach: np.ndarray) -> np.ndarray:
    """(K, 3) bone heads: for bones marked ``read`` (K,) the weight-boundary centroid where the boundary is clear
    — at least MIN_POINTS points, RMS radius within ``reach`` (K,) (e.g. the bone's length: a ring around a limb,
    not weight scattered over the body) — else the given head (roots, mitten fingers, unclear boundaries)."""
    centres, count, radius = boundary_centroids(points, weights, parents)
    return np.where((read & (count >= MIN_POINTS) & (radius <= reach))[:, None], centres, heads)
