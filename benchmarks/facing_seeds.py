"""Does the facing check (`orientation.turned_around`) give the same answer whatever the surface samples? The dev
set's humanoids as `animatable rig --upright` reads them (the shipped networks; only the facing check acts), rest
and posed (`eval.evaluate.posed_input`, pose seeds 0 to --poses - 1), each facing +Z as it comes and turned half
round the up axis (facing away), each read with sample seeds 0 to --seeds - 1 (`RigOptions.seed`). A check that
flips with the samples is a coin toss on a character it has not seen.

    .venv/bin/python benchmarks/facing_seeds.py [--seeds 3] [--poses 2] [--out NAME]
                                        # writes benchmarks/results/facing_seeds.md (NAME.md with --out)

Per input and sample seed: ✓ right (facing away turned round, facing +Z left), ✗ wrong, w: the report's "facing
uncertain" warning.
"""

import argparse
import platform
from dataclasses import replace

import numpy as np
import torch

from animatable.eval.evaluate import character_rng, posed_input
from animatable.orientation import HALF_TURN
from animatable.pipeline import load_predictor
from animatable.rigging import RigOptions, character_reading
from tables import DEV_SET, dev_bodies, write_results


def inputs(mesh, body, name: str, poses: int) -> dict:
    """The rig-less character at rest and in each eval pose, by kind."""
    bare = replace(mesh, rig=None)
    return {"rest": bare, **{f"posed {p}": posed_input(bare, body, character_rng(name, p))[0] for p in range(poses)}}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--poses", type=int, default=2)
    parser.add_argument("--out", default="facing_seeds")
    args = parser.parse_args()
    if not DEV_SET.exists():
        raise SystemExit(f"facing_seeds.py: {DEV_SET} not found (the dev set, ../shared beside the repo)")
    torch.set_num_threads(2)
    predictor = load_predictor()
    rows = []                                               # (character, kind, faces, [(right, warned)] per seed)
    for path, mesh, body, _ in dev_bodies(DEV_SET, predictor.skeleton):
        for kind, character in inputs(mesh, body, path.stem, args.poses).items():
            for faces, M in (("+Z", np.eye(3)), ("-Z", HALF_TURN)):
                turned = replace(character, vertices=character.vertices @ M.T, normals=None)
                seen = []
                for seed in range(args.seeds):
                    reading = character_reading(turned, predictor, RigOptions(seed=seed, upright=True))
                    seen.append((reading.around == (faces == "-Z"), reading.facing_doubt))
                rows.append((path.stem, kind, faces, seen))
    mark = lambda right, warned: ("✓" if right else "✗") + ("w" if warned else "")
    lines = ["# Facing check over sample seeds", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/facing_seeds.py "
             f"--seeds {args.seeds} --poses {args.poses}`. The dev set's humanoids as `animatable rig --upright` reads "
             "them, rest and posed as `animatable eval` poses them, facing +Z and turned half round (facing away), "
             f"read with sample seeds 0-{args.seeds - 1}. ✓ right, ✗ wrong, w warned (\"facing uncertain\").", "",
             "| character | input | facing +Z | facing away |", "|---|---|---|---|"]
    for i in range(0, len(rows), 2):
        (name, kind, _, plus), (_, _, _, away) = rows[i], rows[i + 1]
        lines.append(f"| {name} | {kind} | {' '.join(mark(*s) for s in plus)} | {' '.join(mark(*s) for s in away)} |")
    for kind in ("rest", "posed"):
        for faces, label in (("+Z", "facing +Z"), ("-Z", "facing away")):
            seen = [s for r in rows if r[1].startswith(kind) and r[2] == faces for s in r[3]]
            if seen:
                lines.append(f"| **all** | **{kind}, {label}** | **{sum(r for r, _ in seen)} of {len(seen)} right, "
                             f"{sum(w for _, w in seen)} warned, {sum(not r and not w for r, w in seen)} wrong unwarned** | |")
    write_results(args.out, lines)


if __name__ == "__main__":
    main()
