"""How many queries the weight decoder must decode (`predict.DECODED_QUERIES`): weights decoded at a seeded random
subset of the queries (each with its mirror image) and blended by inverse distance from the 4 nearest at the rest,
against decoding every query — weight error on held-out synthetic characters at 24,000 surface points each, and on
the dev set's humanoids (rest and posed, their own vertices) where ``../shared`` is present.

    .venv/bin/python benchmarks/weight_queries.py --synthetic 12      # writes benchmarks/results/weight_queries.md
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

import animatable.predict as predict
from animatable.data.batches import sample_pool
from animatable.model.precision import has_fast_bf16
from tables import DEV_SET, write_results

BUDGETS = (None, 16384, 8192, 4096, 2048)          # None: every query decoded
N_QUERIES = 24_000


def synthetic_error(predictor, samples) -> tuple[float, float]:
    """Mean weight error over the samples and mean seconds per sample."""
    from animatable.eval.metrics import weight_error

    errors, start = [], time.perf_counter()
    for smp in samples:
        p = predictor(smp["points"].astype(np.float64), smp["normals"].astype(np.float64), smp["query_points"].astype(np.float64),
                      pool=sample_pool(smp))
        errors.append(weight_error(p.weights, smp["query_weights"]))
    return float(np.mean(errors)), (time.perf_counter() - start) / len(samples)


def real_error(predictor, data: Path) -> dict[str, float]:
    from animatable.eval.real import evaluate_real

    rows = evaluate_real(predictor, data)
    return {kind: float(np.mean([r["weight_err"] for r in rows if r["input"] == kind])) for kind in ("rest", "posed")}


def main() -> None:
    from animatable.data.shards import AnnySource, sample_at
    from animatable.data.synthetic import SampleConfig

    parser = argparse.ArgumentParser()
    parser.add_argument("--synthetic", type=int, default=12)
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = predict.Predictor.load()
    config = SampleConfig(n_points=predictor.n_points, n_queries=N_QUERIES, pool=predictor.n_pool)
    source = AnnySource()
    samples = [sample_at(source, 10_000, i, config) for i in range(args.synthetic)]
    lines = ["# Weight queries decoded", "",
             f"Machine: the project's, 2 CPU cores, no GPU, {'bf16' if has_fast_bf16() else 'fp32'}; weights `fine_cpu.pt`. "
             f"Command: `.venv/bin/python benchmarks/weight_queries.py --synthetic {args.synthetic}`. Synthetic: held-out seed "
             f"10,000, {N_QUERIES:,} surface points with their true weights each; dev set: `{args.data.name}`, the "
             "characters' own vertices (rest and posed, bones they lack rolled up), as `benchmarks/validate_real.py`. "
             "Weight error: mean over points of ½·Σ|w − w_true|. Seconds: the network call per synthetic sample.", "",
             "| decoded queries | synthetic weight error | s per sample | dev set rest | dev set posed |", "|---|---|---|---|---|"]
    for budget in BUDGETS:
        predict.DECODED_QUERIES = budget or 10**9
        syn, seconds = synthetic_error(predictor, samples)
        real = real_error(predictor, args.data) if args.data.exists() else {"rest": float("nan"), "posed": float("nan")}
        lines.append(f"| {'all' if budget is None else f'{budget:,}'} | {syn:.4f} | {seconds:.2f} | {real['rest']:.4f} | {real['posed']:.4f} |")
        print(lines[-1], flush=True)
    write_results("weight_queries", lines)


if __name__ == "__main__":
    main()
