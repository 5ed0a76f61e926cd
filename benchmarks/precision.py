"""bf16 autocast against fp32 on this CPU: a (2, 4096, 192) x (192, 768) matmul, as in the encoder, and one shipped
network pass (4,096 samples, weights at them, mirrored). On CPUs with AMX bf16 is ~4x faster; without native bf16
(AVX-512 only) it is emulated and slower than fp32, which is why `model.precision` picks fp32 there.

    .venv/bin/python benchmarks/precision.py            # prints a Markdown table
"""

from __future__ import annotations

import contextlib
import platform
import time

import numpy as np
import torch

from animatable import predict
from animatable.model.precision import has_fast_bf16


def median_time(fn, repeat: int = 5) -> float:
    fn()                                                                    # warm-up
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return float(np.median(times))


def main():
    torch.set_num_threads(2)
    a, b = torch.randn(2, 4096, 192), torch.randn(192, 768)
    rng = np.random.default_rng(0)
    points, normals = rng.normal(size=(4096, 3)), np.zeros((4096, 3))
    predictor = predict.Predictor.load()
    modes = {"fp32": contextlib.nullcontext, "bf16": lambda: torch.autocast("cpu", dtype=torch.bfloat16)}
    print(f"machine: {platform.machine()}, 2 CPU cores, no GPU; native bf16 (AMX or AVX-512 BF16): {has_fast_bf16()}; "
          "command: benchmarks/precision.py\n")
    print("| precision | matmul ms | network pass ms |\n|---|---|---|")
    for name, context in modes.items():
        def matmul():
            with context():
                a @ b

        predict.autocast = context                                          # the pass under this precision
        print(f"| {name} | {1000 * median_time(matmul):.1f} | {1000 * median_time(lambda: predictor(points, normals, points)):.0f} |")


if __name__ == "__main__":
    main()
