"""The coarse stage's one job: does it find which way up a character is? On held-out synthetic characters and on
the dev set's real humanoids, each posed (seeded random pose at half the joint limits) and turned the way files
come (one of the 24 quarter-turn orientations, jittered up to 20 degrees, as the coarse stage is trained); also
whether it leaves characters that already stand upright alone.

    .venv/bin/python benchmarks/standing_turn.py --coarse runs/coarse_cpu/best_fp16.pt [--data ../shared/data/characters/humanoid]

Right: the turn it finds snaps to the same quarter-turn orientation as the turn the true torso joints give (the
same least-squares fit to the template); error: the angle between the two, in degrees.
"""

import argparse
import platform
from pathlib import Path

import numpy as np
import torch

from animatable.data.poses import random_pose, whole_body_turn
from animatable.data.real import standard_body
from animatable.data.shards import AnnySource, sample_at
from animatable.data.synthetic import SampleConfig, posed_sample
from animatable.geometry.rotations import aligning_rotation, nearest_quarter_turn, rotation_angle
from animatable.io import read_character
from animatable.predict import COARSE_WEIGHTS, Predictor
from animatable.rigging import TORSO, standing_turn

HERE = Path(__file__).resolve().parent


def turn_error(coarse: Predictor, sample: dict, T: np.ndarray) -> tuple[bool, float, float]:
    """(right orientation, error, angle turned) in degrees for a sample turned by T (3, 3)."""
    short = [n.split(":")[-1] for n in coarse.skeleton.names]
    idx = [short.index(n) for n in TORSO]
    points, normals, heads = sample["points"] @ T.T, sample["normals"] @ T.T, sample["heads"] @ T.T
    R, found = standing_turn(coarse, points.astype(np.float64), normals.astype(np.float64))
    truth = aligning_rotation(heads[idx], coarse.skeleton.heads[idx])
    snapped, _ = nearest_quarter_turn(truth)
    return bool(rotation_angle(R @ snapped.T) < 1e-6 or rotation_angle(R @ truth.T) < 20), float(rotation_angle(R @ truth.T)), found


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--coarse", type=Path, default=COARSE_WEIGHTS, help="default: the shipped weights, when there are")
    parser.add_argument("--data", type=Path, default=HERE.parent.parent / "shared/data/characters/humanoid")
    parser.add_argument("--synthetic", type=int, default=32)
    args = parser.parse_args()
    torch.set_num_threads(2)
    coarse = Predictor.load(args.coarse, coarse=None)
    rng = np.random.default_rng(0)
    cfg = SampleConfig(n_points=coarse.n_points, n_queries=16)
    rows = []
    source = AnnySource()
    for i in range(args.synthetic):
        s = sample_at(source, 20_000, i, cfg)
        rows.append(("synthetic", f"#{i}", *turn_error(coarse, s, whole_body_turn(rng)), *turn_error(coarse, s, np.eye(3))))
    for path in sorted(args.data.glob("*.glb")) if args.data.exists() else []:
        try:
            body, mask = standard_body(read_character(path), coarse.skeleton)
        except ValueError:                                                  # no hips joint: not comparable
            continue
        s = posed_sample(body, random_pose(body.skeleton, rng, intensity=0.5), rng, cfg, mask)
        rows.append(("real", path.stem, *turn_error(coarse, s, whole_body_turn(rng)), *turn_error(coarse, s, np.eye(3))))
    print(f"machine: {platform.machine()}, 2 CPU cores, no GPU; command: benchmarks/standing_turn.py --coarse {args.coarse}\n")
    print("| set | character | turned input: right way up | error ° | upright input: left alone | turned ° |\n|---|---|---|---|---|---|")
    for kind, name, right, err, _, _, _, up_found in rows:
        if kind == "real":
            print(f"| {kind} | {name} | {'yes' if right else 'no'} | {err:.0f} | {'yes' if up_found == 0 else 'no'} | {up_found:.0f} |")
    for kind in ("synthetic", "real"):
        sel = [r for r in rows if r[0] == kind]
        if sel:
            print(f"| **{kind}, {len(sel)}** | | **{sum(r[2] for r in sel)} of {len(sel)}** | median {np.median([r[3] for r in sel]):.0f} | "
                  f"**{sum(r[7] == 0 for r in sel)} of {len(sel)}** | |")


if __name__ == "__main__":
    main()
