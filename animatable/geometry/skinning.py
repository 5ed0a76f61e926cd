"""Linear blend and dual-quaternion skinning of points and Gaussian splats (torch or numpy)."""

from __future__ import annotations

import torch
from torch import Tensor

from .dual_quaternions import dq_apply, dq_from_matrix, dq_normalize
from .rotations import array_api, matrix_to_quat, nearest_rotation, quat_multiply


@array_api
def blended_affine(weights: Tensor, transforms: Tensor) -> Tensor:
    """(..., N, 3, 4) per-point blends of the affine rows of bone transforms (..., K, 4, 4) with weights (N, K):
    one matrix product over the 12 entries."""
    rows = transforms[..., :3, :].reshape(*transforms.shape[:-2], 12)      # (..., K, 12)
    return (weights.to(transforms.dtype) @ rows).reshape(*rows.shape[:-2], weights.shape[0], 3, 4)


@array_api
def linear_blend(points: Tensor, weights: Tensor, transforms: Tensor) -> Tensor:
    """Posed points (..., N, 3) from rest points (N, 3), weights (N, K) and bone transforms (..., K, 4, 4)."""
    blended = blended_affine(weights, transforms)                           # (..., N, 3, 4)
    return (blended[..., :3] @ points[..., None].to(transforms.dtype))[..., 0] + blended[..., 3]


@array_api
def blended_dual_quaternions(weights: Tensor, transforms: Tensor) -> Tensor:
    """Per-point unit dual quaternions (..., N, 8) blended from bone transforms (..., K, 4, 4), antipodality fixed."""
    dq = dq_from_matrix(transforms)                                         # (..., K, 8)
    # Flip bones into the hemisphere of each point's strongest bone so blending takes the short path.
    pivot = dq[..., weights.argmax(-1), :4]                                 # (..., N, 4)
    sign = torch.sign(torch.einsum("...nc,...kc->...nk", pivot, dq[..., :4]))  # (..., N, K)
    sign = torch.where(sign == 0, torch.ones_like(sign), sign)
    blended = torch.einsum("nk,...nk,...kc->...nc", weights.to(dq.dtype), sign, dq)  # (..., N, 8)
    return dq_normalize(blended)


@array_api
def dual_quaternion_blend(points: Tensor, weights: Tensor, transforms: Tensor) -> Tensor:
    """Posed points (..., N, 3) by dual-quaternion skinning (Kavan et al. 2007); no candy-wrapper collapse."""
    return dq_apply(blended_dual_quaternions(weights, transforms), points.to(transforms.dtype))


@array_api
def posed_splats(points: Tensor, rotations: Tensor, weights: Tensor, transforms: Tensor, method: str = "dqs"):
    """Posed splat centres (..., N, 3) and orientations (..., N, 4) (w, x, y, z).

    Each splat's covariance R S S^T R^T is turned by its blended rotation: DQS uses the blended real part,
    LBS the rotation nearest to the blended matrix, so scales are kept.
    """
    if method == "dqs":
        dq = blended_dual_quaternions(weights, transforms)
        return dq_apply(dq, points.to(dq.dtype)), quat_multiply(dq[..., :4], rotations.to(dq.dtype))
    if method != "lbs":
        raise ValueError(f"unknown skinning method {method!r} (choose 'lbs' or 'dqs')")
    blended = torch.einsum("nk,...kij->...nij", weights.to(transforms.dtype), transforms)  # (..., N, 4, 4)
    turn = matrix_to_quat(nearest_rotation(blended[..., :3, :3]))
    moved = (blended[..., :3, :3] @ points[..., None].to(blended.dtype))[..., 0] + blended[..., :3, 3]
    return moved, quat_multiply(turn, rotations.to(turn.dtype))

