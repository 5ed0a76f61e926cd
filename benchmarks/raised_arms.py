"""Characters standing with their arms hung, read again with the arms raised (`rigging.raised_reading`) or not: body
joint error (% of height) of every rig as `animatable rig` makes it, both ways, and how many were raised. The dev
set's humanoids with their upper arms hung 0-75° below horizontal (`benchmarks/stance.py`'s inputs) and in the
eval's posed inputs (pose seeds 0 to --seeds - 1), and held-out synthetic characters standing in the data engine's
stances (`data.poses.stance_pose`, seed 50,000; the arms-down network was trained on such stances).

    .venv/bin/python benchmarks/raised_arms.py [--seeds 2] [--synthetic 40]
"""

import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from animatable import rigging
from animatable.data.poses import lowered_arms
from animatable.eval.evaluate import character_rng, eval_inputs, posed_as
from animatable.geometry import transforms
from animatable.pipeline import load_predictor
from tables import TRAINED_NOTE, dev_and_synthetic_parser, dev_bodies, mean_groups, synthetic_meshes, write_results

ANGLES = (0, 20, 45, 60, 75)
SYNTHETIC_SEED = 50_000


def both_ways(character, truth: np.ndarray, keep: np.ndarray, height: float, predictor) -> tuple:
    """(error without the raised reading, error with it, whether it was raised) for one input."""
    s, out = predictor.skeleton, []
    shipped = rigging.RAISED_UP_TO
    try:
        for up_to in (-np.inf, shipped):                                   # -inf: no reading is raised
            rigging.RAISED_UP_TO = up_to
            _, result = rigging.surest_rig(character, predictor)
            out.append(float(100 * np.linalg.norm(result.posed_bones()[0][:s.n_bones] - truth, axis=1)[keep].mean() / height))
    finally:
        rigging.RAISED_UP_TO = shipped
    return out[0], out[1], bool(result.report["arms_raised"])


def dev_rows(folder: Path, predictor, seeds: int):
    s = predictor.skeleton
    for path, mesh, body, mask in dev_bodies(folder, s):
        bare, keep, height = replace(mesh, rig=None), mask & ~s.fingers, float(np.ptp(body.vertices[:, 1]))
        for angle in ANGLES:
            character, M = posed_as(bare, body, lowered_arms(s, body.heads, (angle, angle)))
            yield path.stem, f"{angle}°", both_ways(character, transforms.apply(M, body.heads[:, None])[:, 0], keep, height, predictor)
        for seed in range(seeds):
            character, heads, _ = eval_inputs(bare, body, character_rng(path.stem, seed))[0]["posed"]
            yield path.stem, "posed", both_ways(character, heads, keep, height, predictor)


def main():
    args = dev_and_synthetic_parser(2, "held-out synthetic characters in stances (needs anny)").parse_args()
    torch.set_num_threads(2)
    predictor = load_predictor()
    trained = set(predictor.model.trained_on)
    rows = list(dev_rows(args.data, predictor, args.seeds))
    for name, mesh, smp in synthetic_meshes(SYNTHETIC_SEED, args.synthetic, predictor, stance=1.0, rest_fraction=0.0):
        keep = smp["bone_mask"] & ~predictor.skeleton.fingers
        rows.append(("synthetic", "stance", both_ways(mesh, smp["heads"], keep, float(smp["posed_height"]), predictor)))
    lines = [f"# Arms raised and read again\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. Command: "
             f"`.venv/bin/python benchmarks/raised_arms.py --seeds {args.seeds} --synthetic {args.synthetic}` (rigged as "
             "`animatable rig` does, with the arms-down network). Body joint error, % of height, without the raised "
             "reading → with it (`rigging.raised_reading`), and how many inputs it raised. The dev set's humanoids with "
             "their upper arms hung at each angle (everything else as rigged) and in the eval's posed inputs (pose seeds "
             f"0–{args.seeds - 1}); {args.synthetic} held-out synthetic characters (seed {SYNTHETIC_SEED:,}) standing in "
             "the data engine's stances." + (TRAINED_NOTE if trained else "") + "\n",
             "| characters | inputs | n | without | with | raised | raised ones, without → with |", "|---|---|---|---|---|---|---|"]

    def row(label: str, kind: str, sel: list) -> str:
        off, on, up = (np.array([r[2][i] for r in sel]) for i in range(3))
        up = up.astype(bool)
        changed = f"{off[up].mean():.2f} → {on[up].mean():.2f}" if up.any() else ""
        return f"| {label} | {kind} | {len(sel)} | {off.mean():.2f} | {on.mean():.2f} | {up.sum()} | {changed} |"

    dev = [r for r in rows if r[0] != "synthetic"]
    for kind in [f"{a}°" for a in ANGLES] + ["posed"]:
        for label, keep in mean_groups(trained):
            sel = [r for r in dev if r[1] == kind and keep(r[0])]
            if sel:
                lines.append(row(label, kind, sel))
    synthetic = [r for r in rows if r[0] == "synthetic"]
    if synthetic:
        lines.append(row("**synthetic held-out**", "stance", synthetic))
    lines += ["", "| character | " + " | ".join(f"{a}°" for a in ANGLES) + " | posed |", "|---|" + "---|" * (len(ANGLES) + 1)]
    for name in sorted({r[0] for r in dev}):
        cells = []
        for kind in [f"{a}°" for a in ANGLES] + ["posed"]:
            sel = [r[2] for r in dev if r[0] == name and r[1] == kind]
            cells.append(" ".join(f"{a:.1f} → {b:.1f}" if up else f"{a:.1f}" for a, b, up in sel))
        lines.append(f"| {name}{' †' if name in trained else ''} | " + " | ".join(cells) + " |")
    write_results("raised_arms", lines)


if __name__ == "__main__":
    main()
