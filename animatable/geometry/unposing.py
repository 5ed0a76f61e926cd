"""From a posed skeleton to its rest pose, and posed vertices to rest vertices that skin back exactly.

Each bone's pose-to-rest transform is rigid: a rotation (predicted; an arm's then swung so it lies exactly along its
T-pose direction) about the bone's head, with heads placed down the tree so the rest skeleton stays connected.
Rest vertices invert each vertex's blended (rest -> pose) matrix, so skinning them with the same weights gives back
the input vertices to float precision — what lets a rigged file open looking exactly like its input.
"""

from __future__ import annotations

import numpy as np
import torch

from . import transforms
from .skinning import blended_affine
from .rotations import axis_angle_to_matrix, matrix_to_axis_angle, rotation_between


def axis_targets(heads: np.ndarray, parents: np.ndarray, connected: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Where each bone points, from heads alone (K, 3): the mean head of its connected children, else of all its
    children; and (K,) bool, True for leaves (no children, no target). Predicted tails are less reliable than
    heads, and the same rule on the rest template makes posed and rest directions comparable."""
    K = len(parents)
    child = parents >= 0
    weight = np.where(connected, 1.0, 1e-6)[child]                          # connected children dominate
    total = np.zeros((K, 3))
    count = np.zeros(K)
    np.add.at(total, parents[child], heads[child] * weight[:, None])
    np.add.at(count, parents[child], weight)
    leaf = count == 0
    return np.where(leaf[:, None], heads, total / np.maximum(count, 1e-12)[:, None]), leaf


def tidy_bones(heads: np.ndarray, to_rest: np.ndarray, parents: np.ndarray, connected: np.ndarray,
               rest_heads: np.ndarray, rest_tails: np.ndarray, swung: np.ndarray,
               tolerance: tuple[float, float] | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Posed tails (K, 3) and pose-to-rest rotations (K, 3, 3) made consistent with the posed heads (K, 3) and the
    rest template (rest_heads, rest_tails (K, 3)): each bone points at its children; bones marked ``swung`` (K,)
    (the arms of a T-pose) swing, after ``to_rest``, onto the template's direction; the others keep ``to_rest``, so
    a character's own stance (legs a little apart, a curved spine, a tilted head) stays as ``to_rest`` leaves it —
    or, given ``tolerance`` (degrees; for a ``to_rest`` that cannot be trusted to undo a pose), swing too by a share
    rising smoothly from 0 to 1 between its two angles off the template. A bone that does not swing turns with the
    swing of the nearest bone above it that does (the fingers with the hand's, so the hand swings as one piece). A
    leaf (head, finger tips, toes: no child to point at) turns with its parent and keeps the template's proportion
    (its own turn tore the T-pose a little more: docs/rigging.md, step 7)."""
    tails, leaf = axis_targets(heads, parents, connected)
    rest_target, _ = axis_targets(rest_heads, parents, connected)
    d = np.einsum("kij,kj->ki", to_rest, tails - heads)                    # (K, 3) directions after to_rest
    aa = matrix_to_axis_angle(swung_rotations(d, rest_target - rest_heads))  # (K, 3) the full swings
    share = swung.astype(float)
    if tolerance is not None:
        t = np.clip((np.degrees(np.linalg.norm(aa, axis=1)) - tolerance[0]) / (tolerance[1] - tolerance[0]), 0, 1)
        share = np.where(swung, 1.0, t * t * (3 - 2 * t))                  # smoothstep
    swing = axis_angle_to_matrix(aa * share[:, None])                       # (K, 3, 3) each bone's own swing
    for k in np.flatnonzero((share == 0) & (parents >= 0)):                 # parents first (K loop): a bone that does
        swing[k] = swing[parents[k]]                                        # not swing turns with the nearest one
    R = swing @ to_rest                                                     # above it that does (fingers: the hand)
    for k in np.flatnonzero(leaf & (parents >= 0)):                         # leaves follow their parent (K loop)
        p = parents[k]
        scale = np.linalg.norm(tails[p] - heads[p]) / max(np.linalg.norm(rest_target[p] - rest_heads[p]), 1e-12)
        R[k] = R[p]
        tails[k] = heads[k] + R[p].T @ (rest_tails[k] - rest_heads[k]) * scale
    return tails, R


def swung_rotations(directions: np.ndarray, rest_dirs: np.ndarray) -> np.ndarray:
    """(K, 3, 3) the smallest turns laying directions (K, 3) onto rest_dirs (K, 3); identity where either is zero."""
    ok = (np.linalg.norm(directions, axis=1) > 1e-9) & (np.linalg.norm(rest_dirs, axis=1) > 1e-9)
    turn = rotation_between(np.where(ok[:, None], directions, 1.0), np.where(ok[:, None], rest_dirs, 1.0))
    return np.where(ok[:, None, None], turn, np.eye(3))


def rest_bones(heads: np.ndarray, tails: np.ndarray, rotations: np.ndarray, parents: np.ndarray):
    """Rest heads and tails (K, 3): roots stay, each child's offset from its parent's head is turned by the parent's
    rotation, each bone by its own; parents must come before children."""
    rest = heads.copy()
    for k, p in enumerate(parents):                                         # K bones, not vertices
        if p >= 0:
            rest[k] = rest[p] + rotations[p] @ (heads[k] - heads[p])
    return rest, rest + np.einsum("kij,kj->ki", rotations, tails - heads)


def pose_to_rest(heads: np.ndarray, rest_heads: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """(K, 4, 4) rigid transforms x -> R_k (x - head_k) + rest_head_k."""
    return transforms.compose(rotations, rest_heads - np.einsum("kij,kj->ki", rotations, heads))


def agreeing_weights(points: np.ndarray, weights: np.ndarray, to_rest: np.ndarray, tolerance: float,
                     influences: int) -> np.ndarray:
    """Weights (V, K), at most ``influences`` bones per point, keeping for each point (V, 3) only the bones whose
    pose-to-rest transforms (K, 4, 4) take it
    to within ``tolerance`` of one another — of such groups the one with the most weight — renormalised. A point
    weighted to two bones that touch in the input's pose but lie apart at rest (a hand on the head, a prop held
    against a foot) would unpose to somewhere between them and tear the T-pose; it follows the stronger group
    instead. Where a point's bones agree (a bend at a joint moves it a little) its weights are unchanged."""
    used = min(influences, weights.shape[1])
    if used < 2:
        return weights
    top = torch.topk(torch.as_tensor(np.ascontiguousarray(weights)), used, dim=1).indices.numpy()  # (V, m) heaviest
    w = np.take_along_axis(weights, top, 1)                                 # (V, m)
    R, t, p = to_rest[:, :3, :3].astype(np.float32), to_rest[:, :3, 3].astype(np.float32), points.astype(np.float32)
    at_rest = np.stack([np.einsum("vij,vj->vi", R[b], p) + t[b] for b in top.T], 1)  # (V, m, 3) each bone's
    gap = at_rest[:, :, None] - at_rest[:, None]                            # (V, m, m, 3)
    near = (np.einsum("vabi,vabi->vab", gap, gap) <= tolerance ** 2) & (w[:, None, :] > 0)  # (V, m, m)
    best = (near.astype(w.dtype) @ w[:, :, None])[:, :, 0].argmax(1)        # (V,) the heaviest group's anchor
    keep = np.take_along_axis(near, best[:, None, None], 1)[:, 0] * w       # (V, m)
    out = np.zeros_like(weights)
    np.put_along_axis(out, top, keep / np.maximum(keep.sum(1, keepdims=True), 1e-12), 1)
    return out


def unposed_points(points: np.ndarray, weights: np.ndarray, to_rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rest positions (V, 3) whose linear blend skinning with ``weights`` (V, K) and the rest -> pose transforms
    inv(to_rest) (K, 4, 4) gives back ``points`` (V, 3); and each vertex's inverse blend (V, 3, 3) (its nearest
    rotation turns splat orientations; normals turn by its inverse transpose). A vertex whose blend is singular
    (opposite rotations mixed half and half) follows its strongest bone alone."""
    to_pose = transforms.rigid_inverse(to_rest)                             # (K, 4, 4) rest -> pose
    forward = blended_affine(weights.astype(np.float64), to_pose)           # (V, 3, 4) rest -> pose, per vertex
    inv, det = inverse_3x3(forward[:, :, :3])
    bad = np.abs(det) < 1e-3
    if bad.any():
        forward[bad] = to_pose[weights[bad].argmax(1), :3]
        inv[bad] = forward[bad, :, :3].transpose(0, 2, 1)                   # rigid: the inverse is the transpose
    rest = np.einsum("vij,vj->vi", inv, points - forward[:, :, 3])
    return rest, inv


def inverse_3x3(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Inverses (V, 3, 3) and determinants (V,) of matrices (V, 3, 3) by cofactors (singular rows give zeros)."""
    a0, a1, a2 = A[:, 0], A[:, 1], A[:, 2]
    cof = np.stack([np.cross(a1, a2), np.cross(a2, a0), np.cross(a0, a1)], axis=2)  # columns: inverse * det
    det = np.einsum("vi,vi->v", a0, cof[:, :, 0])
    return cof / np.where(np.abs(det) > 1e-12, det, np.inf)[:, None, None], det


def surface_edges(points: np.ndarray, faces: np.ndarray | None, rng: np.random.Generator, limit: int) -> np.ndarray:
    """(E, 2) vertex pairs that sample the surface's connections, E <= limit: the triangle edges of up to limit / 3 of
    the faces (F, 3), else (no faces: splats, point clouds) each of up to limit / 4 points (N, 3) with its 4 nearest."""
    if faces is not None and len(faces):
        if 3 * len(faces) > limit:
            faces = faces[rng.choice(len(faces), limit // 3, replace=False)]
        return np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    from scipy.spatial import cKDTree

    pick = rng.choice(len(points), min(len(points), limit // 4), replace=False)
    near = cKDTree(points).query(points[pick], 5)[1][:, 1:]                  # (P, 4) nearest others
    return np.stack([np.repeat(pick, 4), near.ravel()], 1)


def stretched_share(before: np.ndarray, after: np.ndarray, edges: np.ndarray, factor: float = 1.5) -> float:
    """Share of the total length of edges (E, 2) between points (V, 3) ``before`` whose length ``after`` (V, 3) grew
    or shrank by more than ``factor``: near 0 where unposing bends limbs at their joints, large where a misplaced
    skeleton drags the surface apart."""
    a = np.linalg.norm(before[edges[:, 0]] - before[edges[:, 1]], axis=1)
    b = np.linalg.norm(after[edges[:, 0]] - after[edges[:, 1]], axis=1)
    ok = a > 0
    off = np.abs(np.log(np.maximum(b[ok], 1e-30) / a[ok])) > np.log(factor)
    return float(a[ok][off].sum() / max(a[ok].sum(), 1e-30))
