"""Blend weights by nearness alone: each bone's share falls with a power of its distance to the point. Too crude
to skin with by itself, it is the prior the learned weights are multiplied by (`predict.Predictor`): the network
knows which body part a point belongs to but leaks weight to bones far away; the product keeps its near bones."""

from __future__ import annotations

import numpy as np

from ..geometry.segments import segment_distances2

POWER = 3               # share ∝ distance^-POWER
FLOOR = 0.02            # the prior's least share: a far bone the network is sure of still gets through
# Both chosen on the dev set (rest, posed) and held-out synthetic characters together: powers 2-4 and floors
# 0.01-0.05 all lowered the three weight errors (benchmarks/proximity_prior.py).


def proximity_weights(points: np.ndarray, heads: np.ndarray, tails: np.ndarray, power: float = POWER) -> np.ndarray:
    """(N, K) float32 rows summing to 1 for points (N, 3) and bone segments heads -> tails (K, 3):
    distance^-power, distances clamped below at 0.1 % of the skeleton's extent."""
    dist2 = segment_distances2(points, heads, tails)                       # (N, K)
    floor = 1e-3 * np.ptp(np.concatenate([heads, tails]), axis=0).max()
    d2 = np.maximum(dist2, floor * floor)
    near = (d2.min(1, keepdims=True) / d2) ** (power / 2)                   # (N, K), <= 1
    return (near / near.sum(1, keepdims=True)).astype(np.float32)


def with_proximity(weights: np.ndarray, points: np.ndarray, heads: np.ndarray, tails: np.ndarray,
                   floor: float = FLOOR) -> np.ndarray:
    """(N, K) float32: weights (N, K) at points (N, 3) times (their proximity weights + floor), renormalised."""
    w = weights * (proximity_weights(points, heads, tails) + floor)
    return (w / np.maximum(w.sum(1, keepdims=True), 1e-12)).astype(np.float32)
