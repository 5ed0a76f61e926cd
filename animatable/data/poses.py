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
STANCE_ARMS = (20.0, 80.0)  # degrees below horizontal the upper arms hang in a standing stance: A-pose to arms down
STANCE_REST = 0.15          # every other joint's share of its limits in a standing stance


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


def arm_bones(skeleton: Skeleton) -> list[tuple[float, int, int]]:
    """(side sign, upper arm, forearm) for the left (+1: it points +X in a T-pose) and right (-1) arms."""
    prefix = skeleton.names[0].rsplit(":", 1)[0] + ":" if ":" in skeleton.names[0] else ""
    return [(sign, skeleton.index(f"{prefix}{side}Arm"), skeleton.index(f"{prefix}{side}ForeArm"))
            for side, sign in (("Left", 1.0), ("Right", -1.0))]


def arms_below(skeleton: Skeleton, heads: np.ndarray) -> np.ndarray:
    """(2,) degrees below horizontal the upper arms (left, right) point in the frontal plane, from head to the
    forearm's head, for bone heads (K, 3) of a character standing on +Y."""
    return np.array([np.degrees(np.arctan2(heads[arm, 1] - heads[fore, 1], sign * (heads[fore, 0] - heads[arm, 0])))
                     for sign, arm, fore in arm_bones(skeleton)])


def arms_off_level(skeleton: Skeleton, heads: np.ndarray) -> float:
    """Degrees the upper arm furthest from the T-pose's horizontal (+X for the left, -X for the right) points away
    from it, from head to the forearm's head, for bone heads (K, 3) of a character standing on +Y."""
    return max(float(np.degrees(np.arccos(np.clip(sign * (heads[fore, 0] - heads[arm, 0]) / np.linalg.norm(heads[fore] - heads[arm]),
                                                  -1.0, 1.0)))) for sign, arm, fore in arm_bones(skeleton))


def lowered_arms(skeleton: Skeleton, heads: np.ndarray, below: tuple[float, float],
                 forward: tuple[float, float] = (0.0, 0.0)) -> np.ndarray:
    """(K, 3, 3) local rotations that hang the upper arms of a body with rest heads ``heads`` (K, 3) ``below``
    degrees under horizontal in the frontal plane (left, right), then swing them ``forward`` degrees; the identity
    elsewhere. Measured from where each arm points at rest, so an A-posed rest reaches the same stance."""
    R = np.tile(np.eye(3), (skeleton.n_bones, 1, 1))
    for (sign, arm, _), down, ahead, now in zip(arm_bones(skeleton), below, forward, arms_below(skeleton, heads)):
        R[arm] = euler_to_matrix(np.radians([-ahead, -sign * (down - now), 0.0]), "XZY")  # lowered, then swung
    return R


def stance_pose(skeleton: Skeleton, heads: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(K, 3, 3) local rotations of a standing stance, as characters are modelled, generated and scanned: the upper
    arms of a body with rest heads ``heads`` (K, 3) lowered to an angle drawn from STANCE_ARMS below horizontal (each
    side within 2.5° of it) and swung -5 to 15° forward (`lowered_arms`), elbows bent forward up to 25°; every other
    joint a random pose at STANCE_REST of its limits."""
    R = random_pose(skeleton, rng, intensity=STANCE_REST)
    hang = rng.uniform(*STANCE_ARMS)
    below, forward, bend = np.array([[hang + rng.uniform(-2.5, 2.5), rng.uniform(-5.0, 15.0), rng.uniform(0.0, 25.0)]
                                     for _ in range(2)]).T               # (2,) each: left, right
    arms = lowered_arms(skeleton, heads, below, forward)
    for (sign, arm, fore), angle in zip(arm_bones(skeleton), bend):
        R[arm] = arms[arm]
        R[fore] = euler_to_matrix(np.radians([0.0, -sign * angle, 0.0]), "XYZ")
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
