"""Joints read off the learned weights (`geometry.joints`) against the network's own joint regression, and mixes
of the two, bone by bone, on held-out synthetic characters and the dev set's real humanoids (rest and posed inputs,
as `eval.real` makes them): what `predict.NETWORK_JOINTS` and `predict.READ_OFF_SHARE` are chosen from. Each input
is read once with every joint read off where its weight boundary is clear; a bone without a clear boundary (the
root, and rings too wide for the bone) keeps the network's joint in every column. A share s puts the joint at
network + s · (read off − network); the best of SHARES is found per bone, left and right pooled.

    .venv/bin/python benchmarks/joint_readoff.py [--weights animatable/weights/fine_cpu.pt] [--synthetic 40]
        [--seed 20000] [--data ../shared/data/characters/humanoid]   # writes results/joint_readoff[_STEM][_SEED].md

(_STEM: the weights file's name where it is not the shipped file.)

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
from animatable.predict import NETWORK_JOINTS, READ_OFF_AGREE, WEIGHTS, Predictor, joint_shares
from tables import DEV_SET, results_name, synthetic_samples, write_results

SHARES = (0.0, 0.25, 0.5, 0.75, 1.0)


def readings(predictor: Predictor, cases) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For cases of (points, normals, queries, true heads, bone mask, height, pool of more samples or None): the
    network's and the read-off heads' offsets from the truth in % of height, (2, C, K, 3), the bone masks (C, K),
    and the samples' longest side in % of height (C,)."""
    shipped, out, masks, sizes = predictor.read_off.copy(), [], [], []
    predictor.read_off[:] = 1.0
    try:
        for points, normals, queries, truth, mask, height, pool in cases:
            p = predictor(points, normals, queries, pool=pool)
            out.append(100 * np.stack([p.regressed - truth, p.heads - truth]) / height)
            masks.append(mask)
            sizes.append(100 * np.ptp(points, axis=0).max() / height)
    finally:
        predictor.read_off[:] = shipped
    return np.stack(out, 1), np.stack(masks), np.array(sizes)


def errors(offsets: np.ndarray, masks: np.ndarray, sizes: np.ndarray, share: np.ndarray, gate: bool = True) -> np.ndarray:
    """(C, K) head errors with each bone's joint its ``share`` (K,) of the way from the network's to the read-off
    one — with ``gate``, all the way where the two disagree by more than `predict.READ_OFF_AGREE` of the size, as
    `animatable rig` does it (`predict.joint_shares`); NaN where a bone is missing."""
    shares = joint_shares(share, offsets[0], offsets[1], sizes) if gate else share             # (C, K) or (K,)
    e = np.linalg.norm(offsets[0] + shares[..., None] * (offsets[1] - offsets[0]), axis=-1)
    return np.where(masks, e, np.nan)


def disagreement(offsets: np.ndarray, masks: np.ndarray, sizes: np.ndarray, bones: np.ndarray) -> np.ndarray:
    """The two readings' distance in shares of the samples' longest side, over every case's ``bones`` (K,) it has."""
    d = np.linalg.norm(offsets[1] - offsets[0], axis=-1) / sizes[:, None]                      # (C, K)
    return d[masks & bones[None]]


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
    R = {name: readings(predictor, cases) for name, cases in sets.items()}
    K, mirror, body = len(s.names), s.mirror_index(), ~s.fingers
    E = {name: np.stack([np.nanmean(errors(*r, np.full(K, a), gate=False), 0) for a in SHARES])
         for name, r in R.items()}                                                                 # (S, K) each
    shipped = predictor.read_off
    lines = ["# Joints read off the weights against the network's own", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/joint_readoff.py "
             f"--weights {args.weights.name} --synthetic {args.synthetic} --seed {args.seed}`. Mean bone-head error, % of "
             f"height: the network's joint / the one read off its weights / the joint `animatable rig` places "
             f"(`predict.READ_OFF_SHARE` of the way from the first to the second; `predict.NETWORK_JOINTS` keep the "
             f"network's; all the way where the two disagree by more than `predict.READ_OFF_AGREE` = {READ_OFF_AGREE} "
             f"of the samples' longest side), then the share of {', '.join(map(str, SHARES))} that would be best "
             f"without that gate (left and right pooled). "
             f"Inputs: " + ", ".join(f"{name} {len(cases)}" for name, cases in sets.items()) + ".", "",
             "| bone | shipped share | " + " | ".join(E) + " |", "|---|---|" + "---|" * len(E)]
    at = {name: np.nanmean(errors(*r, shipped), 0) for name, r in R.items()}                        # (K,)
    best = lambda e, k: SHARES[int(np.nanargmin(e[:, k] + e[:, mirror[k]]))]
    for k in np.flatnonzero(body):
        lines.append(f"| {s.names[k].split(':')[-1]} | {shipped[k]:g} | " + " | ".join(
            f"{e[0, k]:.2f} / {e[-1, k]:.2f} / **{at[name][k]:.2f}**, {best(e, k):g}" for name, e in E.items()) + " |")
    mean = lambda r, share: f"{np.nanmean(errors(*r, share)[:, body]):.2f}"
    for label, share in (("body, all the network's", np.zeros(K)), ("body, all read off", np.ones(K)),
                         ("body, read off but NETWORK_JOINTS", np.where(shipped > 0, 1.0, 0.0))):
        lines.append(f"| {label} | | " + " | ".join(mean(r, share) for r in R.values()) + " |")
    ungated = lambda r: f"{np.nanmean(errors(*r, shipped, gate=False)[:, body]):.2f}"
    lines.append("| body, READ_OFF_SHARE everywhere | | " + " | ".join(ungated(r) for r in R.values()) + " |")
    lines.append("| **body, as `animatable rig`** | | " + " | ".join(mean(r, shipped) for r in R.values()) + " |")
    mixed = (shipped > 0) & (shipped < 1)
    cut = lambda r: " / ".join(f"{v:.3f}" for v in np.percentile(disagreement(*r, mixed), (50, 90, 95, 99)))
    lines.append("| the two readings apart on the mixed bones, share of the longest side: 50th / 90th / 95th / 99th "
                 "percentile | | " + " | ".join(cut(r) for r in R.values()) + " |")
    lines += ["", f"Body means pool every (input, bone) pair; fingers are left out. "
              f"NETWORK_JOINTS: {', '.join(NETWORK_JOINTS)}."]
    write_results(results_name("joint_readoff", args.weights, WEIGHTS) + ("" if args.seed == 20_000 else f"_{args.seed}"), lines)


if __name__ == "__main__":
    main()
