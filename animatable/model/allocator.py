"""Freed memory kept for reuse (glibc): a network pass allocates and frees dozens of 1-13 MB activations, and by
default each above glibc's mmap threshold is a fresh mapping whose pages the kernel zeroes on first touch — about a
sixth of a 10k-vertex rig's network time on 2 cores (benchmarks/allocator.py: 0.380 -> 0.316 s). Raising the mmap
and trim thresholds serves those blocks from the heap again. Elsewhere (macOS, musl, Windows) nothing changes."""

from __future__ import annotations

import ctypes
import functools

M_TRIM_THRESHOLD, M_MMAP_THRESHOLD = -1, -3     # mallopt parameters (malloc.h)
MMAP_THRESHOLD = 32 << 20                       # blocks up to 32 MB come from the heap (glibc's own dynamic ceiling)
TRIM_THRESHOLD = 1 << 30                        # free memory at the heap's top is handed back beyond 1 GB only


@functools.cache
def keep_freed_memory() -> bool:
    """Raise glibc's mmap and trim thresholds once per process; whether they were set."""
    try:
        mallopt = ctypes.CDLL(None).mallopt                                # the process's own symbols: libc's
    except (OSError, AttributeError, TypeError):
        return False
    return bool(mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD)) and bool(mallopt(M_TRIM_THRESHOLD, TRIM_THRESHOLD))
