"""Attention that says its shapes, a feed-forward MLP, and a pre-norm block serving self- and cross-attention."""

from __future__ import annotations

import torch.nn.functional as F
from torch import Tensor, nn


class Attention(nn.Module):
    def __init__(self, dim: int, n_heads: int):
        super().__init__()
        assert dim % n_heads == 0
        self.n_heads = n_heads
        self.to_q = nn.Linear(dim, dim)
        self.to_kv = nn.Linear(dim, 2 * dim)
        self.proj = nn.Linear(dim, dim)

    def forward(self, x: Tensor, ctx: Tensor | None = None, mask: Tensor | None = None, kv: Tensor | None = None) -> Tensor:
        """Queries x (B, Q, C) attend to ctx (B, M, C) (x itself when None), or to keys and values kv (B, M, 2C)
        made already (`to_kv`); mask (Q, M) bool, True = may attend."""
        B, Q, C = x.shape
        H, D = self.n_heads, C // self.n_heads
        kv = self.to_kv(x if ctx is None else ctx) if kv is None else kv            # (B, M, 2C)
        q = self.to_q(x).view(B, Q, H, D).transpose(1, 2)                          # (B, H, Q, D)
        k, v = kv.view(B, -1, 2, H, D).permute(2, 0, 3, 1, 4)                      # 2 x (B, H, M, D)
        y = F.scaled_dot_product_attention(q, k, v, attn_mask=mask)                # (B, H, Q, D)
        return self.proj(y.transpose(1, 2).reshape(B, Q, C))                       # (B, Q, C)


class MLP(nn.Module):
    def __init__(self, dim: int, hidden: int | None = None, out: int | None = None):
        super().__init__()
        hidden = hidden or 4 * dim
        self.net = nn.Sequential(nn.Linear(dim, hidden), nn.GELU(), nn.Linear(hidden, out or dim))

    def forward(self, x: Tensor) -> Tensor:
        return self.net(x)


class Block(nn.Module):
    """x + Attn(LN(x), LN(ctx)), then x + MLP(LN(x))."""

    def __init__(self, dim: int, n_heads: int, cross: bool = False):
        super().__init__()
        self.norm_x = nn.LayerNorm(dim)
        self.norm_ctx = nn.LayerNorm(dim) if cross else None
        self.attn = Attention(dim, n_heads)
        self.norm_mlp = nn.LayerNorm(dim)
        self.mlp = MLP(dim)

    def forward(self, x: Tensor, ctx: Tensor | None = None, mask: Tensor | None = None, kv: Tensor | None = None) -> Tensor:
        """A self-attention block given ctx treats it as the whole sequence x belongs to (normalised as x is); kv
        (B, M, 2C): ctx's keys and values made already (`keys`)."""
        kv = self.keys(ctx) if kv is None and ctx is not None else kv
        x = x + self.attn(self.norm_x(x), mask=mask, kv=kv)
        return x + self.mlp(self.norm_mlp(x))

    def keys(self, ctx: Tensor) -> Tensor:
        """(B, M, 2C) the keys and values of ctx (B, M, C), per token: rows of a longer ctx are its parts' rows."""
        return self.attn.to_kv((self.norm_ctx or self.norm_x)(ctx))
