import platform

import pytest
import torch

from animatable.model import allocator, precision


def test_autocast_is_bf16_only_where_the_cpu_runs_it_natively(monkeypatch):
    a, b = torch.randn(4, 8), torch.randn(8, 3)
    for native, dtype in ((True, torch.bfloat16), (False, torch.float32)):
        monkeypatch.setattr(torch.cpu, "_is_amx_tile_supported", lambda: native)
        monkeypatch.setattr(torch.cpu, "_is_avx512_bf16_supported", lambda: False)
        with precision.autocast("cpu"):
            assert (a @ b).dtype == dtype
        with precision.autocast("cpu", enabled=False):
            assert (a @ b).dtype == torch.float32


@pytest.mark.skipif(platform.system() != "Linux" or platform.libc_ver()[0] != "glibc", reason="glibc only")
def test_glibc_takes_the_allocator_thresholds_and_serves_a_24_mb_block_from_the_heap():
    import ctypes

    assert allocator.keep_freed_memory.__wrapped__()                    # both mallopt calls accepted
    libc = ctypes.CDLL(None)
    libc.malloc.restype, libc.malloc.argtypes = ctypes.c_void_p, [ctypes.c_size_t]
    libc.sbrk.restype, libc.sbrk.argtypes = ctypes.c_void_p, [ctypes.c_ssize_t]
    libc.free.argtypes = [ctypes.c_void_p]
    block = libc.malloc(24 << 20)                                       # glibc's default: a fresh mapping above the break
    try:
        assert block < libc.sbrk(0)                                     # below the program break: the heap
    finally:
        libc.free(block)
