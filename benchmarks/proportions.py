"""Body proportions the synthetic engine draws against the dev set's: the heights of the hips and of the head's base
and the legs' spread (half the distance between the thighs' heads) as shares of the character's height, for each
build of the cartoon draw (`data.bodies.random_bone_scales`: plain, chibi, short-legged), over random anny bodies stood on the floor in the T-pose; and for each real humanoid.

    .venv/bin/python benchmarks/proportions.py --n 200      # writes benchmarks/results/proportions.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from tables import DEV_SET, write_results


def shares(body) -> tuple[float, float, float]:
    """(hips, head base) heights above the lowest vertex and the legs' spread, as shares of the height."""
    s = body.skeleton
    y = body.heads[[s.index("mixamorig:Hips"), s.index("mixamorig:Head")], 1] - body.vertices[:, 1].min()
    spread = np.ptp(body.heads[[s.index("mixamorig:LeftUpLeg"), s.index("mixamorig:RightUpLeg")], 0]) / 2
    return tuple(np.append(y, spread) / np.ptp(body.vertices[:, 1]))


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    from animatable.data.bodies import BUILDS, AnnyBodies, on_the_floor, random_bone_scales, stylised

    rng = np.random.default_rng(0)
    bodies = AnnyBodies().bodies(rng.random((8, 6)))
    lines = ["# Body proportions: synthetic draws against the dev set", "",
             f"Machine: the project's, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/proportions.py --n {args.n}`. "
             "Heights of the hips joint and of the head bone's base above the feet, and the legs' spread (half the "
             f"distance between the thighs' heads), as shares of the character's height; synthetic: {args.n} draws over "
             "8 random anny bodies in the T-pose (strength as in training: "
             "√U for the plain draw, 1 for the others; `data.bodies.BUILDS`).", "",
             "| draw | hips: min | 5 % | median | 95 % | head base: min | 5 % | median | 95 % "
             "| leg spread: min | 5 % | median | 95 % | max |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for build in BUILDS:
        got = np.array([shares(on_the_floor(stylised(bodies[i % 8], random_bone_scales(
            bodies[0].skeleton, rng, strength=np.sqrt(rng.random()) if build == "plain" else 1.0, build=build))))
            for i in range(args.n)])
        q = np.percentile(got, [0, 5, 50, 95, 100], axis=0)
        lines.append(f"| {build} | " + " | ".join(f"{v:.2f}" for v in q[:4, 0]) + " | "
                     + " | ".join(f"{v:.2f}" for v in q[:4, 1]) + " | " + " | ".join(f"{v:.3f}" for v in q[:, 2]) + " |")
    if args.data.is_dir():
        from animatable.data.real import real_bodies

        lines += ["", "| dev set character | hips | head base | leg spread |", "|---|---|---|---|"]
        for body, mask in real_bodies(args.data):
            hips, head, spread = shares(body)
            lines.append(f"| {Path(body.info['source']).stem} | {hips:.2f} | {head:.2f} | {spread:.3f} |")
    write_results("proportions", lines)


if __name__ == "__main__":
    main()
