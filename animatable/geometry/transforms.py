"""Homogeneous 4x4 transforms on batches (torch or numpy, any leading shape)."""

from __future__ import annotations

import torch
from torch import Tensor

from .rotations import array_api, quat_to_matrix


@array_api
def compose(R: Tensor | None = None, t: Tensor | None = None, s: Tensor | None = None) -> Tensor:
    """Transforms (..., 4, 4) = T(t) @ R @ S(s) from rotations (..., 3, 3), translations (..., 3), scales (..., 3)."""
    ref = next(x for x in (R, t, s) if x is not None)
    lead = ref.shape[:-2] if ref is R else ref.shape[:-1]
    M = torch.eye(4, dtype=ref.dtype, device=ref.device).expand(*lead, 4, 4).clone()
    if R is not None:
        M[..., :3, :3] = R
    if s is not None:
        M[..., :3, :3] = M[..., :3, :3] * s[..., None, :]
    if t is not None:
        M[..., :3, 3] = t
    return M


@array_api
def trs_matrix(t: Tensor, q: Tensor, s: Tensor) -> Tensor:
    """Transforms (..., 4, 4) from translation (..., 3), quaternion (w, x, y, z) (..., 4) and scale (..., 3)."""
    return compose(quat_to_matrix(q), t, s)


def about(R, centre):
    """(4, 4) the rotation R (3, 3) about the point ``centre`` (3,)."""
    return compose(t=centre) @ compose(R) @ compose(t=-centre)


@array_api
def rigid_inverse(M: Tensor) -> Tensor:
    """Inverses (..., 4, 4) of rigid transforms (..., 4, 4) without a general matrix inverse."""
    Rt = M[..., :3, :3].transpose(-1, -2)
    return compose(Rt, -(Rt @ M[..., :3, 3:])[..., 0])


@array_api
def apply(M: Tensor, points: Tensor) -> Tensor:
    """Points (..., N, 3) mapped by transforms (..., 4, 4)."""
    return points @ M[..., :3, :3].transpose(-1, -2) + M[..., None, :3, 3]
