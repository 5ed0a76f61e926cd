"""What hierarchical sampling near the hands (paper §3.3, S2.1; `ModelConfig.hand_points`) buys: weights with hand
samples read as shipped (a first reading of the uniform samples, a second with samples about each hand it found:
the weights and hand bones from the second, the other bones from the first) against the same weights read once,
without them; optionally against other weights read as they ship (`--baseline`). Body and finger bone-head error
(% of height) over several pose seeds on the dev set's real humanoids (`eval.real.evaluate_real`), and on held-out
synthetic samples (`eval.evaluate.evaluate_synthetic`, seed 30,000).

    .venv/bin/python benchmarks/hand_sampling.py --weights animatable/weights/fine_cpu.pt [--baseline W] [--seeds 3] [--synthetic 24]
"""

import argparse
import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from animatable.data.real import real_bodies
from animatable.eval.evaluate import evaluate_synthetic
from animatable.eval.real import evaluate_real
from animatable.predict import Predictor
from tables import DEV_SET, TRAINED_NOTE, mean_groups, write_results


def readings(args) -> dict[str, Predictor]:
    """The predictors compared, by column label."""
    shipped = Predictor.load(args.weights)
    if not shipped.model.cfg.hand_points:
        raise SystemExit(f"{args.weights}: these weights take no hand samples (ModelConfig.hand_points is 0)")
    once = Predictor.load(args.weights)
    once.model.cfg = replace(once.model.cfg, hand_points=0, hand_latents=0)
    out = {"two readings": shipped, "one reading": once}
    if args.baseline:
        out[f"{args.baseline.name}"] = Predictor.load(args.baseline)
    return out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, required=True)
    parser.add_argument("--baseline", type=Path)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--synthetic", type=int, default=24)
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictors = readings(args)
    trained = set(predictors["two readings"].model.trained_on)
    bodies = list(real_bodies(args.data))
    rows = {label: [r for seed in range(args.seeds) for r in evaluate_real(p, bodies, seed=seed, heat=False)]
            for label, p in predictors.items()}
    synthetic = {label: evaluate_synthetic(p, args.synthetic, seed=30_000) for label, p in predictors.items()}
    labels = list(predictors)
    mean = lambda label, key, kind, keep: np.nanmean([r[key] for r in rows[label] if r["input"] == kind and keep(r["character"])])
    cell = lambda label, key, keep, fmt: " / ".join(format(mean(label, key, kind, keep), fmt) for kind in ("rest", "posed"))
    command = (f"`.venv/bin/python benchmarks/hand_sampling.py --weights {args.weights}"
               + (f" --baseline {args.baseline}" if args.baseline else "") + f" --seeds {args.seeds} --synthetic {args.synthetic}`")
    lines = [f"# Hand samples\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. Command: {command}. Mean over pose seeds "
             f"0–{args.seeds - 1} on the dev set's humanoids: bone-head error, % of height, rest / posed input, body bones "
             "and finger bones apart; the last rows: learned weight error, and the held-out synthetic samples' body / "
             "finger error (one pose each). \"two readings\": as shipped; \"one reading\": the same weights without "
             "their hand samples." + (TRAINED_NOTE if trained else "") + "\n",
             "| character | " + " | ".join(f"{label}: body | {label}: fingers" for label in labels) + " |",
             "|---|" + "---|---|" * len(labels)]
    names = sorted({r["character"] for r in rows[labels[0]]})
    for name in names:
        keep = lambda c, name=name: c == name
        lines.append(f"| {name}{' †' if name in trained else ''} | "
                     + " | ".join(f"{cell(label, 'body_err_pct', keep, '.1f')} | {cell(label, 'finger_err_pct', keep, '.1f')}"
                                  for label in labels) + " |")
    for group, keep in mean_groups(trained):
        lines.append(f"| {group} | " + " | ".join(f"{cell(label, 'body_err_pct', keep, '.2f')} | {cell(label, 'finger_err_pct', keep, '.2f')}"
                                                  for label in labels) + " |")
    for group, keep in mean_groups(trained):
        lines.append(f"| {group}, weight error | " + " | ".join(f"{cell(label, 'weight_err', keep, '.3f')} | " for label in labels) + " |")
    syn = lambda label, key: np.nanmean([r[key] for r in synthetic[label]])
    lines.append(f"| synthetic held-out ({args.synthetic}) | " + " | ".join(
        f"{syn(label, 'ours_joint_err_pct'):.2f} | {syn(label, 'ours_finger_err_pct'):.2f}" for label in labels) + " |")
    write_results(f"hand_sampling_{args.weights.stem}", lines)


if __name__ == "__main__":
    main()
