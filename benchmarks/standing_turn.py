"""The coarse stage's one job: how far off upright (facing +Z) is a character after it stands it up? On held-out
synthetic characters and on the dev set's real humanoids, each posed (seeded random pose at half the joint limits)
and turned by a seeded random 3D rotation; also how far it turns characters that already stand upright.

    .venv/bin/python benchmarks/standing_turn.py [--coarse animatable/weights/coarse_cpu.pt] [--data ../shared/data/characters/humanoid]

The error is the angle between the turn the coarse stage finds and the one the true torso joints give (the same
least-squares fit to the template), in degrees. Turns within `rigging.SNAP` degrees of a quarter-turn orientation snap to it.
"""

import argparse
import platform
from pathlib import Path

import numpy as np
import torch

from animatable.data.poses import random_pose
from animatable.data.real import standard_body
from animatable.data.shards import AnnySource, sample_at
from animatable.data.synthetic import SampleConfig, pose_transforms, posed_sample
from animatable.geometry import transforms
from animatable.geometry.rotations import aligning_rotation, random_rotation
from animatable.io import read_character
from animatable.predict import COARSE_WEIGHTS, Predictor
from animatable.rigging import SNAP, TORSO, standing_turn

HERE = Path(__file__).resolve().parent


def angle(R: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))))


def turn_error(coarse: Predictor, sample: dict, T: np.ndarray) -> tuple[float, float]:
    """(error, found angle) in degrees for a sample turned by T (3, 3)."""
    short = [n.split(":")[-1] for n in coarse.skeleton.names]
    idx = [short.index(n) for n in TORSO]
    points, normals, heads = sample["points"] @ T.T, sample["normals"] @ T.T, sample["heads"] @ T.T
    R, found = standing_turn(coarse, points.astype(np.float64), normals.astype(np.float64))
    truth = aligning_rotation(heads[idx], coarse.skeleton.heads[idx])
    return angle(R @ truth.T), found


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--coarse", type=Path, default=COARSE_WEIGHTS)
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
        rows.append(("synthetic", f"#{i}", *turn_error(coarse, s, random_rotation(rng)), *turn_error(coarse, s, np.eye(3))))
    for path in sorted(args.data.glob("*.glb")) if args.data.exists() else []:
        try:
            body, mask = standard_body(read_character(path), coarse.skeleton)
        except ValueError:                                                  # no hips joint: not comparable
            continue
        s = posed_sample(body, random_pose(body.skeleton, rng, intensity=0.5), rng, cfg, mask)
        rows.append(("real", path.stem, *turn_error(coarse, s, random_rotation(rng)), *turn_error(coarse, s, np.eye(3))))
    print(f"machine: {platform.machine()}, 2 CPU cores, no GPU; command: benchmarks/standing_turn.py --coarse {args.coarse}\n")
    print("| set | character | turned: error ° | upright: error ° | upright: turn found ° |\n|---|---|---|---|---|")
    for kind, name, err, _, up_err, up_found in rows:
        if kind == "real":
            print(f"| {kind} | {name} | {err:.1f} | {up_err:.1f} | {up_found:.1f} |")
    for kind in ("synthetic", "real"):
        sel = [r for r in rows if r[0] == kind]
        if sel:
            e, f = np.array([r[2] for r in sel]), np.array([r[5] for r in sel])
            print(f"| **{kind}, {len(sel)}** | median / max | {np.median(e):.1f} / {e.max():.1f} (≤ 20°: {(e <= 20).mean():.0%}) | "
                  f"{np.median([r[4] for r in sel]):.1f} | {np.median(f):.1f} / {f.max():.1f} (turned: {(f > 0).sum()}) |")


if __name__ == "__main__":
    main()
