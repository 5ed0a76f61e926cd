"""A rig on a character: joints (bind transforms, tails, tree), per-vertex weights, default pose and clips.

The same value serves rigs read from files (any joint names, any bone orientation) and rigs we make for a
skeleton spec (bind transforms are pure translations to the bone heads, so rest rotations are the identity).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from .geometry import kinematics, skinning, transforms
from .geometry.rotations import matrix_to_quat, quat_to_matrix
from .skeleton import Skeleton, chains_in_order, sides_from_ancestors, standard_name


@dataclass(frozen=True, eq=False)
class Clip:
    name: str
    times: np.ndarray               # (T,) seconds, increasing
    rotations: np.ndarray           # (T, K, 4) joint-local rotations (w, x, y, z)
    translations: np.ndarray        # (T, K, 3) joint-local translations

    @property
    def n_frames(self) -> int:
        return len(self.times)

    def local_matrices(self) -> np.ndarray:
        """(T, K, 4, 4) joint-local transforms per frame."""
        return transforms.compose(quat_to_matrix(self.rotations), self.translations)


@dataclass(frozen=True, eq=False)
class Rig:
    names: tuple[str, ...]          # (K,)
    parents: np.ndarray             # (K,) int, -1 root, parents before children
    bind: np.ndarray                # (K, 4, 4) joint world transforms in the bind (rest) pose
    tails: np.ndarray               # (K, 3) bone tails in the bind pose
    weights: np.ndarray             # (V, K) float32, rows sum to 1 (0 for vertices no joint moves)
    pose: np.ndarray | None = None  # (K, 4, 4) joint-local transforms of the file's default pose; None = bind pose
    clips: tuple[Clip, ...] = ()
    end_names: tuple[str, ...] = () # (K,) name of the end joint carrying each leaf bone's tail, "" for none
    humanoid: dict = field(default_factory=dict)  # joint name -> standard bone name declared by the file (VRM)

    def __post_init__(self):
        K = len(self.names)
        if self.parents.shape != (K,) or self.bind.shape != (K, 4, 4) or self.tails.shape != (K, 3):
            raise ValueError(f"rig arrays disagree with {K} joints")
        if self.weights.ndim != 2 or self.weights.shape[1] != K:
            raise ValueError(f"weights {self.weights.shape} do not have {K} columns")
        if (self.parents >= np.arange(K)).any():
            raise ValueError("rig joints must list parents before children")

    @property
    def n_joints(self) -> int:
        return len(self.names)

    @property
    def heads(self) -> np.ndarray:
        """(K, 3) joint positions (bone heads) in the bind pose."""
        return self.bind[:, :3, 3]

    def rest_local(self) -> np.ndarray:
        """(K, 4, 4) joint-local transforms of the bind pose."""
        return kinematics.local_transforms(self.bind, self.parents)

    def default_local(self) -> np.ndarray:
        """(K, 4, 4) joint-local transforms the file opens in (the bind pose when it stores none)."""
        return self.rest_local() if self.pose is None else self.pose

    def skinning_transforms(self, local: np.ndarray) -> np.ndarray:
        """(..., K, 4, 4) transforms taking bind-pose vertices to the pose given by joint-local transforms (..., K, 4, 4)."""
        return kinematics.global_transforms(local, self.parents) @ np.linalg.inv(self.bind)

    def deform(self, vertices: np.ndarray, local: np.ndarray, method: str = "lbs") -> np.ndarray:
        """Bind-pose vertices (V, 3) posed by joint-local transforms (..., K, 4, 4) -> (..., V, 3)."""
        M = self.skinning_transforms(local)
        blend = skinning.linear_blend if method == "lbs" else skinning.dual_quaternion_blend
        return blend(vertices, self.weights.astype(np.float64), M)

    def top_influences(self, k: int = 4) -> tuple[np.ndarray, np.ndarray]:
        """The k strongest joints per vertex (V, k) int and their weights (V, k), renormalised to sum to 1."""
        order = np.argsort(-self.weights, axis=1, kind="stable")[:, :k]     # (V, min(k, K))
        w = np.take_along_axis(self.weights, order, 1).astype(np.float64)
        pad = k - order.shape[1]                                            # fewer joints than slots: zero-weight slots
        order, w = np.pad(order, ((0, 0), (0, pad))), np.pad(w, ((0, 0), (0, pad)))
        total = w.sum(1, keepdims=True)
        w = np.where(total > 0, w / np.where(total > 0, total, 1), 0.0)
        return order, w

    def with_clips(self, clips) -> "Rig":
        return replace(self, clips=tuple(clips))

    def index(self, name: str) -> int:
        return self.names.index(name)

    def standard_names(self) -> list[str | None]:
        """(K,) the standard (Mixamo) bone each joint plays: declared by the file, else guessed from its name; its
        side that of its nearest sided ancestor (`skeleton.sides_from_ancestors`); the spine and fingers numbered by
        their order in the chain (`skeleton.chains_in_order`)."""
        return chains_in_order(sides_from_ancestors([self.humanoid.get(n) or standard_name(n) for n in self.names],
                                                    self.parents), self.parents, self.heads)


def rig_from_bones(skeleton: Skeleton, heads: np.ndarray, tails: np.ndarray, weights: np.ndarray,
                   pose: np.ndarray | None = None) -> Rig:
    """A Rig for a skeleton spec from bone heads (K, 3), tails (K, 3) and weights (V, K); rest rotations identity."""
    heads = np.asarray(heads, np.float64)
    bind = transforms.compose(t=heads)
    ends = tuple(skeleton.end_names[k] or (f"{skeleton.names[k]}_End" if k not in skeleton.parents else "")
                 for k in range(skeleton.n_bones))
    return Rig(names=skeleton.names, parents=skeleton.parents.copy(), bind=bind, tails=np.asarray(tails, np.float64),
               weights=np.asarray(weights, np.float32), pose=pose, end_names=ends)


def decompose(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Translations (..., 3), unit quaternions (w, x, y, z) (..., 4) and scales (..., 3) of affine transforms (..., 4, 4)."""
    A = M[..., :3, :3]
    scale = np.linalg.norm(A, axis=-2)                                      # column norms (..., 3)
    R = A / np.where(scale > 0, scale, 1)[..., None, :]
    flip = np.linalg.det(R) < 0
    scale = np.where(flip[..., None], scale * [-1, 1, 1], scale)
    R = np.where(flip[..., None, None], R * [-1, 1, 1], R)
    return M[..., :3, 3].copy(), matrix_to_quat(R), scale
