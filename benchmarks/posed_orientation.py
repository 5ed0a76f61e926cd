"""Which way up and round does `animatable rig` stand the dev set's posed characters? The eval's posed inputs
(`eval.evaluate.eval_inputs`: seeded random poses at half the joint limits, each character its own stream) over
several pose seeds, each as the file stands (upright, facing +Z) and turned the way files come (the eval's own
seeded quarter turn, jittered up to 20°), read as the rig reads them (`rigging.character_reading`: the turn search,
the facing check, levelling).

    .venv/bin/python benchmarks/posed_orientation.py [--seeds 0 1 2 3]    # writes results/posed_orientation.md

Right way: the reading's turn takes the input to within 45° of standing on +Y and facing +Z (its nearest quarter
turn is none). The eval itself reads pose seed 0 only; these are the other seeds' inputs too.
"""

import argparse
import platform
from dataclasses import replace

import numpy as np

from animatable.eval.evaluate import character_rng, eval_inputs
from animatable.geometry import transforms
from animatable.geometry.rotations import nearest_quarter_turn
from animatable.predict import Predictors
from animatable.rigging import character_reading
from tables import DEV_SET, dev_bodies, write_results


def read(character, heads: np.ndarray, T: np.ndarray, predictor, rows: np.ndarray, height: float) -> tuple[bool, float, float]:
    """(stood the right way, body joint error % of height, degrees the turn search turned) for ``character`` whose
    true bone heads are ``heads`` (K, 3), turned from upright by T (3, 3)."""
    reading = character_reading(character, predictor)
    right = np.array_equal(nearest_quarter_turn(reading.turn[:3, :3] @ T)[0], np.eye(3))
    ours = transforms.apply(transforms.rigid_inverse(reading.turn), reading.pred.heads)   # input frame
    return bool(right), float(100 * np.linalg.norm(ours[rows] - heads[rows], axis=1).mean() / height), reading.angle


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    args = parser.parse_args()
    predictor = Predictors()("standard")
    fingers = set(predictor.skeleton.fingers)
    lines = [f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/posed_orientation.py "
             f"--seeds {' '.join(map(str, args.seeds))}`. The shipped networks, as `animatable rig` reads. Per character: inputs "
             "stood the right way (of the seeds), mean body joint error (% of height).", "",
             "| character | upright: right way | body err % | turned: right way | body err % |", "|---|---|---|---|---|"]
    wrong, totals = [], {"upright": [], "turned": []}
    for path, mesh, body, mask in dev_bodies(DEV_SET, predictor.skeleton):
        bare, height = replace(mesh, rig=None), float(np.ptp(body.vertices[:, 1]))
        rows = np.array([k for k in np.flatnonzero(mask) if k not in fingers])
        mine = {"upright": [], "turned": []}
        for seed in args.seeds:
            inputs, R = eval_inputs(bare, body, character_rng(path.stem, seed))
            for kind, (character, h, _), turn in (("upright", inputs["posed"], np.eye(3)), ("turned", inputs["turned"], R)):
                right, err, angle = read(character, h, turn, predictor, rows, height)
                mine[kind].append((right, err))
                if not right:
                    wrong.append(f"{path.stem} seed {seed} {kind}: turned {angle:.0f}°, body joints {err:.1f} %")
        for kind in mine:
            totals[kind] += mine[kind]
        cell = lambda v: f"{sum(r for r, _ in v)} of {len(v)} | {np.mean([e for _, e in v]):.2f}"
        lines.append(f"| {path.stem} | {cell(mine['upright'])} | {cell(mine['turned'])} |")
    cell = lambda v: f"**{sum(r for r, _ in v)} of {len(v)}** | {np.mean([e for _, e in v]):.2f}"
    lines += [f"| **all** | {cell(totals['upright'])} | {cell(totals['turned'])} |", "", "Stood the wrong way:", ""]
    lines += [f"- {w}" for w in wrong] or ["- none"]
    write_results("posed_orientation", lines)


if __name__ == "__main__":
    main()
