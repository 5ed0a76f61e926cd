"""Points against line segments (bones): closest points and distances, vectorised over points and segments."""

from __future__ import annotations

import numpy as np


def closest_on_segments(points: np.ndarray, heads: np.ndarray, tails: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closest points (N, K, 3) on each segment to each point (N, 3), and their distances (N, K).

    Segments are heads (K, 3) -> tails (K, 3); a zero-length segment is its head.
    """
    d = tails - heads                                                       # (K, 3)
    length2 = (d * d).sum(1)                                                # (K,)
    rel = points[:, None, :] - heads[None]                                  # (N, K, 3)
    t = np.clip((rel * d).sum(-1) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)  # (N, K)
    t = np.where(length2 > 0, t, 0.0)
    closest = heads[None] + t[..., None] * d[None]                          # (N, K, 3)
    return closest, np.linalg.norm(points[:, None, :] - closest, axis=-1)

