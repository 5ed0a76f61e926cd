"""Characters that do not stand quite upright: the dev set's real humanoids, rest and posed inputs (`eval.real`),
each tilted about a seeded random axis by a fixed angle, read once by each set of weights (`Predictor`, as the rig
reads them). Body bone-head error, % of height, and how far the reading's pelvis frame lies from the true one
(degrees: thighs' heads right to left, hips to neck up), which tells whether a re-reading in the frame of the first
reading's pelvis (the paper's canonical transform, §3.3) could undo the tilt: only if the reading tilts with the body.
``--canonical`` adds that re-reading as a column; ``--level`` adds the rig's own levelling (`orientation.levelled`:
re-read with the weights' body axis stood on +Y where the weights read surer so); ``--synthetic N`` adds N held-out
synthetic samples (seed 30,000, one random pose each: the poses lean on their own) as a row.

    .venv/bin/python benchmarks/tilt.py --weights animatable/weights/fine_cpu.pt [--baseline W] [--angles 0,10,20,30] [--canonical] [--level] [--synthetic N]
"""

import argparse
import platform
from pathlib import Path

import numpy as np
import torch

from animatable.data.batches import sample_pool
from animatable.data.poses import tilt
from animatable.data.real import real_bodies
from animatable.data.synthetic import SampleConfig, rotated_sample
from animatable.eval.real import real_inputs
from animatable.geometry import transforms
from animatable.geometry.rotations import rotation_angle
from animatable.io import Frame, Splats
from animatable.orientation import Reading, levelled
from animatable.predict import Predictor
from tables import DEV_SET, TRAINED_NOTE, mean_groups, synthetic_samples, write_results

MODES = {"once": "", "canonical": ", re-read in its pelvis frame", "level": ", levelled as the rig does"}
SYNTHETIC = "synthetic held-out"


def pelvis_frame(heads: np.ndarray, skeleton) -> np.ndarray:
    """(3, 3) rows x, y, z: x from the right thigh's head to the left's, y from the hips toward the neck (made
    normal to x), z = x × y."""
    at = lambda name: heads[skeleton.index(f"mixamorig:{name}")]
    x = at("LeftUpLeg") - at("RightUpLeg")
    x = x / np.linalg.norm(x)
    up = at("Neck") - at("Hips")
    y = up - (up @ x) * x
    y = y / np.linalg.norm(y)
    return np.stack([x, y, np.cross(x, y)])


def read(predictor: Predictor, s: dict, vertices: np.ndarray, mode: str, p) -> np.ndarray:
    """(K, 3) bone heads of one sample from its first reading ``p`` (`Prediction`) by ``predictor``: as read once;
    "canonical": read again with the input turned so that the first reading's pelvis frame is the template's, and
    turned back; "level": levelled as the rig levels it."""
    if mode == "once":
        return p.heads
    if mode == "level":
        reading = Reading(Splats(vertices, Frame("tilt", "points-ply")), s["points"], s["normals"], p, pool=sample_pool(s))
        done = levelled(reading, predictor) or reading
        return transforms.apply(transforms.rigid_inverse(done.turn), done.pred.heads)
    sk = predictor.skeleton
    C = pelvis_frame(sk.heads, sk).T @ pelvis_frame(p.regressed, sk)                # (3, 3) input -> canonical
    turned = rotated_sample(s, C)
    return predictor(turned["points"], turned["normals"], vertices @ C.T, pool=sample_pool(turned)).heads @ C


def inputs(bodies: list, synthetic: list[dict], predictor: Predictor):
    """(character, kind, bone mask, sample, vertices (V, 3), height) of the dev set's rest and posed inputs
    (`eval.real.real_inputs`, pose seed 0), then of the held-out synthetic samples (their query points as vertices)."""
    for body, mask, kind, s, vertices, _ in real_inputs(bodies, predictor.n_points, 0, predictor.n_pool):
        yield Path(body.info["source"]).stem, kind, mask, s, vertices, np.ptp(body.vertices[:, 1])
    for s in synthetic:
        yield SYNTHETIC, "synthetic", s["bone_mask"], s, s["query_points"].astype(np.float64), float(s["posed_height"])


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, required=True)
    parser.add_argument("--baseline", type=Path)
    parser.add_argument("--angles", default="0,10,20,30")
    parser.add_argument("--canonical", action="store_true")
    parser.add_argument("--level", action="store_true")
    parser.add_argument("--synthetic", type=int, default=0, help="also this many held-out synthetic samples (needs anny)")
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    angles = [float(a) for a in args.angles.split(",")]
    predictors = {args.weights.name: Predictor.load(args.weights)}
    if args.baseline:
        predictors[args.baseline.name] = Predictor.load(args.baseline)
    modes = ["once"] + ["canonical"] * args.canonical + ["level"] * args.level
    columns = [(label, mode) for mode in modes for label in predictors]
    first = predictors[args.weights.name]
    trained = set(first.model.trained_on)
    bodies = list(real_bodies(args.data))
    skeleton = first.skeleton
    synthetic = list(synthetic_samples(30_000, args.synthetic, SampleConfig(n_points=first.n_points, n_queries=2048,
                                                                            pool=first.n_pool)))
    rows = []                                       # (character, kind, angle, column, body error %, pelvis frame error deg)
    for angle in angles:
        rng = np.random.default_rng(5)
        for name, kind, mask, s, vertices, height in inputs(bodies, synthetic, first):
            R = tilt(rng, angle, exactly=True)
            s, vertices = rotated_sample(s, R), vertices @ R.T
            keep = mask & ~skeleton.fingers
            truth = pelvis_frame(s["heads"].astype(np.float64), skeleton)
            first_reading = {label: predictor(s["points"], s["normals"], vertices, pool=sample_pool(s))
                             for label, predictor in predictors.items()}                 # shared by every mode
            for label, mode in columns:
                heads = read(predictors[label], s, vertices, mode, first_reading[label])
                err = 100 * np.linalg.norm(heads - s["heads"], axis=1) / height
                frame_err = rotation_angle(pelvis_frame(heads, skeleton) @ truth.T)
                rows.append((name, kind, angle, (label, mode), float(err[keep].mean()), float(frame_err)))
    title = lambda col: col[0] + MODES[col[1]]
    command = (f"`.venv/bin/python benchmarks/tilt.py --weights {args.weights}" + (f" --baseline {args.baseline}" if args.baseline else "")
               + f" --angles {args.angles}" + (" --canonical" if args.canonical else "") + (" --level" if args.level else "")
               + (f" --synthetic {args.synthetic}" if args.synthetic else "") + "`")
    lines = [f"# Tilted inputs\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. Command: {command}. The dev set's "
             "humanoids, rest and posed inputs (pose seed 0), each tilted about a seeded random axis by the angle: body "
             "bone-head error, % of height, rest / posed, and the pelvis frame's error, degrees (rest / posed; a "
             "reading that stays upright errs by about the tilt)." + (f" The {SYNTHETIC} row: {args.synthetic} samples of data seed "
             "30,000, each in its own random pose, tilted the same way." if synthetic else "") + (TRAINED_NOTE if trained else "") + "\n",
             "| characters | tilt ° | " + " | ".join(f"{title(c)}: body % | {title(c)}: pelvis °" for c in columns) + " |",
             "|---|---|" + "---|---|" * len(columns)]
    groups = [(group, keep, ("rest", "posed")) for group, keep in mean_groups(trained)]
    groups += [(f"{SYNTHETIC} ({args.synthetic})", lambda name: True, ("synthetic",))] if synthetic else []
    for group, keep, kinds in groups:
        for angle in angles:
            cell = lambda col, i: " / ".join(f"{np.mean([r[i] for r in rows if r[1] == kind and r[2] == angle and r[3] == col and keep(r[0])]):.{2 if i == 4 else 1}f}"
                                             for kind in kinds)
            lines.append(f"| {group} | {angle:g} | " + " | ".join(f"{cell(c, 4)} | {cell(c, 5)}" for c in columns) + " |")
    write_results(f"tilt_{args.weights.stem}", lines)


if __name__ == "__main__":
    main()
