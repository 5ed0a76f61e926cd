"""Built-in motions: freely licensed mocap clips shipped in `animatable/motions` (see its NOTICE.md) and a few
made in code on the standard skeleton (idle, wave, a procedural walk)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..geometry.rotations import axis_angle_to_matrix, matrix_to_quat
from ..motion import Motion
from ..skeleton import Skeleton, load_skeleton


def _offsets(skeleton: Skeleton) -> np.ndarray:
    """(K, 3) rest offsets of each bone head from its parent's head (the root's is its head)."""
    par = np.maximum(skeleton.parents, 0)
    return np.where(skeleton.parents[:, None] >= 0, skeleton.heads - skeleton.heads[par], skeleton.heads)


class _Keyframes:
    """Local rotations (T, K, 3, 3) of the standard skeleton built up by turns; a later turn applies outside."""

    def __init__(self, skeleton: Skeleton, T: int):
        self.skeleton, self.R = skeleton, np.tile(np.eye(3), (T, skeleton.n_bones, 1, 1))

    def turn(self, name: str, axis, angle) -> None:
        if f"mixamorig:{name}" in self.skeleton.names:
            k = self.skeleton.index(f"mixamorig:{name}")
            angle = np.broadcast_to(np.asarray(angle, float), (len(self.R),))
            self.R[:, k] = axis_angle_to_matrix(np.asarray(axis, float) * angle[:, None]) @ self.R[:, k]

    def motion(self, name: str, fps: float, root_path: np.ndarray | None = None) -> Motion:
        s, offsets = self.skeleton, _offsets(self.skeleton)
        translations = np.tile(offsets, (len(self.R), 1, 1))
        if root_path is not None:
            translations[:, 0] += root_path
        ends = {k: s.tails[k] - s.heads[k] for k in range(s.n_bones) if k not in s.parents}
        return Motion(names=s.names, parents=s.parents.copy(), offsets=offsets, rotations=matrix_to_quat(self.R),
                      translations=translations, fps=fps, end_offsets=ends, name=name)


def _arms_down(keys: _Keyframes, angle: float = 1.25) -> None:
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        keys.turn(f"{side}Arm", [0, 0, 1], -sign * angle)


def walk_cycle(skeleton: Skeleton | None = None, seconds: float = 2.0, fps: float = 30.0, stride_hz: float = 1.0) -> Motion:
    """A simple forward walk (+Z), arms down and swinging against the legs: two strides per second by default."""
    skeleton = skeleton or load_skeleton("standard")
    T = int(round(seconds * fps))
    phase = 2 * np.pi * stride_hz * np.arange(T) / fps                    # (T,)
    keys = _Keyframes(skeleton, T)
    _arms_down(keys)
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        swing = sign * np.sin(phase)                                        # legs: + swings forward
        keys.turn(f"{side}UpLeg", [1, 0, 0], -0.45 * swing)
        keys.turn(f"{side}Leg", [1, 0, 0], 0.55 * np.clip(np.sin(phase * sign + np.pi / 2), 0, None) + 0.1)
        keys.turn(f"{side}Foot", [1, 0, 0], -0.15 * swing)
        keys.turn(f"{side}Arm", [1, 0, 0], 0.35 * swing)                    # swing opposite to the same-side leg
        keys.turn(f"{side}ForeArm", [0, 1, 0], -sign * 0.3)                 # elbows bent forward
    keys.turn("Spine1", [0, 1, 0], 0.08 * np.sin(phase))
    path = np.zeros((T, 3))
    path[:, 2] = 1.1 * stride_hz * np.arange(T) / fps                       # metres per second forward
    path[:, 1] = 0.02 * np.cos(2 * phase)                                   # hips bob twice per cycle
    return keys.motion("walk-cycle", fps, path)


def idle(skeleton: Skeleton | None = None, seconds: float = 4.0, fps: float = 30.0) -> Motion:
    """Standing at ease: arms down, slow breathing in the chest, a slight sway and head turn."""
    skeleton = skeleton or load_skeleton("standard")
    T = int(round(seconds * fps))
    phase = 2 * np.pi * np.arange(T) / (fps * seconds)                     # one loop
    keys = _Keyframes(skeleton, T)
    _arms_down(keys, 1.3)
    for side, sign in (("Left", 1.0), ("Right", -1.0)):
        keys.turn(f"{side}ForeArm", [0, 1, 0], -sign * (0.15 + 0.03 * np.sin(phase)))
    keys.turn("Spine1", [1, 0, 0], 0.03 * np.sin(2 * phase))               # breathing
    keys.turn("Spine", [0, 0, 1], 0.025 * np.sin(phase))                    # sway
    keys.turn("Head", [0, 1, 0], 0.12 * np.sin(phase))
    path = np.zeros((T, 3))
    path[:, 0] = 0.01 * np.sin(phase)
    return keys.motion("idle", fps, path)


def wave(skeleton: Skeleton | None = None, seconds: float = 3.0, fps: float = 30.0) -> Motion:
    """The right hand raised and waving, the left arm down."""
    skeleton = skeleton or load_skeleton("standard")
    T = int(round(seconds * fps))
    t = np.arange(T) / fps
    raise_ = np.clip(t / 0.5, 0, 1)                                        # the arm comes up in half a second
    keys = _Keyframes(skeleton, T)
    keys.turn("LeftArm", [0, 0, 1], -1.3)
    keys.turn("RightArm", [0, 0, 1], -0.5 * raise_)                          # upper arm up from horizontal
    keys.turn("RightForeArm", [0, 0, 1], -1.4 * raise_ + 0.35 * raise_ * np.sin(2 * np.pi * 2 * t))  # forearm up, waving
    keys.turn("Head", [0, 1, 0], -0.15 * raise_)
    return keys.motion("wave", fps)


LIBRARY = Path(__file__).resolve().parent.parent / "motions"
CLIPS = {"walk": "one walk cycle (MASS)", "run": "one fast running stride (MASS)", "jog": "run and jog (CMU 02_03)",
         "jump": "jumps (CMU 02_04)", "dance": "dance (MASS)", "kick": "kick (MASS)", "backflip": "backflip (MASS)",
         "cartwheel": "cartwheel (MASS)", "gestures": "arm gestures, hop and turn (CMU 91_54)",
         "hop": "stand, small hop and turn (CMU 91_52)", "sit": "stand, then sit down (RobotExpressive)"}
MADE = {"idle": (idle, "standing at ease, breathing (procedural)"), "wave": (wave, "right-hand wave (procedural)"),
        "walk-cycle": (walk_cycle, "simple procedural walk")}
DESCRIPTIONS = {**CLIPS, **{name: text for name, (_, text) in MADE.items()}}


def builtin_motion(name: str) -> Motion:
    """A built-in motion by name (see `DESCRIPTIONS`)."""
    if name in MADE:
        return MADE[name][0]()
    from ..io.bvh import read_bvh

    return read_bvh(LIBRARY / f"{name}.bvh")


MOTIONS = tuple(DESCRIPTIONS)  # built-in motion names
