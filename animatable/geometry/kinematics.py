"""Forward kinematics over a ``parents`` array whose parents precede their children (root -1)."""

from __future__ import annotations

import torch
from torch import Tensor

from .rotations import array_api


@array_api
def global_transforms(local: Tensor, parents) -> Tensor:
    """World transforms (..., K, 4, 4) from joint-local transforms (..., K, 4, 4), composed root to leaves."""
    out = [None] * len(parents)
    for k, p in enumerate(parents):
        out[k] = local[..., k, :, :] if p < 0 else out[p] @ local[..., k, :, :]
    return torch.stack(out, -3)


@array_api
def local_transforms(world: Tensor, parents) -> Tensor:
    """Joint-local transforms (..., K, 4, 4) from world transforms (..., K, 4, 4): inv(world[parent]) @ world."""
    par = torch.as_tensor([max(int(p), 0) for p in parents])
    rel = torch.linalg.solve(world[..., par, :, :], world)                 # (..., K, 4, 4)
    roots = torch.as_tensor([int(p) < 0 for p in parents])
    return torch.where(roots[:, None, None], world, rel)

