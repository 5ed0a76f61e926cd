"""Where the network's time goes for one character (the shape and its mirror image, as `predict.Predictor` runs it):
the shape encoder over 2 x N surface samples, the bone queries, the level-by-level bone decoder, and the weight
decoder at 2 x `predict.DECODED_QUERIES` queries (2,048: what a 10k-vertex mesh decodes). Median of 9 after warm-up.

    .venv/bin/python benchmarks/network_parts.py          # writes benchmarks/results/network_parts.md
"""

from __future__ import annotations

import platform
import time

import torch

from animatable.model.precision import autocast, has_fast_bf16
from animatable.predict import DECODED_QUERIES, Predictor
from tables import write_results



def median_seconds(f, repeats: int = 9) -> float:
    f()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        f()
        times.append(time.perf_counter() - start)
    return sorted(times)[repeats // 2]


def main() -> None:
    torch.set_num_threads(2)
    model = Predictor.load().model
    cfg = model.cfg
    g = torch.Generator().manual_seed(0)
    points = torch.rand(2, cfg.n_points, 3, generator=g) * 2 - 1                  # (2, N, 3) unit frame
    normals = torch.nn.functional.normalize(torch.randn(2, cfg.n_points, 3, generator=g), dim=-1)
    idx = torch.randperm(cfg.n_points, generator=g)[: cfg.n_latents].expand(2, -1)  # (2, M)
    queries = torch.rand(2, DECODED_QUERIES, 3, generator=g) * 2 - 1              # (2, Q, 3)
    with torch.inference_mode(), autocast():
        latents = model.encoder(points, normals, idx)
        tokens = model.bones(latents)
        parts = {"shape encoder": lambda: model.encoder(points, normals, idx),
                 "bone queries": lambda: model.bones(latents),
                 "bone decoder (level by level)": lambda: model.structure.decode(tokens),
                 f"weight decoder, 2 x {DECODED_QUERIES:,} queries": lambda: model.weights(queries, latents)}
        seconds = {name: median_seconds(f) for name, f in parts.items()}
    lines = ["# Network time by part", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU; {'bf16 autocast' if has_fast_bf16() else 'fp32'}; "
             f"weights `fine_cpu.pt` (N={cfg.n_points}, M={cfg.n_latents}, C={cfg.dim}). Command: "
             "`.venv/bin/python benchmarks/network_parts.py`. Median of 9 after a warm-up; batch of 2 (the shape and its mirror image).", "",
             "| part | ms |", "|---|---|"]
    lines += [f"| {name} | {1000 * s:.0f} |" for name, s in seconds.items()]
    lines.append(f"| **total** | **{1000 * sum(seconds.values()):.0f}** |")
    write_results("network_parts", lines)


if __name__ == "__main__":
    main()
