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
from animatable.predict import Predictor
from tables import DEV_SET, TRAINED_NOTE, mean_groups



def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, required=True)
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictor.load(args.weights)
    trained = set(predictor.model.trained_on)
    rows = evaluate_real(predictor, args.data)
    print(f"machine: {platform.machine()}, 2 CPU cores, no GPU; command: benchmarks/validate_real.py --weights {args.weights}\n")
    print("Predictions as `animatable rig` makes them (mirror-averaged). Weight errors on the character's vertices, bones it "
          "lacks rolled up to their nearest present ancestor; heat = bone heat on the *predicted* skeleton; blend = the mean of learned and heat (`animatable rig --weights blend`)."
          + (TRAINED_NOTE if trained else "") + "\n")
    print("| character | input | bones present | bone error (% height) | weight error, learned | weight error, heat | weight error, blend |\n|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['character']}{' †' if r['character'] in trained else ''} | {r['input']} | {r['bones']} | {r['joint_err_pct']:.1f} | {r['weight_err']:.3f} | {r['heat_weight_err']:.3f} | {r['blend_weight_err']:.3f} |")
    for label, keep in mean_groups(trained):
        for kind in ("rest", "posed"):
            sel = [r for r in rows if r["input"] == kind and keep(r["character"])]
            mean = lambda key: np.mean([r[key] for r in sel])
            print(f"| {label} | {kind} | | {mean('joint_err_pct'):.2f} | {mean('weight_err'):.3f} | {mean('heat_weight_err'):.3f} | {mean('blend_weight_err'):.3f} |")


if __name__ == "__main__":
    main()
