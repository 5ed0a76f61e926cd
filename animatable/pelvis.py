"""The pelvis put back inside the body. On characters built of separate parts (robots, armour, toys) the network can
read the hips, and with them the thighs' heads, in the empty gap between the torso and the legs, where no rig puts
them: the pelvis it has learnt lies between the legs' tops, and on such a body that is air (the dev set's robot and
cyberpunk character, 6-8 % of their height low). Where the hips joint lies outside the mesh (generalised winding number
below ½, which holds for open and overlapping parts), it rises along the body's axis (hips to neck) to the first
point inside, at most MAX_LIFT of the height; a thigh's head that lies outside rises the same way, but no further
than the hips rose, so the pelvis moves as one and a thigh never climbs into the torso alone (benchmarks/pelvis.py)."""

from __future__ import annotations

import numpy as np

from .geometry.inside import winding_numbers
from .skeleton import Skeleton

MAX_LIFT = 0.15     # the farthest the hips rise, as a share of the body's length along its axis
STEPS = 61          # probes along each joint's path up (a step of 0.25 % of the height)
HIPS, NECK, THIGHS = "Hips", "Neck", ("LeftUpLeg", "RightUpLeg")


def lifted_pelvis(heads: np.ndarray, skeleton: Skeleton, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(K, 3) heads with the hips and thighs that lie outside the mesh (vertices (V, 3), faces (F, 3)) raised into
    it; the other joints, and skeletons without these bones, unchanged."""
    bare = {n.split(":")[-1]: k for k, n in enumerate(skeleton.names)}
    if not {HIPS, NECK, *THIGHS} <= bare.keys():
        return heads
    rows = [bare[HIPS]] + [bare[t] for t in THIGHS]
    axis = heads[bare[NECK]] - heads[bare[HIPS]]
    axis = axis / max(np.linalg.norm(axis), 1e-12)
    t = np.linspace(0.0, MAX_LIFT * np.ptp(vertices @ axis), STEPS)          # (S,) distances up the axis
    probes = heads[rows][:, None] + t[None, :, None] * axis                  # (3, S, 3)
    inside = np.abs(winding_numbers(vertices, faces, probes.reshape(-1, 3))).reshape(len(rows), STEPS) >= 0.5
    rise = np.where(~inside[:, 0] & inside.any(1), t[inside.argmax(1)], 0.0)  # (3,) to the first probe inside
    rise[1:] = np.where(rise[1:] <= rise[0], rise[1:], 0.0)                  # thighs no further than the hips
    out = heads.copy()
    out[rows] += rise[:, None] * axis
    return out
