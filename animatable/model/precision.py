"""Mixed precision where the hardware has it: bf16 autocast on GPUs and on CPUs with native bf16 matrix units (AMX or
AVX-512 BF16), fp32 elsewhere — on an AVX-512 CPU without them bf16 is emulated: ~3.5x slower than fp32
in a matmul, 2x in a network pass (benchmarks/precision.py)."""

from __future__ import annotations

import contextlib

import torch


def has_fast_bf16(device: torch.device | str = "cpu") -> bool:
    """Whether bf16 matmuls on ``device`` run natively (GPUs; CPUs with AMX or AVX-512 BF16)."""
    if torch.device(device).type != "cpu":
        return True
    return bool(torch.cpu._is_amx_tile_supported() or torch.cpu._is_avx512_bf16_supported())


def autocast(device: torch.device | str = "cpu", enabled: bool = True):
    """bf16 autocast on ``device`` when asked for and fast there, else a no-op context."""
    device = torch.device(device)
    if not (enabled and has_fast_bf16(device)):
        return contextlib.nullcontext()
    return torch.autocast(device.type, dtype=torch.bfloat16)
