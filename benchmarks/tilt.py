"""Characters that do not stand quite upright: the dev set's real humanoids, rest and posed inputs (`eval.real`),
each tilted about a seeded random axis by a fixed angle, read once by each set of weights (`Predictor`, as the rig
reads them). Body bone-head error, % of height, and how far the reading's pelvis frame lies from the true one
(degrees: thighs' heads right to left, hips to neck up), which tells whether a re-reading in the frame of the first
reading's pelvis (the paper's canonical transform, §3.3) could undo the tilt: only if the reading tilts with the body.
``--canonical`` adds that re-reading as a column.

    .venv/bin/python benchmarks/tilt.py --weights animatable/weights/fine_cpu.pt [--baseline W] [--angles 0,10,20,30] [--canonical]
"""

import argparse
import platform
from pathlib import Path

import numpy as np
import torch

from animatable.data.batches import sample_pool
from animatable.data.poses import tilt
from animatable.data.real import real_bodies
from animatable.data.synthetic import rotated_sample
from animatable.eval.real import real_inputs
from animatable.geometry.rotations import rotation_angle
from animatable.predict import Predictor
from tables import DEV_SET, TRAINED_NOTE, mean_groups, write_results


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


def read(predictor: Predictor, s: dict, vertices: np.ndarray, canonical: bool) -> np.ndarray:
    """(K, 3) bone heads of one sample, read once; with ``canonical``, read again with the input turned so that the
    first reading's pelvis frame is the template's, and turned back."""
    p = predictor(s["points"], s["normals"], vertices, pool=sample_pool(s))
    if not canonical:
        return p.heads
    sk = predictor.skeleton
    C = pelvis_frame(sk.heads, sk).T @ pelvis_frame(p.regressed, sk)                # (3, 3) input -> canonical
    turned = rotated_sample(s, C)
    return predictor(turned["points"], turned["normals"], vertices @ C.T, pool=sample_pool(turned)).heads @ C


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, required=True)
    parser.add_argument("--baseline", type=Path)
    parser.add_argument("--angles", default="0,10,20,30")
    parser.add_argument("--canonical", action="store_true")
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    angles = [float(a) for a in args.angles.split(",")]
    predictors = {args.weights.name: Predictor.load(args.weights)}
    if args.baseline:
        predictors[args.baseline.name] = Predictor.load(args.baseline)
    columns = [(label, False) for label in predictors] + ([(label, True) for label in predictors] if args.canonical else [])
    trained = set(predictors[args.weights.name].model.trained_on)
    bodies = list(real_bodies(args.data))
    rows = []                                       # (character, kind, angle, column, body error %, pelvis frame error deg)
    for angle in angles:
        rng = np.random.default_rng(5)
        for body, mask, kind, s, vertices, _ in real_inputs(bodies, predictors[args.weights.name].n_points, 0,
                                                            predictors[args.weights.name].n_pool):
            R = tilt(rng, angle, exactly=True)
            s, vertices = rotated_sample(s, R), vertices @ R.T
            name, keep = Path(body.info["source"]).stem, mask & ~body.skeleton.fingers
            height = np.ptp(body.vertices[:, 1])
            truth = pelvis_frame(s["heads"].astype(np.float64), body.skeleton)
            for label, canonical in columns:
                heads = read(predictors[label], s, vertices, canonical)
                err = 100 * np.linalg.norm(heads - s["heads"], axis=1) / height
                frame_err = rotation_angle(pelvis_frame(heads, body.skeleton) @ truth.T)
                rows.append((name, kind, angle, (label, canonical), float(err[keep].mean()), float(frame_err)))
    title = lambda col: col[0] + (", re-read in its pelvis frame" if col[1] else "")
    command = (f"`.venv/bin/python benchmarks/tilt.py --weights {args.weights}" + (f" --baseline {args.baseline}" if args.baseline else "")
               + f" --angles {args.angles}" + (" --canonical" if args.canonical else "") + "`")
    lines = [f"# Tilted inputs\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. Command: {command}. The dev set's "
             "humanoids, rest and posed inputs (pose seed 0), each tilted about a seeded random axis by the angle: body "
             "bone-head error, % of height, rest / posed, and the pelvis frame's error, degrees (rest / posed; a "
             "reading that stays upright errs by about the tilt)." + (TRAINED_NOTE if trained else "") + "\n",
             "| characters | tilt ° | " + " | ".join(f"{title(c)}: body % | {title(c)}: pelvis °" for c in columns) + " |",
             "|---|---|" + "---|---|" * len(columns)]
    for group, keep in mean_groups(trained):
        for angle in angles:
            cell = lambda col, i: " / ".join(f"{np.mean([r[i] for r in rows if r[1] == kind and r[2] == angle and r[3] == col and keep(r[0])]):.{2 if i == 4 else 1}f}"
                                             for kind in ("rest", "posed"))
            lines.append(f"| {group} | {angle:g} | " + " | ".join(f"{cell(c, 4)} | {cell(c, 5)}" for c in columns) + " |")
    write_results(f"tilt_{args.weights.stem}", lines)


if __name__ == "__main__":
    main()
