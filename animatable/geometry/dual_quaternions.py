"""Unit dual quaternions (..., 8) = (real (w, x, y, z), dual (w, x, y, z)) for rigid transforms (paper §3.2)."""

from __future__ import annotations

import torch
from torch import Tensor

from .rotations import array_api, matrix_to_quat, quat_conjugate, quat_multiply, quat_rotate, quat_to_matrix
from .transforms import compose


@array_api
def dq_from_matrix(M: Tensor) -> Tensor:
    """Dual quaternions (..., 8) from rigid transforms (..., 4, 4)."""
    real = matrix_to_quat(M[..., :3, :3])
    t = torch.cat([torch.zeros_like(M[..., :1, 3]), M[..., :3, 3]], -1)     # (..., 4) pure quaternion
    return torch.cat([real, 0.5 * quat_multiply(t, real)], -1)


@array_api
def dq_normalize(dq: Tensor) -> Tensor:
    """Unit dual quaternions (..., 8): real part unit, dual part made orthogonal to it."""
    real, dual = dq[..., :4], dq[..., 4:]
    norm = real.norm(dim=-1, keepdim=True).clamp_min(1e-12)
    real, dual = real / norm, dual / norm
    dual = dual - (real * dual).sum(-1, keepdim=True) * real
    return torch.cat([real, dual], -1)


@array_api
def dq_translation(dq: Tensor) -> Tensor:
    """Translations (..., 3) of unit dual quaternions (..., 8)."""
    return 2 * quat_multiply(dq[..., 4:], quat_conjugate(dq[..., :4]))[..., 1:]


@array_api
def dq_to_matrix(dq: Tensor) -> Tensor:
    """Rigid transforms (..., 4, 4) from dual quaternions (..., 8) (normalised first)."""
    dq = dq_normalize(dq)
    return compose(quat_to_matrix(dq[..., :4]), dq_translation(dq))


@array_api
def dq_multiply(a: Tensor, b: Tensor) -> Tensor:
    """Composition a * b (..., 8): apply b, then a."""
    ar, ad, br, bd = a[..., :4], a[..., 4:], b[..., :4], b[..., 4:]
    return torch.cat([quat_multiply(ar, br), quat_multiply(ar, bd) + quat_multiply(ad, br)], -1)


@array_api
def dq_apply(dq: Tensor, points: Tensor) -> Tensor:
    """Points (..., 3) moved by unit dual quaternions (..., 8) (broadcast)."""
    return quat_rotate(dq[..., :4], points) + dq_translation(dq)
