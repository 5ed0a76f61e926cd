"""Trained weights on the dev set's real humanoids, rest and posed inputs (posed by seeded random poses at half the
joint limits): bone-head error in % of height (bones the character has) and weight error.

    .venv/bin/python benchmarks/validate_real.py --weights animatable/weights/fine_cpu.pt [--data ../shared/data/characters/humanoid]
"""

import argparse
import platform
from pathlib import Path

import numpy as np
import torch

from animatable.eval.real import evaluate_real
from animatable.model.network import load_rigger
from animatable.skeleton import load_skeleton

HERE = Path(__file__).resolve().parent


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, required=True)
    parser.add_argument("--data", type=Path, default=HERE.parent.parent / "shared/data/characters/humanoid")
    args = parser.parse_args()
    torch.set_num_threads(2)
    model = load_rigger(args.weights, load_skeleton("standard"))
    rows = evaluate_real(model, args.data)
    print(f"machine: {platform.machine()}, 2 CPU cores, no GPU; command: benchmarks/validate_real.py --weights {args.weights}\n")
    print("| character | input | bones present | bone error (% height) | weight error |\n|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['character']} | {r['input']} | {r['bones']} | {r['joint_err_pct']:.1f} | {r['weight_err']:.3f} |")
    for kind in ("rest", "posed"):
        sel = [r for r in rows if r["input"] == kind]
        print(f"| **mean** | {kind} | | {np.mean([r['joint_err_pct'] for r in sel]):.1f} | {np.mean([r['weight_err'] for r in sel]):.3f} |")


if __name__ == "__main__":
    main()
