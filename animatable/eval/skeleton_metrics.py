"""Skeleton metrics as in RigNet and the paper's Table 2: Chamfer distances between joints and bones, and bone
matching by Hungarian assignment within a tolerance. Distances are in the caller's units; divide by a scale
(the paper: the longest side of the character's bounding box) to report %."""

from __future__ import annotations

import numpy as np
from scipy.optimize import linear_sum_assignment
from scipy.spatial.distance import cdist

from ..geometry.segments import closest_on_segments

BONE_SAMPLES = 10           # points per bone for CD-B2B
MATCH_TOLERANCE = 0.05      # bone matching: joints within 5 % of the bounding box's longest side match


def chamfer(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric Chamfer distance between point sets a (N, 3) and b (M, 3): the mean of both directions' mean
    nearest-neighbour distance."""
    d = cdist(a, b)
    return float(0.5 * (d.min(1).mean() + d.min(0).mean()))


def cd_j2j(joints: np.ndarray, truth: np.ndarray) -> float:
    """CD-J2J: joints (N, 3) against ground-truth joints (M, 3)."""
    return chamfer(joints, truth)


def cd_j2b(joints: np.ndarray, bones: tuple[np.ndarray, np.ndarray], truth_joints: np.ndarray,
           truth_bones: tuple[np.ndarray, np.ndarray]) -> float:
    """CD-J2B: each side's joints (N, 3) to the other side's bone segments (heads, tails (K, 3)), both directions."""
    to_truth = closest_on_segments(joints, *truth_bones)[1].min(1).mean()
    to_pred = closest_on_segments(truth_joints, *bones)[1].min(1).mean()
    return float(0.5 * (to_truth + to_pred))


def bone_points(heads: np.ndarray, tails: np.ndarray, n: int = BONE_SAMPLES) -> np.ndarray:
    """(K * n, 3) points spaced evenly along each bone, head to tail."""
    t = np.linspace(0, 1, n)[None, :, None]
    return (heads[:, None] + t * (tails - heads)[:, None]).reshape(-1, 3)


def cd_b2b(bones: tuple[np.ndarray, np.ndarray], truth_bones: tuple[np.ndarray, np.ndarray]) -> float:
    """CD-B2B: Chamfer distance between points sampled along the bones of each side."""
    return chamfer(bone_points(*bones), bone_points(*truth_bones))


def bone_matching(joints: np.ndarray, truth: np.ndarray, tolerance: float) -> dict:
    """One-to-one matching of joints (N, 3) to ground truth (M, 3) minimising total distance (Hungarian); a pair
    counts when closer than ``tolerance``. Returns precision, recall, F1 and IoU."""
    d = cdist(joints, truth)
    rows, cols = linear_sum_assignment(d)
    hits = int((d[rows, cols] < tolerance).sum())
    precision, recall = hits / max(len(joints), 1), hits / max(len(truth), 1)
    f1 = 2 * precision * recall / max(precision + recall, 1e-12)
    return {"precision": precision, "recall": recall, "f1": f1, "iou": hits / max(len(joints) + len(truth) - hits, 1)}


def skeleton_scores(heads, tails, truth_heads, truth_tails, scale: float) -> dict:
    """Every skeleton metric in % of ``scale`` (matching tolerance MATCH_TOLERANCE x scale)."""
    pct = lambda x: 100 * x / scale
    match = bone_matching(heads, truth_heads, MATCH_TOLERANCE * scale)
    return {"cd_j2j": pct(cd_j2j(heads, truth_heads)),
            "cd_j2b": pct(cd_j2b(heads, (heads, tails), truth_heads, (truth_heads, truth_tails))),
            "cd_b2b": pct(cd_b2b((heads, tails), (truth_heads, truth_tails))), **match}
