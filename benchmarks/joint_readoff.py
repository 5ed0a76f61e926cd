"""Joints read off the learned weights (`geometry.joints`) against the network's own joint regression, bone by bone,
on held-out synthetic characters and the dev set's real humanoids (rest and posed inputs, as `eval.real` makes
them): what `predict.NETWORK_JOINTS` is chosen from. Each input is read once with every joint read off where its
weight boundary is clear; a bone without a clear boundary (the root, and rings too wide for the bone) keeps the
network's joint in both columns.

    .venv/bin/python benchmarks/joint_readoff.py [--weights animatable/weights/fine_cpu.pt] [--synthetic 40]
        [--seed 20000] [--data ../shared/data/characters/humanoid]   # writes results/joint_readoff[_SEED].md

Errors: mean bone-head distance in % of the character's height over the inputs that have the bone.
"""

import argparse
import platform
from pathlib import Path

import numpy as np
import torch

from animatable.data.batches import sample_pool
from animatable.data.synthetic import SampleConfig
from animatable.eval.real import real_inputs
from animatable.predict import NETWORK_JOINTS, WEIGHTS, Predictor
from tables import DEV_SET, synthetic_samples, write_results


def errors(predictor: Predictor, cases) -> np.ndarray:
    """(2, C, K) head errors in % of height, the network's joints then those read off its weights, for cases of
    (points, normals, queries, true heads, bone mask, height, pool of more samples or None); NaN where a bone is missing."""
    shipped, out = predictor.read_off.copy(), []
    predictor.read_off[:] = True
    try:
        for points, normals, queries, truth, mask, height, pool in cases:
            p = predictor(points, normals, queries, pool=pool)
            e = np.stack([np.linalg.norm(p.regressed - truth, axis=1), np.linalg.norm(p.heads - truth, axis=1)])
            e[:, ~mask] = np.nan
            out.append(100 * e / height)
    finally:
        predictor.read_off[:] = shipped
    return np.stack(out, 1)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, default=WEIGHTS)
    parser.add_argument("--synthetic", type=int, default=40)
    parser.add_argument("--seed", type=int, default=20_000, help="synthetic data seed (no training run uses it)")
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictor.load(args.weights)
    s = predictor.skeleton
    cfg = SampleConfig(n_points=predictor.n_points, n_queries=4096, pool=predictor.n_pool)
    sets = {f"synthetic {args.seed}": [(x["points"], x["normals"], x["query_points"].astype(np.float64), x["heads"],
                                        x["bone_mask"], float(x["posed_height"]), sample_pool(x))
                                       for x in synthetic_samples(args.seed, args.synthetic, cfg)]}
    if args.data.is_dir():
        for body, mask, kind, x, vertices, _ in real_inputs(args.data, predictor.n_points, pool=predictor.n_pool):
            sets.setdefault(f"real {kind}", []).append((x["points"], x["normals"], vertices, x["heads"], mask,
                                                        float(np.ptp(body.vertices[:, 1])), sample_pool(x)))
    E = {name: errors(predictor, cases) for name, cases in sets.items()}     # (2, C, K) each
    used = ~predictor.read_off                                                # (K,) bones that keep the network's joint
    body = ~s.fingers
    lines = ["# Joints read off the weights against the network's own", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/joint_readoff.py "
             f"--weights {args.weights.name} --synthetic {args.synthetic} --seed {args.seed}`. Mean bone-head error, % of "
             f"height, the network's joint / the one read off its weights; **bold**: the one `animatable rig` uses "
             f"(`predict.NETWORK_JOINTS` keep the network's). Inputs: " +
             ", ".join(f"{name} {len(cases)}" for name, cases in sets.items()) + ".", "",
             "| bone | " + " | ".join(E) + " |", "|---|" + "---|" * len(E)]
    cell = lambda e, k: " / ".join(f"**{v:.2f}**" if j == (0 if used[k] else 1) else f"{v:.2f}"
                                   for j, v in enumerate(np.nanmean(e[:, :, k], axis=1)))
    for k in np.flatnonzero(body):
        lines.append(f"| {s.names[k].split(':')[-1]} | " + " | ".join(cell(e, k) for e in E.values()) + " |")
    mean = lambda e, pick: f"{np.nanmean(np.where(pick[None], e[0], e[1])[:, body]):.2f}"
    for label, pick in (("body, all the network's", np.ones_like(used)), ("body, all read off", np.zeros_like(used)),
                        ("**body, as `animatable rig`**", used)):
        lines.append(f"| {label} | " + " | ".join(mean(e, pick) for e in E.values()) + " |")
    lines += ["", f"Body means pool every (input, bone) pair; fingers (read off) are left out. "
              f"NETWORK_JOINTS: {', '.join(NETWORK_JOINTS)}."]
    write_results("joint_readoff" + ("" if args.seed == 20_000 else f"_{args.seed}"), lines)


if __name__ == "__main__":
    main()
