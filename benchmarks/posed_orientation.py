"""Which way up and round does `animatable rig` stand posed characters? The dev set's: the eval's posed inputs
(`eval.evaluate.eval_inputs`: seeded random poses at half the joint limits, each character its own stream) over
several pose seeds; and held-out synthetic characters in the data engine's poses (`data.shards.sample_at`, the
poses training draws: whole-body motions, crouches, sitting); each as the file stands (upright, facing +Z) and
turned the way files come (a seeded quarter turn, jittered up to 20°: `data.poses.whole_body_turn`), read as the rig
reads them (`rigging.character_reading`: the turn search, the facing check, levelling).

    .venv/bin/python benchmarks/posed_orientation.py [--seeds 0 1 2 3] [--synthetic 100 --data-seeds 30000 50000]
                                                     # writes results/posed_orientation.md

Right way: the reading's turn takes the input to within 45° of standing on +Y and facing +Z (its nearest quarter
turn is none). The eval itself reads pose seed 0 only; these are the other seeds' inputs too.
"""

import argparse
import platform
from dataclasses import replace

import numpy as np

from animatable.data.poses import whole_body_turn
from animatable.eval.evaluate import character_rng, eval_inputs
from animatable.geometry import transforms
from animatable.geometry.rotations import nearest_quarter_turn
from animatable.predict import Predictors
from animatable.rigging import character_reading
from tables import DEV_SET, dev_bodies, synthetic_meshes, write_results


def read(character, heads: np.ndarray, T: np.ndarray, predictor, rows: np.ndarray, height: float) -> tuple[bool, float, float]:
    """(stood the right way, body joint error % of height, degrees the turn search turned) for ``character`` whose
    true bone heads are ``heads`` (K, 3), turned from upright by T (3, 3)."""
    reading = character_reading(character, predictor)
    right = np.array_equal(nearest_quarter_turn(reading.turn[:3, :3] @ T)[0], np.eye(3))
    ours = transforms.apply(transforms.rigid_inverse(reading.turn), reading.pred.heads)   # input frame
    return bool(right), float(100 * np.linalg.norm(ours[rows] - heads[rows], axis=1).mean() / height), reading.angle


def tally(inputs, predictor, wrong: list) -> dict:
    """{"upright": [(right way, body joint error %)], "turned": [...]} over ``inputs``, each (label, kind, character,
    true heads (K, 3), the turn (3, 3) from upright, body bone rows, height); a line added to ``wrong`` for each
    stood the wrong way."""
    out = {"upright": [], "turned": []}
    for label, kind, character, heads, turn, rows, height in inputs:
        right, err, angle = read(character, heads, turn, predictor, rows, height)
        out[kind].append((right, err))
        if not right:
            wrong.append(f"{label} {kind}: turned {angle:.0f}°, body joints {err:.1f} %")
    return out


def dev_inputs(path, mesh, body, mask, seeds, predictor):
    """`tally`'s inputs for one dev-set character: its eval posed input and that turned, per pose seed."""
    bare, height = replace(mesh, rig=None), float(np.ptp(body.vertices[:, 1]))
    rows = np.flatnonzero(mask & ~predictor.skeleton.fingers)
    for seed in seeds:
        inputs, R = eval_inputs(bare, body, character_rng(path.stem, seed))
        for kind, (character, heads, _), turn in (("upright", inputs["posed"], np.eye(3)), ("turned", inputs["turned"], R)):
            yield f"{path.stem} seed {seed}", kind, character, heads, turn, rows, height


def synthetic_inputs(seed: int, n: int, predictor):
    """`tally`'s inputs for the first ``n`` held-out synthetic characters of data seed ``seed``, as the data engine
    poses them: each upright and turned by its own seeded turn."""
    for i, (name, mesh, smp) in enumerate(synthetic_meshes(seed, n, predictor)):
        R = whole_body_turn(np.random.default_rng((seed, i)))
        T = transforms.about(R, mesh.vertices.mean(0))
        rows, height = np.flatnonzero(smp["bone_mask"] & ~predictor.skeleton.fingers), float(smp["posed_height"])
        yield name, "upright", mesh, smp["heads"], np.eye(3), rows, height
        yield (name, "turned", replace(mesh, vertices=transforms.apply(T, mesh.vertices)), transforms.apply(T, smp["heads"]),
               R, rows, height)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    parser.add_argument("--synthetic", type=int, default=100, help="held-out synthetic characters per data seed (needs anny)")
    parser.add_argument("--data-seeds", type=int, nargs="+", default=[30_000, 50_000])
    args = parser.parse_args()
    predictor = Predictors()("standard")
    lines = [f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/posed_orientation.py "
             f"--seeds {' '.join(map(str, args.seeds))} --synthetic {args.synthetic} --data-seeds "
             f"{' '.join(map(str, args.data_seeds))}`. The shipped networks, as `animatable rig` reads. Per character: inputs "
             "stood the right way (of the seeds), mean body joint error (% of height).", "",
             "| character | upright: right way | body err % | turned: right way | body err % |", "|---|---|---|---|---|"]
    cell = lambda v, b="": f"{b}{sum(r for r, _ in v)} of {len(v)}{b} | {np.mean([e for _, e in v]):.2f}"
    row = lambda label, t, b="": f"| {label} | {cell(t['upright'], b)} | {cell(t['turned'], b)} |"
    wrong, totals = [], {"upright": [], "turned": []}
    for path, mesh, body, mask in dev_bodies(DEV_SET, predictor.skeleton):
        mine = tally(dev_inputs(path, mesh, body, mask, args.seeds, predictor), predictor, wrong)
        for kind in mine:
            totals[kind] += mine[kind]
        lines.append(row(path.stem, mine))
    lines.append(row("**all**", totals, "**"))
    for seed in args.data_seeds if args.synthetic else ():
        lines.append(row(f"**held-out synthetic, data seed {seed}**",
                         tally(synthetic_inputs(seed, args.synthetic, predictor), predictor, wrong), "**"))
    lines += ["", "Stood the wrong way:", ""]
    lines += [f"- {w}" for w in wrong] or ["- none"]
    write_results("posed_orientation", lines)


if __name__ == "__main__":
    main()
