"""Where the spine joints go (`predict.SPINE_LINE`, `predict.on_spine_line`): the shares of the way from the hips
joint to the neck joint at which the synthetic training bodies' rigs put Spine, Spine1 and Spine2 (plain generator,
T-pose, a training seed), then the body joint error (% of height) of every rig as `animatable rig` makes it, with the
network's own spine joints and with them on the line: the dev set's humanoids as `animatable eval` makes its inputs
(rest and posed, several pose seeds) and held-out synthetic characters (meshes, seeds 30,000 and 40,000).

    .venv/bin/python benchmarks/spine_line.py [--seeds 3] [--synthetic 40]
"""

import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from animatable import predict
from animatable.data.real import standard_body
from animatable.data.synthetic import SampleConfig
from animatable.eval.evaluate import character_rng, eval_inputs
from animatable.io import read_character
from animatable.pipeline import load_predictor
from animatable.rigging import surest_rig
from tables import TRAINED_NOTE, dev_and_synthetic_parser, mean_groups, synthetic_meshes, synthetic_samples, write_results

READINGS = {"network's spine joints": {}, "on the line (shipped)": predict.SPINE_LINE}


def training_shares(sk, n: int) -> np.ndarray:
    """(n, S) each SPINE_LINE joint's share of the way from the hips' head to the neck's (projected on that line) in
    the first ``n`` T-posed bodies of the plain generator at training seed 0 (skeleton ``sk``)."""
    ix = lambda name: sk.index(f"mixamorig:{name}")
    out = []
    for s in synthetic_samples(0, n, SampleConfig(n_points=256, n_queries=16, rest_fraction=1.0)):
        hips, neck = s["heads"][ix("Hips")], s["heads"][ix("Neck")]
        d = neck - hips
        out.append([np.dot(s["heads"][ix(b)] - hips, d) / np.dot(d, d) for b in predict.SPINE_LINE])
    return np.array(out)


def errors(character, truth: np.ndarray, keep: np.ndarray, height: float, predictor) -> dict:
    """Body and spine joint errors (% of height) of the rig of ``character``, by reading (READINGS)."""
    s = predictor.skeleton
    spine = np.isin(np.arange(s.n_bones), [s.index(f"mixamorig:{b}") for b in predict.SPINE_LINE]) & keep
    out = {}
    try:
        for label, line in READINGS.items():
            predict.SPINE_LINE = line                                       # `on_spine_line` reads it at each call
            _, result = surest_rig(character, predictor)
            err = 100 * np.linalg.norm(result.posed_bones()[0][:s.n_bones] - truth, axis=1) / height
            out[label] = (float(err[keep].mean()), float(err[spine].mean()))
    finally:
        predict.SPINE_LINE = READINGS["on the line (shipped)"]
    return out


def dev_rows(folder: Path, predictor, seeds: int):
    s = predictor.skeleton
    for path in sorted(folder.glob("*.glb")):
        mesh = read_character(path)
        body, mask = standard_body(mesh, s)
        height = float(np.ptp(body.vertices[:, 1]))
        for seed in range(seeds):
            inputs, _ = eval_inputs(replace(mesh, rig=None), body, character_rng(path.stem, seed))
            for kind in ("rest", "posed")[(seed > 0):]:                      # the rest input is the same each seed
                character, heads, _ = inputs[kind]
                yield path.stem, kind, errors(character, heads, mask & ~s.fingers, height, predictor)


def main():
    args = dev_and_synthetic_parser(3, "held-out synthetic characters per seed (needs anny)").parse_args()
    torch.set_num_threads(2)
    predictor = load_predictor()
    shares = training_shares(predictor.skeleton, args.synthetic)
    trained = set(predictor.model.trained_on)
    rows = list(dev_rows(args.data, predictor, args.seeds))
    for seed in (30_000, 40_000):
        for name, mesh, smp in synthetic_meshes(seed, args.synthetic, predictor):
            keep = smp["bone_mask"] & ~predictor.skeleton.fingers
            rows.append(("synthetic", f"seed {seed}",
                         errors(mesh, smp["heads"], keep, float(smp["posed_height"]), predictor)))
    labels = list(READINGS)
    lines = [f"# Spine joints on the line from the hips to the neck\n\nMachine: {platform.machine()}, 2 CPU cores, no "
             f"GPU. Command: `.venv/bin/python benchmarks/spine_line.py --seeds {args.seeds} --synthetic {args.synthetic}` "
             f"(weights {predict.WEIGHTS.name}, rigged as `animatable rig` does).\n",
             f"The synthetic training bodies (plain generator, T-pose, the first {args.synthetic} of training seed 0) put "
             "their spine joints at these shares of the way from the hips' head to the neck's, mean ± standard deviation: "
             + ", ".join(f"{b} {m:.3f} ± {sd:.3f}" for b, m, sd in zip(predict.SPINE_LINE, shares.mean(0), shares.std(0)))
             + f" (shipped: {', '.join(f'{b} {t:.2f}' for b, t in predict.SPINE_LINE.items())}).\n",
             f"Body joint error / the spine joints' (Spine, Spine1, Spine2 where the rig has them), % of height. The dev "
             f"set's inputs are `animatable eval`'s: each character's rest input and its posed inputs of pose seeds "
             f"0–{args.seeds - 1}; synthetic ones are {args.synthetic} held-out characters of each seed, in the data "
             "engine's poses." + (TRAINED_NOTE if trained else "") + "\n",
             "| characters | inputs | n | " + " | ".join(labels) + " |", "|---|---|---|" + "---|" * len(labels)]

    def row(label: str, sel: list) -> str:
        cells = [f"{np.mean([r[2][k][0] for r in sel]):.2f} / {np.mean([r[2][k][1] for r in sel]):.2f}" for k in labels]
        return f"| {label} | {sel[0][1] if len({r[1] for r in sel}) == 1 else 'all'} | {len(sel)} | " + " | ".join(cells) + " |"

    dev = [r for r in rows if r[0] != "synthetic"]
    for kind in ("rest", "posed"):
        for label, keep in mean_groups(trained) + ([("**mean, trained on**", lambda c: c in trained)] if trained else []):
            sel = [r for r in dev if r[1] == kind and keep(r[0])]
            if sel:
                lines.append(row(label, sel))
    for seed in (30_000, 40_000):
        sel = [r for r in rows if r[0] == "synthetic" and r[1] == f"seed {seed}"]
        if sel:
            lines.append(row(f"**synthetic held-out, seed {seed}**", sel))
    lines += ["", "| character | input | n | " + " | ".join(labels) + " |", "|---|---|---|" + "---|" * len(labels)]
    for name in sorted({r[0] for r in dev}):
        for kind in ("rest", "posed"):
            lines.append(row(name + (" †" if name in trained else ""), [r for r in dev if r[0] == name and r[1] == kind]))
    write_results("spine_line", lines)


if __name__ == "__main__":
    main()
