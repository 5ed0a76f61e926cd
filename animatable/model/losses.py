"""L1 losses on weights, bones and poses, and the body priors (paper §3.4, S2.3), all respecting bone masks."""

from __future__ import annotations

import torch
from torch import Tensor

from ..geometry.dual_quaternions import dq_apply


def masked_mean(x: Tensor, mask: Tensor) -> Tensor:
    """Mean of x (B, K, ...) over entries whose bone is present (mask (B, K))."""
    m = mask.to(x.dtype).view(*mask.shape, *([1] * (x.dim() - 2)))
    return (x * m).sum() / (m.sum() * (x[0, 0].numel() if x.dim() > 2 else 1)).clamp_min(1)


def weight_loss(logits: Tensor, target: Tensor) -> Tensor:
    """L1 between predicted (softmax) and true weights (B, Q, K) (mean over queries of the summed difference), plus
    the soft cross-entropy: L1 alone barely moves near-uniform softmax outputs over 52 bones (measured: no progress
    in 500 steps), cross-entropy gives them a gradient from the start."""
    logits = logits.float()
    l1 = (logits.softmax(-1) - target).abs().sum(-1).mean()
    return l1 + (-(target * logits.log_softmax(-1)).sum(-1)).mean()


def joint_loss(joints: Tensor, heads: Tensor, tails: Tensor, mask: Tensor) -> Tensor:
    """L1 on heads and tails (B, K, 3) of present bones."""
    return masked_mean((joints - torch.cat([heads, tails], -1)).abs(), mask)


def pose_loss(dq: Tensor, target: Tensor, heads: Tensor, tails: Tensor, rest_heads: Tensor, rest_tails: Tensor,
              mask: Tensor) -> Tensor:
    """L1 on dual quaternions (sign-aligned with the target) plus the paper's indirect term: the true posed bones
    moved by the predicted pose must land on the true rest bones."""
    sign = torch.sign((dq[..., :4] * target[..., :4]).sum(-1, keepdim=True)).clamp(min=0) * 2 - 1
    direct = masked_mean((dq * sign - target).abs(), mask)
    moved = torch.cat([dq_apply(dq, heads), dq_apply(dq, tails)], -1)
    return direct + masked_mean((moved - torch.cat([rest_heads, rest_tails], -1)).abs(), mask)


def prior_loss(joints: Tensor, rest: Tensor, skeleton, mask: Tensor) -> Tensor:
    """Body priors: connected bones start at their parent's tail (posed bones); at rest, left/right bones mirror
    each other about x = 0 and bones of one limb share a direction. joints, rest: (B, K, 6)."""
    heads, tails = joints[..., :3], joints[..., 3:]
    conn = torch.as_tensor(skeleton.connected.nonzero()[0], device=joints.device)
    par = torch.as_tensor(skeleton.parents, device=joints.device)[conn]
    both = mask[:, conn] & mask[:, par]
    loss = masked_mean((heads[:, conn] - tails[:, par]).abs(), both)
    if len(skeleton.symmetry):
        left, right = (torch.as_tensor(skeleton.symmetry[:, i], device=joints.device) for i in (0, 1))
        flip = torch.tensor([-1.0, 1, 1, -1, 1, 1], device=joints.device)
        loss = loss + masked_mean((rest[:, left] - rest[:, right] * flip).abs(), mask[:, left] & mask[:, right])
    for group in skeleton.parallel:
        g = torch.as_tensor(group, device=joints.device)
        d = rest[:, g, 3:] - rest[:, g, :3]
        d = d / d.norm(dim=-1, keepdim=True).clamp_min(1e-6)                        # (B, G, 3)
        loss = loss + masked_mean((d[:, 1:] - d[:, :1]).abs(), mask[:, g[1:]] & mask[:, g[:1]])
    return loss
