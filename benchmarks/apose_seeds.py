"""The eval's A-pose input (`eval.evaluate.eval_inputs`: each dev-set humanoid's rest input with its upper arms hung
45°), or its rest or posed input (``--input``), rigged with other surface-sample draws (`RigOptions.seed`; the eval's
is 0), without and with the raised reading (`rigging.raised_reading`): body joint error (% of height) per character
and seed, and whether it was stood up.

    .venv/bin/python benchmarks/apose_seeds.py [--seeds 1,2,3] [--input A-pose]   # results/apose_seeds.md
    .venv/bin/python benchmarks/apose_seeds.py --input posed                      # results/posed_seeds.md
"""

import argparse
import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from animatable import rigging
from animatable.eval.evaluate import character_rng, eval_inputs
from animatable.pipeline import load_predictor
from tables import DEV_SET, TRAINED_NOTE, dev_bodies, mean_groups, write_results


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=DEV_SET)
    parser.add_argument("--seeds", default="1,2,3", help="surface-sample seeds")
    parser.add_argument("--input", default="A-pose", choices=("A-pose", "rest", "posed"), help="which eval input")
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = load_predictor()
    s, seeds = predictor.skeleton, [int(x) for x in args.seeds.split(",")]
    trained, rows, shipped = set(predictor.model.trained_on), [], rigging.RAISED_UP_TO
    for path, mesh, body, mask in dev_bodies(args.data, s):
        character, heads, _ = eval_inputs(replace(mesh, rig=None), body, character_rng(path.stem))[0][args.input]
        height = float(np.ptp(body.vertices[:, 1]))
        for seed in seeds:
            out = []
            try:
                for up_to in (-np.inf, shipped):                               # -inf: no reading is raised
                    rigging.RAISED_UP_TO = up_to
                    _, result = rigging.surest_rig(character, predictor, rigging.RigOptions(seed=seed))
                    err = 100 * np.linalg.norm(result.posed_heads()[:s.n_bones] - heads, axis=1) / height
                    out.append(float(err[mask & ~s.fingers].mean()))
            finally:
                rigging.RAISED_UP_TO = shipped
            rows.append((path.stem, seed, *out, result.report["turned_deg"]))
    lines = [f"# The {args.input} input over sample draws\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. Command: "
             f"`.venv/bin/python benchmarks/apose_seeds.py --seeds {args.seeds} --input {args.input}`. The eval's "
             f"{args.input} input rigged as "
             "`animatable rig` does with each surface-sample seed (the eval's own is 0): body joint error, % of height, "
             "without the raised reading → with it; degrees the turn search turned it (0: left upright, as it is)."
             + (TRAINED_NOTE if trained else "") + "\n",
             "| characters | n | without → with |", "|---|---|---|"]
    for label, keep in mean_groups(trained) + [("**mean, none stood up**", None)]:
        sel = [r for r in rows if (keep(r[0]) if keep else r[4] == 0)]
        lines.append(f"| {label} | {len(sel)} | {np.mean([r[2] for r in sel]):.2f} → {np.mean([r[3] for r in sel]):.2f} |")
    lines += ["", "| character | " + " | ".join(f"seed {x}" for x in seeds) + " |", "|---|" + "---|" * len(seeds)]
    for name in sorted({r[0] for r in rows}):
        cells = [f"{a:.1f} → {b:.1f}" + (f" (turned {t:.0f}°)" if t else "") for n, _, a, b, t in rows if n == name]
        lines.append(f"| {name}{' †' if name in trained else ''} | " + " | ".join(cells) + " |")
    write_results("apose_seeds" if args.input == "A-pose" else f"{args.input}_seeds", lines)


if __name__ == "__main__":
    main()
