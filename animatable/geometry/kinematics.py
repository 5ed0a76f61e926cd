"""Forward kinematics over a ``parents`` array whose parents precede their children (root -1)."""

from __future__ import annotations

import numpy as np
import torch
from torch import Tensor

from . import transforms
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


def turned_about_heads(heads: np.ndarray, parents, R: np.ndarray) -> np.ndarray:
    """(K, 4, 4) skinning transforms (rest -> posed) of a skeleton with rest heads (K, 3) and no rest rotations
    (each joint a pure offset from its parent's head), turned by joint-local rotations R (K, 3, 3) about them."""
    rest = transforms.compose(t=heads)                                      # (K, 4, 4)
    local = local_transforms(rest, parents)
    local[:, :3, :3] = R
    return global_transforms(local, parents) @ np.linalg.inv(rest)
