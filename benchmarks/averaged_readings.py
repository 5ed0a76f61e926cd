"""Whether averaging several readings of one character (test-time augmentation) beats one: the shipped reading
(already the mean of the shape and its mirror image) against the mean of readings turned about the up axis by a few
degrees, and of readings of other random subsets of the same surface samples. Mean bone-head error (% of height)
and learned weight error over several pose seeds, the dev set's rest and posed inputs (`eval.real.evaluate_real`).

    .venv/bin/python benchmarks/averaged_readings.py --weights animatable/weights/fine_cpu.pt [--seeds 3]
"""

import argparse
import platform
from pathlib import Path

import numpy as np
import torch

from animatable.data.real import real_bodies
from animatable.eval.real import evaluate_real
from animatable.geometry import transforms
from animatable.geometry.rotations import axis_angle_to_matrix
from animatable.predict import Prediction, Predictor
from tables import DEV_SET, TRAINED_NOTE, mean_groups, write_results

VARIANTS = {"one reading (shipped)": ((0,), 0), "turned −6°, 0°, +6°": ((-6, 0, 6), 0),
            "turned −12°, 0°, +12°": ((-12, 0, 12), 0), "2 sample sets": ((0,), 1), "3 sample sets": ((0,), 2)}


class Averaged:
    """A Predictor's readings of the samples turned by each of ``turns`` (degrees about +Y, about their mean) and of
    ``resets`` more random splits of samples and pool into as many samples and a pool, turned back and averaged:
    heads, tails and weights (the rest of the Prediction is the first reading's)."""

    def __init__(self, predictor: Predictor, turns=(0,), resets: int = 0):
        self.predictor, self.turns, self.resets = predictor, turns, resets
        self.skeleton, self.n_points, self.n_pool = predictor.skeleton, predictor.n_points, predictor.n_pool

    def __call__(self, points, normals, queries, pool) -> Prediction:
        sets = [(points, normals, pool)]
        every, every_n = np.concatenate([points, pool[0]]), np.concatenate([normals, pool[1]])
        for k in range(self.resets):
            order = np.random.default_rng(100 + k).permutation(len(every))
            a, b = order[:len(points)], order[len(points):]
            sets.append((every[a], every_n[a], (every[b], every_n[b])))
        centre, reads = points.mean(0), []
        for p, n, (pp, pn) in sets:
            for degrees in self.turns:
                R = axis_angle_to_matrix(np.array([0.0, np.radians(degrees), 0.0]))          # about +Y
                M = transforms.about(R, centre)                                                 # (4, 4)
                turn, back = lambda x: transforms.apply(M, x), lambda x: transforms.apply(transforms.rigid_inverse(M), x)
                pred = self.predictor(turn(p), n @ R.T, turn(queries), pool=(turn(pp), pn @ R.T))
                reads.append((back(pred.heads), back(pred.tails), pred))
        first = reads[0][2]
        return Prediction(heads=np.mean([h for h, _, _ in reads], 0), tails=np.mean([t for _, t, _ in reads], 0),
                          to_rest=first.to_rest, spread=first.spread, weights=np.mean([r.weights for *_, r in reads], 0))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, required=True)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictor.load(args.weights)
    trained = set(predictor.model.trained_on)
    bodies = list(real_bodies(args.data))
    rows = {name: [r for seed in range(args.seeds) for r in evaluate_real(Averaged(predictor, *v), bodies, seed, heat=False)]
            for name, v in VARIANTS.items()}
    command = f"`.venv/bin/python benchmarks/averaged_readings.py --weights {args.weights} --seeds {args.seeds}`"
    lines = [f"# Averaged readings\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. Command: {command}. Mean over pose "
             f"seeds 0–{args.seeds - 1} (`eval.real.evaluate_real`), rest / posed input: bone-head error (% of height, every "
             "bone the character has, fingers too) and learned weight error. A turned reading is turned back before it is "
             "averaged; a sample set is another random split of the same surface samples into the network's samples "
             "and the pool the hand samples come from. Each column costs its readings' count in network time."
             + (TRAINED_NOTE if trained else "") + "\n",
             "| group | " + " | ".join(VARIANTS) + " |", "|---|" + "---|" * len(VARIANTS)]
    mean = lambda name, key, kind, keep: np.mean([r[key] for r in rows[name] if r["input"] == kind and keep(r["character"])])
    for key, fmt, what in (("joint_err_pct", ".2f", "bone error %"), ("weight_err", ".3f", "weight error")):
        for label, keep in mean_groups(trained):
            lines.append(f"| {label}, {what} | " + " | ".join(
                " / ".join(format(mean(name, key, kind, keep), fmt) for kind in ("rest", "posed")) for name in VARIANTS) + " |")
    write_results(f"averaged_readings_{args.weights.stem}", lines)


if __name__ == "__main__":
    main()
