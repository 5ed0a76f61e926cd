"""How the rigging network reads the dev set's real humanoids with its input shrunk by other unit-frame factors
(`model.config.ModelConfig.frame`): mean bone-head error (% of height) and learned weight error over several pose
seeds, rest and posed inputs, per character.

    .venv/bin/python benchmarks/frame.py --weights animatable/weights/fine_cpu.pt --frames 1.0 1.1 1.2 [--seeds 3] [--synthetic 24]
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


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, required=True)
    parser.add_argument("--frames", type=float, nargs="+", required=True)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--synthetic", type=int, default=0, help="also this many held-out synthetic samples (needs anny)")
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictor.load(args.weights)
    trained, own = set(predictor.model.trained_on), predictor.model.cfg.frame
    bodies = list(real_bodies(args.data))
    rows = {}                                                               # frame -> evaluate_real rows, all seeds
    for frame in args.frames:
        predictor.model.cfg = replace(predictor.model.cfg, frame=frame)
        rows[frame] = [r for seed in range(args.seeds) for r in evaluate_real(predictor, bodies, seed=seed, heat=False)]
    synthetic = {}
    for frame in args.frames if args.synthetic else ():
        predictor.model.cfg = replace(predictor.model.cfg, frame=frame)
        synthetic[frame] = np.mean([r["ours_joint_err_pct"] for r in evaluate_synthetic(predictor, args.synthetic, seed=30_000)])
    names = sorted({r["character"] for r in rows[args.frames[0]]})
    command = (f"`.venv/bin/python benchmarks/frame.py --weights {args.weights} --frames {' '.join(map(str, args.frames))} "
               f"--seeds {args.seeds}" + (f" --synthetic {args.synthetic}" if args.synthetic else "") + "`")
    lines = [f"# Unit-frame shrink\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. Command: {command}. The weights' "
             f"own frame: {own}. Mean over pose seeds 0–{args.seeds - 1} (`eval.real.evaluate_real`): bone-head error, % of "
             "height, rest / posed input; then learned weight error, and the body joint error of held-out synthetic samples "
             "(seed 30,000, one pose each)." + (TRAINED_NOTE if trained else "") + "\n",
             "| character | " + " | ".join(f"frame {f}" for f in args.frames) + " |", "|---|" + "---|" * len(args.frames)]
    mean = lambda frame, key, kind, keep: np.mean([r[key] for r in rows[frame] if r["input"] == kind and keep(r["character"])])
    cell = lambda frame, key, keep, fmt: " / ".join(format(mean(frame, key, kind, keep), fmt) for kind in ("rest", "posed"))
    for name in names:
        lines.append(f"| {name}{' †' if name in trained else ''} | " + " | ".join(cell(f, "joint_err_pct", lambda c: c == name, ".1f") for f in args.frames) + " |")
    groups = mean_groups(trained) + ([("**mean, trained on**", lambda name: name in trained)] if trained else [])
    for label, keep in groups:
        lines.append(f"| {label} | " + " | ".join(cell(f, "joint_err_pct", keep, ".2f") for f in args.frames) + " |")
    for label, keep in groups:
        lines.append(f"| {label}, weight error | " + " | ".join(cell(f, "weight_err", keep, ".3f") for f in args.frames) + " |")
    if synthetic:
        lines.append(f"| synthetic held-out ({args.synthetic}), body | " + " | ".join(f"{synthetic[f]:.2f}" for f in args.frames) + " |")
    write_results(f"frame_{args.weights.stem}", lines)

if __name__ == "__main__":
    main()
