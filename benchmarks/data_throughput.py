"""Synthetic-data throughput on one core and a diversity summary of what it makes.

    .venv/bin/python benchmarks/data_throughput.py [--n 200]

Prints samples per second (one process, torch limited to one thread, no shard writing) as training makes them
(runs of `BODY_REUSE` samples share a body) and with a fresh body every sample, and the distribution of height,
head-to-height ratio, arm-span-to-height ratio and leg-to-height ratio over the samples.
"""

import argparse
import platform
import time

import numpy as np
import torch

from animatable.data.shards import BODY_REUSE, AnnySource, sample_at
from animatable.data.synthetic import SampleConfig


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=200)
    args = parser.parse_args()
    torch.set_num_threads(1)
    bodies = AnnySource()
    config = SampleConfig()
    sample_at(bodies, 0, 0, config)                                         # warm-up
    start = time.perf_counter()
    fresh = [sample_at(bodies, 0, i, config) for i in range(args.n)]
    fresh_rate = args.n / (time.perf_counter() - start)
    start = time.perf_counter()
    samples = [sample_at(bodies, 0, i, config, reuse=BODY_REUSE) for i in range(args.n)]
    rate = args.n / (time.perf_counter() - start)
    n_verts = np.array([x["query_index"].max() + 1 for x in samples])  # a lower bound: the highest vertex drawn
    s = bodies.bodies.skeleton
    head, hips = s.index("mixamorig:Head"), s.index("mixamorig:Hips")
    arms = [s.index("mixamorig:LeftHand"), s.index("mixamorig:RightHand")]
    foot = s.index("mixamorig:LeftFoot")
    height = np.array([x["rest_tails"][head, 1] - min(x["rest_heads"][:, 1].min(), 0) for x in samples])
    head_ratio = np.array([np.linalg.norm(x["rest_tails"][head] - x["rest_heads"][head]) for x in samples]) / height
    span = np.array([np.linalg.norm(x["rest_heads"][arms[0]] - x["rest_heads"][arms[1]]) for x in samples]) / height
    legs = np.array([x["rest_heads"][hips, 1] - x["rest_heads"][foot, 1] for x in samples]) / height
    posed = np.mean([not np.allclose(x["heads"], x["rest_heads"], atol=1e-6) for x in samples])
    print(f"machine: {platform.machine()}, 2 CPU cores (1 used), no GPU; command: benchmarks/data_throughput.py --n {args.n}")
    print(f"throughput: {rate:.1f} samples/s on one core as training draws them (a body per {BODY_REUSE} samples), "
          f"{fresh_rate:.1f} with a fresh body each ({config.n_points} surface points, {config.n_queries} queries each)")
    print(f"posed samples: {100 * posed:.0f}%")
    print("| quantity | p5 | median | p95 |\n|---|---|---|---|")
    for name, v in (("height (m, to the top of the head bone)", height), ("head bone / height", head_ratio),
                    ("wrist-to-wrist span / height", span), ("hip height / height", legs)):
        lo, mid, hi = np.percentile(v, [5, 50, 95])
        print(f"| {name} | {lo:.2f} | {mid:.2f} | {hi:.2f} |")
    print(f"vertices per sample: median {int(np.median(n_verts))}, 5-95%: {int(np.percentile(n_verts, 5))}-{int(np.percentile(n_verts, 95))} (the bare body has {len(bodies.bodies.weights)})")


if __name__ == "__main__":
    main()
