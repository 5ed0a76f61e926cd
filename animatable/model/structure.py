"""Structure-aware transformer (paper §3.4): each bone token gets its parent's attribute latent, attends only to
its ancestors (and itself), and decodes head/tail positions and a pose-to-rest dual quaternion. Inference decodes
level by level (next-child-bone prediction), feeding its own predictions as parents."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import Tensor, nn

from .attention import MLP, Block
from .config import ModelConfig

N_ATTR = 14  # head (3) + tail (3) + dual quaternion (8)


class StructureAwareTransformer(nn.Module):
    def __init__(self, cfg: ModelConfig, parents, levels):
        super().__init__()
        parents = torch.as_tensor(parents, dtype=torch.long)
        K = len(parents)
        mask = torch.eye(K, dtype=torch.bool)
        for k in range(K):                                                          # ancestors, parents first
            if parents[k] >= 0:
                mask[k] |= mask[parents[k]]
        self.register_buffer("parents", parents, persistent=False)                 # (K,)
        self.register_buffer("mask", mask, persistent=False)                       # (K, K) True = may attend
        self.register_buffer("levels", torch.as_tensor(levels, dtype=torch.long), persistent=False)
        self.attr_embed = MLP(N_ATTR, cfg.dim, cfg.dim)
        self.no_parent = nn.Parameter(torch.zeros(cfg.dim))
        self.layers = nn.ModuleList(Block(cfg.dim, cfg.n_heads) for _ in range(cfg.n_bone_layers))
        self.joint_head = MLP(cfg.dim, out=6)
        self.pose_head = MLP(cfg.dim, out=8)

    def forward(self, tokens: Tensor, parent_attrs: Tensor) -> tuple[Tensor, Tensor]:
        """Bone tokens (B, K, C) and every bone's own attributes (B, K, 14) (ground truth or predictions; only the
        parents' are used) -> joints (B, K, 6) and unit dual quaternions (B, K, 8)."""
        x = tokens + self.parent_latent(parent_attrs, torch.arange(len(self.parents)))  # (B, K, C)
        for layer in self.layers:
            x = layer(x, mask=self.mask)
        joints = self.joint_head(x)                                                 # (B, K, 6)
        return joints, unit_dual_quaternion(self.pose_head(x))                      # (B, K, 8)

    @torch.no_grad()
    def decode(self, tokens: Tensor) -> tuple[Tensor, Tensor]:
        """Level-by-level inference: pass l decodes only the bones of level l, whose parents are final by then; a
        bone attends to its ancestors' and its own inputs to each layer, kept from their passes — the same answer as
        running every bone each pass, at a tenth of the work."""
        B, K, _ = tokens.shape
        out = tokens.new_zeros(B, K, N_ATTR, dtype=torch.float32)                   # (B, K, 14) final attributes
        inputs = [torch.zeros_like(tokens) for _ in self.layers]                    # each layer's input, per bone
        for level in range(int(self.levels.max()) + 1):
            idx = torch.nonzero(self.levels == level)[:, 0]                          # (k,) bones of this level
            x = tokens[:, idx] + self.parent_latent(out, idx)                       # (B, k, C)
            for layer, seen in zip(self.layers, inputs):
                seen[:, idx] = x
                x = layer(x, seen, mask=self.mask[idx])                             # ancestors and self only
            out[:, idx] = torch.cat([self.joint_head(x), unit_dual_quaternion(self.pose_head(x))], -1).to(out.dtype)
        return out[..., :6], out[..., 6:]

    def parent_latent(self, attrs: Tensor, idx: Tensor) -> Tensor:
        """(B, k, C) the latent of the parent's attributes (B, K, 14) for bones ``idx`` (k,); roots get ``no_parent``."""
        parents = self.parents[idx]
        latent = self.attr_embed(attrs[:, parents.clamp(min=0)])
        return torch.where((parents < 0)[None, :, None], self.no_parent.to(latent.dtype), latent)

def unit_dual_quaternion(raw: Tensor) -> Tensor:
    """(..., 8) raw outputs -> unit dual quaternions: real part normalised, dual part made orthogonal to it."""
    raw = raw.float()
    real = F.normalize(raw[..., :4], dim=-1)
    dual = raw[..., 4:] / raw[..., :4].norm(dim=-1, keepdim=True).clamp_min(1e-6)
    dual = dual - (real * dual).sum(-1, keepdim=True) * real
    return torch.cat([real, dual], -1)
