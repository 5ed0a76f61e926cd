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
from animatable.data.synthetic import SampleConfig
from animatable.eval.evaluate import character_rng, eval_inputs
from animatable.geometry import transforms
from animatable.geometry.rotations import nearest_quarter_turn
from animatable.io import Frame, Material, Mesh, Part
from animatable.predict import Predictors
from animatable.rigging import character_reading
from tables import DEV_SET, dev_bodies, synthetic_samples, write_results


def read(character, heads: np.ndarray, T: np.ndarray, predictor, rows: np.ndarray, height: float) -> tuple[bool, float, float]:
    """(stood the right way, body joint error % of height, degrees the turn search turned) for ``character`` whose
    true bone heads are ``heads`` (K, 3), turned from upright by T (3, 3)."""
    reading = character_reading(character, predictor)
    right = np.array_equal(nearest_quarter_turn(reading.turn[:3, :3] @ T)[0], np.eye(3))
    ours = transforms.apply(transforms.rigid_inverse(reading.turn), reading.pred.heads)   # input frame
    return bool(right), float(100 * np.linalg.norm(ours[rows] - heads[rows], axis=1).mean() / height), reading.angle


def synthetic_inputs(seed: int, n: int, predictor):
    """(name, upright mesh, true heads, its turned copy, true heads turned, the turn (3, 3), bone rows, height) of
    the first ``n`` held-out synthetic characters of data seed ``seed``, as the data engine poses them."""
    cfg = SampleConfig(n_points=predictor.n_points, n_queries=16, chibi=0.3, short_legged=0.25, animal_parts=0.3, mesh=True)
    for i, smp in enumerate(synthetic_samples(seed, n, cfg)):
        v = smp["vertices"].astype(np.float64)
        mesh = Mesh(vertices=v, faces=smp["faces"], parts=(Part("body", 0, len(v), 0, len(smp["faces"]), 0),),
                    normals=None, materials=(Material(name="body"),), frame=Frame(f"synthetic_{seed}_{i}", "glb", unit="m"))
        R = whole_body_turn(np.random.default_rng((seed, i)))
        T = transforms.about(R, v.mean(0))
        rows = np.flatnonzero(smp["bone_mask"] & ~predictor.skeleton.fingers)
        yield (f"synthetic {seed} #{i}", mesh, smp["heads"], replace(mesh, vertices=transforms.apply(T, v)),
               transforms.apply(T, smp["heads"]), R, rows, float(smp["posed_height"]))


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1, 2, 3])
    parser.add_argument("--synthetic", type=int, default=100, help="held-out synthetic characters per data seed (needs anny)")
    parser.add_argument("--data-seeds", type=int, nargs="+", default=[30_000, 50_000])
    args = parser.parse_args()
    predictor = Predictors()("standard")
    fingers = set(predictor.skeleton.fingers)
    lines = [f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/posed_orientation.py "
             f"--seeds {' '.join(map(str, args.seeds))} --synthetic {args.synthetic} --data-seeds "
             f"{' '.join(map(str, args.data_seeds))}`. The shipped networks, as `animatable rig` reads. Per character: inputs "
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
    lines.append(f"| **all** | {cell(totals['upright'])} | {cell(totals['turned'])} |")
    for seed in args.data_seeds if args.synthetic else ():
        mine = {"upright": [], "turned": []}
        for name, mesh, heads, turned, turned_heads, R, rows, height in synthetic_inputs(seed, args.synthetic, predictor):
            for kind, character, h, turn in (("upright", mesh, heads, np.eye(3)), ("turned", turned, turned_heads, R)):
                right, err, angle = read(character, h, turn, predictor, rows, height)
                mine[kind].append((right, err))
                if not right:
                    wrong.append(f"{name} {kind}: turned {angle:.0f}°, body joints {err:.1f} %")
        lines.append(f"| **held-out synthetic, data seed {seed}** | {cell(mine['upright'])} | {cell(mine['turned'])} |")
    lines += ["", "Stood the wrong way:", ""]
    lines += [f"- {w}" for w in wrong] or ["- none"]
    write_results("posed_orientation", lines)


if __name__ == "__main__":
    main()
