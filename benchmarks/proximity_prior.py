"""The nearness prior the learned weights are multiplied by (`skinning.proximity`): weight error without it and
at each power and floor, on held-out synthetic characters and the dev set's humanoids (rest and posed inputs, their
own vertices, bones they lack rolled up), as `benchmarks/validate_real.py` makes them. The prior is applied here
to the blended weights at every vertex; `animatable rig` applies it at the decoded vertices before blending (the
same for meshes within `predict.DECODED_QUERIES`).

    .venv/bin/python benchmarks/proximity_prior.py --synthetic 16     # writes benchmarks/results/proximity_prior.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import torch

import animatable.predict as predict
from animatable.data.batches import sample_pool
from animatable.eval.metrics import weight_error
from animatable.eval.real import rolled_up
from animatable.skinning import proximity
from tables import DEV_SET, write_results

POWERS = (2, 3, 4, 6)
FLOORS = (0.01, 0.02, 0.05)


def dev_cases(predictor, data: Path) -> list[dict]:
    """Raw network weights, predicted bones and true weights of every dev-set input (as `eval.real.evaluate_real`)."""
    from animatable.eval.real import real_inputs

    return [{"set": kind, "points": points, "pred": predictor(s["points"], s["normals"], points, pool=sample_pool(s)),
             "truth": truth, "mask": mask} for _, mask, kind, s, points, truth in real_inputs(data, predictor.n_points, pool=predictor.n_pool)]


def synthetic_cases(predictor, n: int) -> list[dict]:
    from animatable.data.shards import AnnySource, sample_at
    from animatable.data.synthetic import SampleConfig

    source, config, cases = AnnySource(), SampleConfig(n_points=predictor.n_points, n_queries=2048, pool=predictor.n_pool), []
    for i in range(n):
        smp = sample_at(source, 10_000, i, config)
        points = smp["query_points"].astype(np.float64)
        p = predictor(smp["points"].astype(np.float64), smp["normals"].astype(np.float64), points, pool=sample_pool(smp))
        cases.append({"set": "synthetic", "points": points, "pred": p, "truth": smp["query_weights"], "mask": smp["bone_mask"]})
    return cases


def errors(cases, skeleton, power=None, floor=None) -> dict[str, float]:
    """Mean weight error per set, without the prior (power None) or with it."""
    out = {}
    for c in cases:
        p, W = c["pred"], c["pred"].weights
        if power is not None:
            W = W * (proximity.proximity_weights(c["points"], p.heads, p.tails, power) + floor)
            W = W / W.sum(1, keepdims=True)
        out.setdefault(c["set"], []).append(weight_error(rolled_up(W, skeleton, c["mask"]), c["truth"]))
    return {k: float(np.mean(v)) for k, v in out.items()}


def prior_seconds(n: int = 10_000, k: int = 52) -> float:
    """Median seconds of the prior on n points and k bones (5 runs after a warm-up)."""
    import time

    rng = np.random.default_rng(0)
    points, heads, tails = rng.random((n, 3)), rng.random((k, 3)), rng.random((k, 3))
    weights = np.full((n, k), 1.0 / k, np.float32)
    proximity.with_proximity(weights, points, heads, tails)
    runs = []
    for _ in range(5):
        start = time.perf_counter()
        proximity.with_proximity(weights, points, heads, tails)
        runs.append(time.perf_counter() - start)
    return float(np.median(runs))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--synthetic", type=int, default=16)
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predict.with_proximity = lambda weights, *_: weights                  # the network's own weights
    predictor = predict.Predictor.load()
    cases = synthetic_cases(predictor, args.synthetic) + (dev_cases(predictor, args.data) if args.data.exists() else [])
    sets = [s for s in ("rest", "posed", "synthetic") if any(c["set"] == s for c in cases)]
    lines = ["# Nearness prior on the learned weights", "",
             f"Machine: the project's, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/proximity_prior.py "
             f"--synthetic {args.synthetic}`. Weight error: mean over vertices of ½·Σ|w − w_true| (dev set: "
             f"`{args.data.name}`, rest and posed inputs; synthetic: held-out seed 10,000, 2,048 query points each). "
             f"Shipped: power {proximity.POWER}, floor {proximity.FLOOR}.", "",
             "| prior | " + " | ".join(f"{s} weight error" for s in sets) + " |", "|---|" + "---|" * len(sets)]
    rows = [("none (the network's weights)", errors(cases, predictor.skeleton))]
    rows += [(f"power {p}, floor {f}", errors(cases, predictor.skeleton, p, f)) for p in POWERS for f in FLOORS]
    for label, e in rows:
        lines.append(f"| {label} | " + " | ".join(f"{e[s]:.4f}" for s in sets) + " |")
        print(lines[-1], flush=True)
    lines += ["", f"Time: {prior_seconds():.3f} s for the prior on 10,000 points and 52 bones (median of 5)."]
    print(lines[-1])
    write_results("proximity_prior", lines)


if __name__ == "__main__":
    main()
