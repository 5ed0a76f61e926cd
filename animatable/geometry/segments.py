"""Points against line segments (bones): closest points and distances, vectorised over points and segments."""

from __future__ import annotations

import numpy as np


def closest_on_segments(points: np.ndarray, heads: np.ndarray, tails: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closest points (N, K, 3) on each segment to each point (N, 3), and their distances (N, K).

    Segments are heads (K, 3) -> tails (K, 3); a zero-length segment is its head.
    """
    d = tails - heads                                                       # (K, 3)
    length2 = np.einsum("kc,kc->k", d, d)                                   # (K,)
    rel = points[:, None, :] - heads[None]                                  # (N, K, 3)
    t = np.clip(np.einsum("nkc,kc->nk", rel, d) / np.where(length2 > 0, length2, 1.0), 0.0, 1.0)  # (N, K)
    t = np.where(length2 > 0, t, 0.0)
    offset = t[..., None] * d[None]                                         # (N, K, 3) head -> closest point
    rel -= offset                                                           # now closest -> point
    return heads[None] + offset, np.sqrt(np.einsum("nkc,nkc->nk", rel, rel))
