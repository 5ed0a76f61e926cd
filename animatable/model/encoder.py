"""Particle-based shape encoder (paper §3.2): Fourier features, FPS latents cross-attending to all points, a
zero-initialised normal branch, self-attention over the latents."""

from __future__ import annotations

import math

import torch
from torch import Tensor, nn

from .attention import Attention, Block
from .config import ModelConfig


class PointEmbed(nn.Module):
    """Fourier features of xyz plus xyz itself, projected: (B, N, 3) -> (B, N, C)."""

    def __init__(self, dim: int, n_freqs: int):
        super().__init__()
        self.register_buffer("freqs", (2.0 ** torch.arange(n_freqs)) * math.pi, persistent=False)  # (L,)
        self.proj = nn.Linear(3 + 6 * n_freqs, dim)

    def forward(self, xyz: Tensor) -> Tensor:
        angles = xyz[..., None] * self.freqs                                        # (B, N, 3, L)
        feats = torch.cat([xyz, angles.sin().flatten(-2), angles.cos().flatten(-2)], -1)  # (B, N, 3 + 6L)
        return self.proj(feats)


class ShapeEncoder(nn.Module):
    def __init__(self, cfg: ModelConfig):
        super().__init__()
        self.embed = PointEmbed(cfg.dim, cfg.n_freqs)
        self.normal_embed = nn.Linear(3, cfg.dim)
        self.cross = Block(cfg.dim, cfg.n_heads, cross=True)
        # Geometry-aware branch: latents attend to point features that include normals; its output projection
        # starts at zero so the branch has no effect until training finds normals useful.
        self.normal_attn = Attention(cfg.dim, cfg.n_heads)
        nn.init.zeros_(self.normal_attn.proj.weight)
        nn.init.zeros_(self.normal_attn.proj.bias)
        self.layers = nn.ModuleList(Block(cfg.dim, cfg.n_heads) for _ in range(cfg.n_enc_layers))

    def forward(self, points: Tensor, normals: Tensor, latent_idx: Tensor) -> Tensor:
        """Points and normals (B, N, 3), FPS indices (B, M) -> shape latents (B, M, C)."""
        return self.latents(self.context(points, normals), latent_idx)

    def context(self, points: Tensor, normals: Tensor) -> tuple[Tensor, Tensor, Tensor]:
        """What the latents read of each point (B, N, 3) with its normal: its features (B, N, C) and the keys and
        values (B, N, 2C) of the cross block and of the normal branch. All per point, so the context of more points
        is two contexts joined along N (a second reading with hand samples keeps the first's, `predict`)."""
        feats = self.embed(points)                                                  # (B, N, C)
        return feats, self.cross.keys(feats), self.normal_attn.to_kv(feats + self.normal_embed(normals))

    def latents(self, context: tuple[Tensor, Tensor, Tensor], latent_idx: Tensor) -> Tensor:
        """Shape latents (B, M, C) from a `context` and FPS indices (B, M) into its points."""
        feats, cross_kv, normal_kv = context
        latents = torch.gather(feats, 1, latent_idx[..., None].expand(-1, -1, feats.shape[-1]))  # (B, M, C)
        x = self.cross(latents, kv=cross_kv)                                        # (B, M, C)
        x = x + self.normal_attn(x, kv=normal_kv)                                   # zero at initialisation
        for layer in self.layers:
            x = layer(x)
        return x
