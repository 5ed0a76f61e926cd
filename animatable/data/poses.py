"""Random plausible poses on the standard skeleton from per-joint limits, in the T-pose's world-aligned joint frames.

Limits are Euler ranges in degrees about X (pitch: bending forward/back), Y (about the vertical) and Z (in the frontal
plane), written for the left side (+X); the right side mirrors them (Y and Z angles change sign).
"""

from __future__ import annotations

import numpy as np

from ..geometry.rotations import QUARTER_TURNS, axis_angle_to_matrix, euler_to_matrix, quat_to_matrix, random_rotation
from ..skeleton import Skeleton

LIMITS = {  # bare bone name -> ((x lo, hi), (y lo, hi), (z lo, hi)) in degrees, left side
    "Hips": ((-10, 10), (-15, 15), (-8, 8)),
    "Spine": ((-15, 30), (-20, 20), (-15, 15)), "Spine1": ((-10, 20), (-15, 15), (-10, 10)),
    "Spine2": ((-10, 20), (-15, 15), (-10, 10)),
    "Neck": ((-20, 35), (-40, 40), (-20, 20)), "Head": ((-25, 30), (-40, 40), (-20, 20)),
    "Shoulder": ((-10, 10), (-15, 15), (-10, 25)),
    "Arm": ((-45, 45), (-90, 40), (-85, 45)), "ForeArm": ((-60, 60), (-140, 0), (0, 0)),
    "Hand": ((-30, 30), (-30, 30), (-60, 60)),
    "HandThumb1": ((-20, 20), (-40, 30), (-30, 20)), "HandThumb2": ((0, 0), (-40, 10), (-20, 10)),
    "HandThumb3": ((0, 0), (-50, 10), (0, 0)),
    "UpLeg": ((-100, 30), (-30, 30), (-10, 45)), "Leg": ((0, 140), (-10, 10), (0, 0)),
    "Foot": ((-30, 40), (-15, 15), (-15, 15)), "ToeBase": ((-10, 40), (0, 0), (0, 0)),
}
FINGER = {"1": ((0, 0), (-12, 12), (-90, 10)), "2": ((0, 0), (0, 0), (-100, 5)), "3": ((0, 0), (0, 0), (-80, 5))}


def joint_limits(skeleton: Skeleton) -> np.ndarray:
    """(K, 3, 2) Euler limits in radians per bone (zeros for bones without limits, e.g. ears and tails)."""
    out = np.zeros((skeleton.n_bones, 3, 2))
    for k, name in enumerate(skeleton.names):
        bare = name.split(":")[-1]
        right = bare.startswith("Right")
        base = bare.removeprefix("Left").removeprefix("Right")
        lim = LIMITS.get(base)
        if lim is None and base.startswith("Hand") and base[-1] in FINGER:
            lim = FINGER[base[-1]]
        if lim is None:
            continue
        lim = np.radians(np.array(lim, float))
        if right:
            lim[1:] = -lim[1:, ::-1]
        out[k] = lim
    return out


def random_pose(skeleton: Skeleton, rng: np.random.Generator, intensity: float | None = None,
                global_rotation: bool = False) -> np.ndarray:
    """(K, 3, 3) local rotations: every joint within its limits, scaled toward the rest pose by ``intensity``
    (random in [0, 1] when None); ``global_rotation`` adds an arbitrary rotation of the whole body (coarse stage)."""
    limits = joint_limits(skeleton)
    amount = rng.random() if intensity is None else intensity
    angles = rng.uniform(limits[..., 0], limits[..., 1]) * amount           # (K, 3)
    R = euler_to_matrix(angles, "XYZ")
    if global_rotation:
        R[0] = random_rotation(rng) @ R[0]
    return R


def whole_body_turn(rng: np.random.Generator, rotations: str = "cube") -> np.ndarray:
    """(3, 3) a rotation of the whole character for coarse-stage data: "any" uniform, or "cube" one of the 24
    quarter-turn orientations files come in (Z-up exports, facing away, upside down, lying) jittered by up to 20°."""
    if rotations == "any":
        return random_rotation(rng)
    if rotations != "cube":
        raise ValueError(f"rotations must be 'any' or 'cube', not {rotations!r}")
    jitter = tilt(rng, 20.0)                                                # drawn first, as always
    return QUARTER_TURNS[rng.integers(len(QUARTER_TURNS))] @ jitter


def tilt(rng: np.random.Generator, degrees: float, exactly: bool = False) -> np.ndarray:
    """(3, 3) a rotation about a uniformly random axis by an angle uniform in [0, degrees] (``exactly``: by degrees)."""
    axis = rng.normal(size=3)
    angle = degrees if exactly else rng.uniform(0, degrees)
    return axis_angle_to_matrix(axis / np.linalg.norm(axis) * np.radians(angle))


def mirrored_pose(skeleton: Skeleton, R: np.ndarray) -> np.ndarray:
    """(K, 3, 3) the left/right mirror image of a pose: bones swapped, each rotation reflected in the YZ plane."""
    flip = np.diag([-1.0, 1.0, 1.0])
    return flip @ R[skeleton.mirror_index()] @ flip


class PoseLibrary:
    """Frames of motion clips retargeted onto the standard T-pose template, as local rotations (P, K, 3, 3) that
    pose any T-posed body of the same skeleton (their rest rotations are all the identity)."""

    def __init__(self, motions, skeleton: Skeleton, every: int = 4):
        from ..motion import retarget
        from ..rigs import rig_from_bones

        template = rig_from_bones(skeleton, skeleton.heads, skeleton.tails, np.ones((1, skeleton.n_bones)) / skeleton.n_bones)
        frames = [quat_to_matrix(retarget(m, template, in_place=True).rotations[::every]) for m in motions]
        self.rotations = np.concatenate(frames) if frames else np.zeros((0, skeleton.n_bones, 3, 3))

    def __len__(self) -> int:
        return len(self.rotations)

    def draw(self, rng: np.random.Generator) -> np.ndarray:
        """(K, 3, 3) a random frame."""
        return self.rotations[rng.integers(len(self.rotations))].copy()
