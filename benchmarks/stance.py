"""Characters modelled in a standing stance rather than a T-pose: the dev set's real humanoids with their upper arms
hung at fixed angles below horizontal in the frontal plane (0° a T-pose, 45° an A-pose, 75° arms down at the sides;
`data.poses.lowered_arms`, measured from where each arm points at rest; every other joint as rigged), each rigged as
`animatable rig` does (`rigging.surest_rig`). Per set of weights and angle: body bone-head error and the arms'
(upper arm, forearm and hand heads), % of height, the learned weights' error against the artist's, and whether the
rig faces the right way, with the turn classifier's log-odds and whether the facing cues split (the report's
``facing_odds``, ``facing_cues_split``).

    .venv/bin/python benchmarks/stance.py --weights animatable/weights/fine_cpu.pt [more weights] [--angles 0,20,45,60,75]
                                          [--turned: each turned half round, facing away; writes stance[...]_turned.md]
"""

import argparse
import os
import platform
from pathlib import Path

import numpy as np
import torch

from animatable import orientation
from animatable.eval.evaluate import stance_of
from animatable.eval.metrics import weight_error
from animatable.eval.real import rolled_up
from animatable.geometry import transforms
from animatable.predict import ARMS_DOWN, FACING, ORIENTERS, WEIGHTS, Predictor
from animatable.rigging import surest_rig
from tables import DEV_SET, TRAINED_NOTE, dev_bodies, mean_groups, results_name, write_results

ARMS = ("Arm", "ForeArm", "Hand")


def stance_row(mesh, body, mask, angle: float, predictor: Predictor, turned: bool = False) -> dict:
    """Errors of the rig of ``mesh`` (a dev character with its standard body and bone mask) posed with its arms hung
    ``angle`` degrees below horizontal (``turned``: and turned half round the up axis, facing away)."""
    sk = predictor.skeleton
    character, M = stance_of(mesh, body, sk, angle, turned)
    _, result = surest_rig(character, predictor)
    K = sk.n_bones                                                          # a base's own joint, if any, comes after
    err = 100 * np.linalg.norm(result.posed_bones()[0][:K] - transforms.apply(M, body.heads[:, None])[:, 0], axis=1)
    err /= np.ptp(body.vertices[:, 1])
    arms = [sk.index(f"mixamorig:{side}{bone}") for side in ("Left", "Right") for bone in ARMS]
    report = result.report
    return {"body": float(err[mask & ~sk.fingers].mean()), "arms": float(err[arms].mean()),
            "weights": weight_error(rolled_up(result.weights[:, :K], sk, mask), body.weights),
            "arms_down": float(report["arms_down"]), "faced": report["turned_around"] == turned,
            "odds": report["facing_odds"], "split": report["facing_cues_split"], "tipped": report["turned_deg"] != 0}


def facing_cell(row: dict) -> str:
    """A `stance_row`'s facing as the table shows it: ✓ or ✗, the classifier's log-odds, s (cues split), t (tipped)."""
    odds = "" if row["odds"] is None else f" {row['odds']:+.1f}"
    return ("✓" if row["faced"] else "✗") + odds + (" s" if row["split"] else "") + (" t" if row["tipped"] else "")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, nargs="+", required=True)
    parser.add_argument("--angles", default="0,20,45,60,75", help="arm angles below horizontal, degrees")
    parser.add_argument("--arms-down", type=Path, default=ARMS_DOWN["standard"],
                        help="the network that reads characters with their arms down again ('none': no second reading)")
    parser.add_argument("--data", type=Path, default=DEV_SET)
    parser.add_argument("--turned", action="store_true", help="each stance turned half round, facing away")
    args = parser.parse_args()
    torch.set_num_threads(2)
    angles = [float(a) for a in args.angles.split(",")]
    arms_down = None if str(args.arms_down) == "none" else args.arms_down
    predictors = {w: Predictor.load(w, orienter=ORIENTERS["standard"], arms_down=arms_down, facing=FACING) for w in args.weights}
    trained = set().union(*(p.model.trained_on for p in predictors.values()))
    rows = []                                                               # (weights, character, angle, row)
    for path, mesh, body, mask in dev_bodies(args.data, next(iter(predictors.values())).skeleton):
        for w, predictor in predictors.items():
            for angle in angles:
                rows.append((w, path.stem, angle, stance_row(mesh, body, mask, angle, predictor, args.turned)))
                print(path.stem, w.stem, angle, rows[-1][3], flush=True)
    command = (f"`.venv/bin/python benchmarks/stance.py --weights {' '.join(map(str, args.weights))} --angles {args.angles} "
               f"--arms-down {os.path.relpath(args.arms_down) if arms_down else 'none'}{' --turned' if args.turned else ''}`")
    lines = [f"# Standing stances\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. Command: {command}. The dev set's "
             f"humanoids with their upper arms hung at each angle below horizontal (0° a T-pose, 45° an A-pose, 75° arms "
             f"down){', turned half round (facing away)' if args.turned else ''}, rigged as `animatable rig` does (the arms-down network: {args.arms_down.name if arms_down else 'none'}): body bone-head error / "
             "the arms' (upper arm, forearm, hand), % of height; then the learned weights' error." + (TRAINED_NOTE if trained else "") + "\n",
             "| weights | characters | " + " | ".join(f"{a:g}°" for a in angles) + " |", "|---|---|" + "---|" * len(angles)]
    mean = lambda w, a, key, keep: np.mean([r[key] for ww, c, aa, r in rows if ww == w and aa == a and keep(c)])
    for w in args.weights:
        for label, keep in mean_groups(trained):
            lines.append(f"| {w.stem} | {label} | " + " | ".join(
                f"{mean(w, a, 'body', keep):.2f} / {mean(w, a, 'arms', keep):.2f}" for a in angles) + " |")
        for label, keep in mean_groups(trained):
            lines.append(f"| {w.stem} | {label}, read by the arms-down network | " + " | ".join(
                f"{mean(w, a, 'arms_down', keep):.0%}" for a in angles) + " |")
        for label, keep in mean_groups(trained):
            lines.append(f"| {w.stem} | {label}, weight error | " + " | ".join(
                f"{mean(w, a, 'weights', keep):.3f}" for a in angles) + " |")
    lines += ["", "| character | weights | " + " | ".join(f"{a:g}°" for a in angles) + " |", "|---|---|" + "---|" * len(angles)]
    for name in sorted({c for _, c, _, _ in rows}):
        for w in args.weights:
            lines.append(f"| {name}{' †' if name in trained else ''} | {w.stem} | " + " | ".join(
                f"{mean(w, a, 'body', lambda c: c == name):.1f} / {mean(w, a, 'arms', lambda c: c == name):.1f}" for a in angles) + " |")
    lines += ["", "Facing: ✓ the rig faces the way the character does, ✗ mirrored; the turn classifier's log-odds for the facing "
              "the rig was given (`facing_odds` in the report; `orientation.faced` turns it round from "
              f"{orientation.FACING_SURE:g}, or from {orientation.FACING_LEAN:g} where the rigging network's facing cues "
              "split, marked s); t: the turn search tipped it too.", "",
              "| character | weights | " + " | ".join(f"{a:g}°" for a in angles) + " |", "|---|---|" + "---|" * len(angles)]
    for name in sorted({c for _, c, _, _ in rows}):
        for w in args.weights:
            lines.append(f"| {name}{' †' if name in trained else ''} | {w.stem} | " + " | ".join(
                facing_cell(r) for ww, c, _, r in rows if ww == w and c == name) + " |")
    for w in args.weights:
        faced = [r["faced"] for ww, _, _, r in rows if ww == w]
        lines.append(f"\n{w.stem}: {sum(faced)} of {len(faced)} rigs face the right way.")
    name = (results_name("stance", args.weights[0], WEIGHTS) if len(args.weights) == 1
            else "stance_" + "_".join(w.stem for w in args.weights))
    shipped = arms_down is not None and Path(arms_down).resolve() == ARMS_DOWN["standard"].resolve()
    write_results(name + ("_alone" if arms_down is None else "" if shipped else f"_{Path(arms_down).stem}")
                  + ("_turned" if args.turned else ""), lines)


if __name__ == "__main__":
    main()
