"""Decoders over the shared shape latents: blend weights at any query points, bone tokens from learnable queries."""

from __future__ import annotations

import torch
from torch import Tensor, nn

from .attention import MLP, Block
from .config import ModelConfig
from .encoder import PointEmbed


class WeightDecoder(nn.Module):
    """Per-query CrossAttn(PE(q), F) -> MLP -> K logits (paper Eq. 2), in chunks so a million vertices fit."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.embed = PointEmbed(cfg.dim, cfg.n_freqs)
        self.cross = Block(cfg.dim, cfg.n_heads, cross=True)
        self.head = MLP(cfg.dim, out=cfg.n_bones)

    def forward(self, queries: Tensor, latents: Tensor, chunk: int = 2048) -> Tensor:
        """Query points (B, Q, 3), latents (B, M, C) -> weight logits (B, Q, K)."""
        out = [self.head(self.cross(self.embed(q), latents)) for q in queries.split(chunk, dim=1)]
        return torch.cat(out, 1)


class BoneQueries(nn.Module):
    """K learnable bone queries attend to the shape latents: bone-wise shape-aware embeddings (paper Eq. 3)."""

    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.queries = nn.Parameter(torch.randn(cfg.n_bones, cfg.dim) * 0.02)     # (K, C)
        self.cross = Block(cfg.dim, cfg.n_heads, cross=True)

    def forward(self, latents: Tensor) -> Tensor:
        """Latents (B, M, C) -> bone tokens (B, K, C)."""
        q = self.queries.expand(latents.shape[0], -1, -1)                           # (B, K, C)
        return self.cross(q, latents)
