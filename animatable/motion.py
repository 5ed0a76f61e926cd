"""Motions (BVH-like joint animation) and retargeting them onto a rig by bone names.

Retargeting transfers world-space rotations: each rig bone turns the way its motion bone turns, after a rest-pose
alignment that takes the rig's rest bone direction onto the motion's rest bone direction (so an A-pose rig plays a
T-pose motion). Bones the motion lacks follow their parent; the hips path is scaled by the ratio of hip heights.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .geometry import kinematics, transforms
from .geometry.rotations import matrix_to_quat, quat_to_matrix, rotation_between
from .rigs import Clip, Rig
from .skeleton import chain_child_name, motion_standard_name

@dataclass(frozen=True, eq=False)
class Motion:
    names: tuple[str, ...]          # (J,)
    parents: np.ndarray             # (J,) int, -1 root, parents first
    offsets: np.ndarray             # (J, 3) rest-pose offsets from the parent
    rotations: np.ndarray           # (T, J, 4) local rotations (w, x, y, z); all identity is the rest pose
    translations: np.ndarray        # (T, J, 3) local translations (the offset unless a position channel drives it)
    fps: float
    end_offsets: dict = field(default_factory=dict)  # joint index -> (3,) End Site offset
    name: str = "motion"

    @property
    def n_frames(self) -> int:
        return len(self.rotations)

    def rest_positions(self) -> np.ndarray:
        """(J, 3) joint positions in the rest pose (all rotations identity, root at its offset)."""
        return kinematics.global_transforms(transforms.compose(t=self.offsets), self.parents)[:, :3, 3]

    def world(self) -> np.ndarray:
        """(T, J, 4, 4) joint world transforms per frame."""
        local = transforms.compose(quat_to_matrix(self.rotations), self.translations)
        return kinematics.global_transforms(local, self.parents)


def _standard_index(standard: list[str | None]) -> dict[str, int]:
    """Standard bone name -> first index that plays it."""
    out = {}
    for i, std in enumerate(standard):
        if std is not None and std not in out:
            out[std] = i
    return out


def _chain_target(std: str, present) -> str | None:
    """The first standard bone down the rest-pose chain from ``std`` that ``present`` accepts."""
    for _ in range(4):
        std = chain_child_name(std)
        if std is None or present(std):
            return std
    return None


def retarget(motion: Motion, rig: Rig, in_place: bool = False, name: str | None = None) -> Clip:
    """A clip that plays ``motion`` on ``rig``; joints are matched by standard (Mixamo) names via alias tables."""
    rig_roles = rig.standard_names()
    rig_std = _standard_index(rig_roles)
    mot_std = _standard_index([motion_standard_name(n) for n in motion.names])
    shared = [s for s in rig_std if s in mot_std]
    if "mixamorig:Hips" not in shared or len(shared) < 5:
        raise ValueError(f"motion {motion.name!r} and the rig share only {len(shared)} named bones "
                         f"({', '.join(s.split(':')[-1] for s in shared) or 'none'}); need the hips and the limbs")
    T, K = motion.n_frames, rig.n_joints
    G_m = motion.world()[..., :3, :3]                                       # (T, J, 3, 3)
    P_m = motion.rest_positions()
    B = rig.bind[:, :3, :3]
    heads = rig.heads
    delta = np.tile(np.eye(3), (T, K, 1, 1))                                # world rotation applied to each rest bone
    for k in range(K):
        std = rig_roles[k]
        if std in shared and rig_std[std] == k:
            align = np.eye(3)
            target = _chain_target(std, lambda s: s in shared) if std != "mixamorig:Hips" else None
            if target is not None:
                d_rig = heads[rig_std[target]] - heads[k]
                d_mot = P_m[mot_std[target]] - P_m[mot_std[std]]
                if np.linalg.norm(d_rig) > 1e-9 and np.linalg.norm(d_mot) > 1e-9:
                    align = rotation_between(d_rig, d_mot)
            delta[:, k] = G_m[:, mot_std[std]] @ align
        elif rig.parents[k] >= 0:
            delta[:, k] = delta[:, rig.parents[k]]
    R_world = delta @ B                                                     # (T, K, 3, 3)
    rest_local = rig.rest_local()
    hips = rig_std["mixamorig:Hips"]
    hips_path = _hips_path(motion, mot_std, rig, hips, in_place)            # (T, 3)
    world = np.zeros((T, K, 4, 4))
    local = np.zeros((T, K, 4, 4))
    for k in range(K):
        p = rig.parents[k]
        parent_world = world[:, p] if p >= 0 else np.tile(np.eye(4), (T, 1, 1))
        R_parent = parent_world[:, :3, :3]
        local_R = np.swapaxes(R_parent, -1, -2) @ R_world[:, k]
        if k == hips:
            local_t = (np.swapaxes(R_parent, -1, -2) @ (hips_path - parent_world[:, :3, 3])[..., None])[..., 0]
        else:
            local_t = np.broadcast_to(rest_local[k, :3, 3], (T, 3))
        local[:, k] = transforms.compose(local_R, local_t)
        world[:, k] = parent_world @ local[:, k]
    return Clip(name=name or motion.name, times=np.arange(T) / motion.fps,
                rotations=matrix_to_quat(local[..., :3, :3]), translations=local[..., :3, 3].copy())


def _hips_path(motion: Motion, mot_std, rig: Rig, hips: int, in_place: bool) -> np.ndarray:
    """(T, 3) world positions of the rig's hips: the motion's hips path scaled by hip height, floor to floor."""
    P = motion.world()[..., :3, 3]                                          # (T, J, 3)
    rest = motion.rest_positions()
    m_hips = mot_std["mixamorig:Hips"]
    scale = (rig.heads[hips, 1] - rig.heads[:, 1].min()) / max(rest[m_hips, 1] - rest[:, 1].min(), 1e-9)
    floor = P[..., 1].min()
    path = P[:, m_hips]
    out = np.empty_like(path)
    out[:, 1] = rig.heads[:, 1].min() + scale * (path[:, 1] - floor)
    if in_place:
        out[:, [0, 2]] = rig.heads[hips, [0, 2]]
    else:
        out[:, [0, 2]] = rig.heads[hips, [0, 2]] + scale * (path[:, [0, 2]] - path[:1, [0, 2]])
    return out
