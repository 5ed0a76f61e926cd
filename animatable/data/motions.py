"""Built-in motions on the standard skeleton, made in code (no mocap licence to carry)."""

from __future__ import annotations

import numpy as np

from ..geometry.rotations import axis_angle_to_matrix, matrix_to_quat
from ..motion import Motion
from ..skeleton import Skeleton, load_skeleton


def _offsets(skeleton: Skeleton) -> np.ndarray:
    """(K, 3) rest offsets of each bone head from its parent's head (the root's is its head)."""
    par = np.maximum(skeleton.parents, 0)
    return np.where(skeleton.parents[:, None] >= 0, skeleton.heads - skeleton.heads[par], skeleton.heads)


def walk_cycle(skeleton: Skeleton | None = None, seconds: float = 2.0, fps: float = 30.0, stride_hz: float = 1.0) -> Motion:
    """A simple forward walk (+Z), arms down and swinging against the legs: two strides per second by default."""
    skeleton = skeleton or load_skeleton("standard")
    T, K = int(round(seconds * fps)), skeleton.n_bones
    phase = 2 * np.pi * stride_hz * np.arange(T) / fps                    # (T,)
    R = np.tile(np.eye(3), (T, K, 1, 1))                                    # (T, K, 3, 3) local rotations

    def turn(name, axis, angle):  # a later turn applies after (outside) the earlier ones
        if name in skeleton.names:
            k = skeleton.index(name)
            R[:, k] = axis_angle_to_matrix(np.asarray(axis, float) * np.asarray(angle)[:, None]) @ R[:, k]

    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        swing = sign * np.sin(phase)                                        # legs: + swings forward
        turn(f"mixamorig:{side}UpLeg", [1, 0, 0], -0.45 * swing)
        turn(f"mixamorig:{side}Leg", [1, 0, 0], 0.55 * np.clip(np.sin(phase * sign + np.pi / 2), 0, None) + 0.1)
        turn(f"mixamorig:{side}Foot", [1, 0, 0], -0.15 * swing)
        turn(f"mixamorig:{side}Arm", [0, 0, 1], np.full(T, -sign * 1.25))   # lower the arm from the T-pose
        turn(f"mixamorig:{side}Arm", [1, 0, 0], 0.35 * swing)               # swing opposite to the same-side leg
        turn(f"mixamorig:{side}ForeArm", [0, 1, 0], np.full(T, -sign * 0.3))  # elbows bent forward
    turn("mixamorig:Spine1", [0, 1, 0], 0.08 * np.sin(phase))
    offsets = _offsets(skeleton)
    translations = np.tile(offsets, (T, 1, 1))
    speed = 1.1 * stride_hz                                                 # metres per second
    translations[:, 0, 2] += speed * np.arange(T) / fps
    translations[:, 0, 1] += 0.02 * np.cos(2 * phase)                       # hips bob twice per cycle
    ends = {k: skeleton.tails[k] - skeleton.heads[k] for k in range(K) if k not in skeleton.parents}
    return Motion(names=skeleton.names, parents=skeleton.parents.copy(), offsets=offsets,
                  rotations=matrix_to_quat(R), translations=translations, fps=fps,
                  end_offsets=ends, name="walk")


MOTIONS = {"walk": walk_cycle}  # built-in motions by name
