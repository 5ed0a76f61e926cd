"""Body proportions the synthetic engine draws against the dev set's: the heights of the hips and of the head's base
the legs' spread (half the distance between the thighs' heads) and the arm's reach (shoulder joint to wrist along the
arm) as shares of the character's height, how much of that reach the upper arm is and the width over the height, for each
build of the cartoon draw (`data.bodies.random_bone_scales`: plain, chibi, short-legged), over random anny bodies stood on the floor in the T-pose; and for each real humanoid.

    .venv/bin/python benchmarks/proportions.py --n 200      # writes benchmarks/results/proportions.md
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from tables import DEV_SET, write_results


def shares(body) -> tuple[float, float, float, float, float, float]:
    """(hips, head base) heights above the lowest vertex, the legs' spread and the left arm's reach, as shares of the
    height, the upper arm's share of the reach, and the width (x) over the height."""
    s = body.skeleton
    y = body.heads[[s.index("mixamorig:Hips"), s.index("mixamorig:Head")], 1] - body.vertices[:, 1].min()
    spread = np.ptp(body.heads[[s.index("mixamorig:LeftUpLeg"), s.index("mixamorig:RightUpLeg")], 0]) / 2
    arm = body.heads[[s.index(f"mixamorig:Left{b}") for b in ("Arm", "ForeArm", "Hand")]]
    upper, fore = np.linalg.norm(np.diff(arm, axis=0), axis=1)
    height = np.ptp(body.vertices[:, 1])
    span = np.ptp(body.vertices[:, 0]) / height
    return (*(np.append(y, [spread, upper + fore]) / height), upper / (upper + fore), span)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--n", type=int, default=200)
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    from animatable.data.bodies import (BUILDS, AnnyBodies, long_armed, on_the_floor, random_bone_scales, shifted_joints,
                                         stylised)

    rng = np.random.default_rng(0)
    bodies = AnnyBodies().bodies(rng.random((8, 6)))
    lines = ["# Body proportions: synthetic draws against the dev set", "",
             f"Machine: the project's, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/proportions.py --n {args.n}`. "
             "Heights of the hips joint and of the head bone's base above the feet, and the legs' spread (half the "
             f"distance between the thighs' heads), as shares of the character's height; synthetic: {args.n} draws over "
             "8 random anny bodies in the T-pose (strength as in training: "
             "√U for the plain draw, 1 for the others; `data.bodies.BUILDS`; \"joints shifted\": "
             "the plain draw with elbows, knees and spine joints moved along their chains, `data.bodies.shifted_joints`; "
             "\"long arms\": with long arms and big hands, `data.bodies.long_armed`). "
             "Reach: the left arm from its shoulder joint to the wrist, as a share of the height; upper arm: the share "
             "of that reach before the elbow; width: the character's x extent over its height (T-pose; the dev set's "
             "characters in their bind pose).", "",
             "| draw | hips: min | 5 % | median | 95 % | head base: min | 5 % | median | 95 % "
             "| leg spread: min | 5 % | median | 95 % | max | reach: 5 % | median | 95 % | max "
             "| upper arm: min | 5 % | median | 95 % | max | width: 5 % | median | 95 % | max |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    skeleton = bodies[0].skeleton
    for build, shift in [*((b, None) for b in BUILDS), ("plain", "joints shifted"), ("plain", "long arms")]:
        def scales():
            s = random_bone_scales(skeleton, rng, strength=np.sqrt(rng.random()) if build == "plain" else 1.0, build=build)
            return s if shift is None else {"joints shifted": shifted_joints, "long arms": long_armed}[shift](skeleton, s, rng)
        got = np.array([shares(on_the_floor(stylised(bodies[i % 8], scales()))) for i in range(args.n)])
        q = np.percentile(got, [0, 5, 50, 95, 100], axis=0)
        lines.append(f"| {build}{', ' + shift if shift else ''} | " + " | ".join(f"{v:.2f}" for v in q[:4, 0]) + " | "
                     + " | ".join(f"{v:.2f}" for v in q[:4, 1]) + " | " + " | ".join(f"{v:.3f}" for v in q[:, 2]) + " | "
                     + " | ".join(f"{v:.2f}" for v in q[1:, 3]) + " | " + " | ".join(f"{v:.2f}" for v in q[:, 4]) + " | "
                     + " | ".join(f"{v:.2f}" for v in q[1:, 5]) + " |")
    if args.data.is_dir():
        from animatable.data.real import real_bodies

        lines += ["", "| dev set character | hips | head base | leg spread | reach | upper arm | width |",
                  "|---|---|---|---|---|---|---|"]
        for body, mask in real_bodies(args.data):
            hips, head, spread, reach, upper, width = shares(body)
            lines.append(f"| {Path(body.info['source']).stem} | {hips:.2f} | {head:.2f} | {spread:.3f} | {reach:.2f} "
                         f"| {upper:.2f} | {width:.2f} |")
    write_results("proportions", lines)


if __name__ == "__main__":
    main()
