"""The facing check's quick filter (`orientation.turned_around`, `Predictor.entropy` of the samples as they stand and
turned half round the up axis): how often its sign is wrong, and its time, at a few sample, query and latent counts, on
held-out synthetic characters (seeds 20,000 and 30,000, posed, read as splats) and the dev set's humanoids (rest),
each facing +Z and facing away.

    .venv/bin/python benchmarks/quick_facing.py [--synthetic 32]     # writes benchmarks/results/quick_facing.md
"""

import argparse
import platform
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from animatable import orientation
from animatable.data.batches import unit_frame
from animatable.data.synthetic import SampleConfig
from animatable.geometry import transforms
from animatable.io import read_character
from animatable.predict import ORIENTERS, Predictor
from animatable.rigging import surface_samples
from tables import DEV_SET, synthetic_samples, write_results

SETTINGS = ((2, 1024, 256), (4, 512, 256), (4, 1024, 256), (4, 512, 128), (4, 256, 128), (4, 512, 64), (8, 256, 128),
            (8, 256, 64))  # (every n-th sample, queries, latents)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=DEV_SET)
    parser.add_argument("--synthetic", type=int, default=32)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictor.load(ORIENTERS["standard"])                       # the network the facing check reads
    turns = np.stack([np.eye(3), orientation.HALF_TURN])
    wrong, seconds = np.zeros(len(SETTINGS), int), [[] for _ in SETTINGS]
    passed = np.zeros((len(SETTINGS), 2), int)                             # (settings, facing +Z / away) read again

    def check(points, normals, away: bool):
        for j, (step, queries, latents) in enumerate(SETTINGS):
            start = time.perf_counter()
            as_is, half = predictor.entropy(points[::step], normals[::step], turns, n_queries=queries, n_latents=latents)
            seconds[j].append(time.perf_counter() - start)
            wrong[j] += (half < as_is) != away
            passed[j, int(away)] += half < as_is + orientation.QUICK_MARGIN  # the filter lets it through

    cfg = SampleConfig(n_points=predictor.n_points, n_queries=16)
    n = 0
    for seed in (20_000, 30_000):
        for s in synthetic_samples(seed, args.synthetic, cfg):
            for away, R in ((False, np.eye(3)), (True, orientation.HALF_TURN)):
                check(s["points"].astype(np.float64) @ R.T, s["normals"].astype(np.float64) @ R.T, away)
                n += 1
    for path in sorted(args.data.glob("*.glb")) if args.data.exists() else []:
        mesh = replace(read_character(path), rig=None)
        for away in (False, True):
            M = transforms.about(orientation.HALF_TURN, unit_frame(mesh.points)[0]) if away else np.eye(4)
            turned = orientation.turned(mesh, M)
            check(*surface_samples(turned, predictor.n_points, np.random.default_rng(0)), away)
            n += 1
    lines = ["# The facing check's quick filter", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/quick_facing.py "
             f"--synthetic {args.synthetic}`. {n} inputs: {2 * args.synthetic} held-out synthetic characters (seeds 20,000 "
             "and 30,000) and the dev set's humanoids, each facing +Z and facing away. Wrong: the half turn's weights "
             "surer than the input's for one facing +Z, or not for one facing away. Read again: the inputs the filter lets "
             "through to the full second reading (its margin, `orientation.QUICK_MARGIN`): all of those facing away "
             "should be, as few as can be of those facing +Z (each costs a network pass). Seconds: median per check.", "",
             "| samples | queries | latents | wrong | facing away read again | facing +Z read again | s |",
             "|---|---|---|---|---|---|---|"]
    for (step, queries, latents), w, (z, a), t in zip(SETTINGS, wrong, passed, seconds):
        lines.append(f"| every {step} of {predictor.n_points:,} | {queries:,} | {latents} | {w} of {n} | {a} of {n // 2} | "
                     f"{z} of {n // 2} | {np.median(t):.3f} |")
    write_results("quick_facing", lines)


if __name__ == "__main__":
    main()
