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


def segment_distances2(points: np.ndarray, heads: np.ndarray, tails: np.ndarray) -> np.ndarray:
    """(N, K) float32 squared distances from points (N, 3) to segments heads -> tails (K, 3), without the
    (N, K, 3) closest points `closest_on_segments` builds: two (N, 3) x (3, K) products, in torch float32 (about 4x
    faster at 10k points and 52 bones). Coordinates are centred on the heads first, so float32 keeps its digits."""
    import torch

    o = heads.mean(0)
    p, h = (torch.as_tensor(a - o, dtype=torch.float32) for a in (points, heads))  # (N, 3), (K, 3)
    d = torch.as_tensor(tails - heads, dtype=torch.float32)                 # (K, 3)
    length2 = (d * d).sum(1)                                                # (K,)
    along = p @ d.T - (h * d).sum(1)                                        # (N, K) (p - h) . d
    t = (along / torch.where(length2 > 0, length2, 1.0)).clamp(0.0, 1.0)   # closest point's parameter
    dist2 = torch.cdist(p, h).square() - 2 * t * along + t * t * length2   # |p - h - t d|^2
    return dist2.clamp(min=0.0).numpy()
