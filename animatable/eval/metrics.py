"""Skinning metrics: weight error against ground truth and deformation error under shared test poses."""

from __future__ import annotations

import numpy as np

from ..geometry.rotations import axis_angle_to_matrix
from ..geometry.skinning import linear_blend
from ..rigs import Rig


def weight_error(weights: np.ndarray, truth: np.ndarray) -> float:
    """Mean over vertices of 1/2 * sum_k |w - w_gt| (0 identical, 1 disjoint); both (V, K)."""
    return float(0.5 * np.abs(np.asarray(weights, np.float64) - truth).sum(1).mean())


def test_poses(rig: Rig, n: int = 3, max_degrees: float = 35.0, seed: int = 0) -> np.ndarray:
    """(n, K, 4, 4) joint-local poses: every joint turned by a random angle up to ``max_degrees`` (seeded)."""
    rng = np.random.default_rng(seed)
    axis = rng.normal(size=(n, rig.n_joints, 3))
    axis /= np.linalg.norm(axis, axis=-1, keepdims=True)
    angle = np.radians(max_degrees) * rng.random((n, rig.n_joints, 1))
    local = np.tile(rig.rest_local(), (n, 1, 1, 1))
    local[..., :3, :3] = local[..., :3, :3] @ axis_angle_to_matrix(axis * angle)
    return local


def deformation_error(rig: Rig, vertices: np.ndarray, weights: np.ndarray, truth: np.ndarray, poses: np.ndarray) -> float:
    """Mean vertex distance between the two weightings under the poses (P, K, 4, 4), in % of the character's height."""
    M = rig.skinning_transforms(poses)                                      # (P, K, 4, 4)
    a = linear_blend(vertices, np.asarray(weights, np.float64), M)
    b = linear_blend(vertices, np.asarray(truth, np.float64), M)
    height = np.ptp(vertices[:, 1])
    return float(100 * np.linalg.norm(a - b, axis=-1).mean() / height)
