"""What reading a doubted rig again at other unit-frame shrinks buys (`rigging.surest_rig`, `rigging.REFRAMES`): the
dev set's humanoids as `animatable eval` makes its inputs (rest and posed, several seeds) and held-out synthetic
characters (meshes, seeds 30,000 and 40,000), each rigged as `animatable rig` rigs it. For the inputs whose first rig
the stretch check doubts, the body joint error (% of height) as first rigged and as kept, and what the confidence,
the least stretch or hindsight (the best of the readings) would have picked.

    .venv/bin/python benchmarks/reframe.py [--seeds 3] [--synthetic 150]
"""

import argparse
import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from animatable.data.real import standard_body
from animatable.eval.evaluate import character_rng, eval_inputs
from animatable.io import read_character
from animatable.pipeline import load_predictor
from animatable.rigging import REFRAMES, STRETCHED, reframed_rigs
from tables import DEV_SET, synthetic_meshes, write_results


def tries(character, predictor) -> list[dict]:
    """The first rig's body heads, stretch and confidence; for a doubted one, also each of REFRAMES' (in order)."""
    return [{"heads": result.posed_bones()[0], "stretched": result.report["stretched"],
             "confidence": result.report["confidence"]} for _, result, _ in reframed_rigs(character, predictor)]


def errors(readings: list[dict], truth: np.ndarray, keep: np.ndarray, height: float) -> list[dict]:
    return [{**r, "err": float(100 * np.linalg.norm(r["heads"] - truth, axis=1)[keep].mean() / height)} for r in readings]


def dev_rows(folder: Path, predictor, seeds: int):
    s = predictor.skeleton
    for seed in range(seeds):
        for path in sorted(folder.glob("*.glb")):
            mesh = read_character(path)
            body, mask = standard_body(mesh, s)
            inputs, _ = eval_inputs(replace(mesh, rig=None), body, character_rng(path.stem, seed))
            for kind in ("rest", "posed"):
                character, heads, _ = inputs[kind]
                yield f"{path.stem} {kind} #{seed}", errors(tries(character, predictor), heads, mask & ~s.fingers,
                                                            float(np.ptp(body.vertices[:, 1])))


def synthetic_rows(predictor, n: int):
    for seed in (30_000, 40_000):
        for name, mesh, smp in synthetic_meshes(seed, n, predictor):
            keep = smp["bone_mask"] & ~predictor.skeleton.fingers
            yield name, errors(tries(mesh, predictor), smp["heads"], keep, float(smp["posed_height"]))


PICKS = {"first rig": lambda t: t[0], "surest (shipped)": lambda t: max(t, key=lambda r: r["confidence"]),
         "least stretch": lambda t: min(t, key=lambda r: r["stretched"]), "hindsight": lambda t: min(t, key=lambda r: r["err"])}


def summary(label: str, rows: list) -> list[str]:
    doubted = [t for _, t in rows if len(t) > 1]
    out = []
    for name, pick in PICKS.items():
        kept = [pick(t)["err"] for t in doubted]
        better = sum(k < t[0]["err"] - 0.05 for k, t in zip(kept, doubted))
        worse = sum(k > t[0]["err"] + 0.05 for k, t in zip(kept, doubted))
        every = np.mean([pick(t)["err"] if len(t) > 1 else t[0]["err"] for _, t in rows])
        out.append(f"| {label} | {len(rows)} | {len(doubted)} | {name} | {np.mean(kept) if kept else float('nan'):.2f} | "
                   f"{better} | {worse} | {every:.3f} |")
    return out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=DEV_SET)
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--synthetic", type=int, default=150, help="held-out synthetic characters per seed (needs anny)")
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = load_predictor()
    dev = list(dev_rows(args.data, predictor, args.seeds)) if args.data.exists() else []
    synthetic = list(synthetic_rows(predictor, args.synthetic)) if args.synthetic else []
    lines = ["# Reading a doubted rig again at other frames", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/reframe.py "
             f"--seeds {args.seeds} --synthetic {args.synthetic}`. Each input rigged as `animatable rig` rigs it; where "
             f"the stretch check doubts the rig (more than {STRETCHED} of the surface stretched by 1.5x), it is read "
             f"again with its samples shrunk by each of {', '.join(map(str, REFRAMES))} (the weights' own: "
             f"{predictor.frame}), and one of the four readings is kept by the rule named. Body joint error, % of "
             "height; better / worse: by more than 0.05 against the first rig; \"all inputs\": the mean over every "
             "input, doubted or not.", "",
             "| inputs | n | doubted | kept by | doubted: body joints % | better | worse | all inputs: body joints % |",
             "|---|---|---|---|---|---|---|---|"]
    if dev:
        seeds = f"seeds 0–{args.seeds - 1}"
        new = [(name, t) for name, t in dev if name.split()[0] not in set(predictor.model.trained_on)]
        lines += summary(f"dev set, rest and posed, {seeds}", dev)
        lines += summary(f"dev set, posed, never trained on, {seeds}", [(n, t) for n, t in new if " posed " in n])
    if synthetic:
        lines += summary("held-out synthetic (seeds 30,000, 40,000)", synthetic)
    lines += ["", "Doubted inputs, body joint error % per reading (first rig, then " + ", ".join(map(str, REFRAMES)) +
              "; confidence in brackets):", "", "| input | readings |", "|---|---|"]
    lines += [f"| {name} | " + ", ".join(f"{r['err']:.1f} ({r['confidence']:.2f})" for r in t) + " |"
              for name, t in dev + synthetic if len(t) > 1]
    write_results("reframe", lines)


if __name__ == "__main__":
    main()
