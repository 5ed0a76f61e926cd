"""Which way up is a character? The turn search (`orientation.stood_up`: the quarter-turn orientation whose blend
weights the fine stage is surest of) on held-out synthetic characters and on the dev set's real humanoids, each
posed (seeded random pose at half the joint limits) and turned the way files come (one of the 24 quarter-turn
orientations, jittered up to 20 degrees); also whether it leaves characters that already stand upright alone.

    .venv/bin/python benchmarks/standing_turn.py [--weights FILE] [--synthetic 32] [--seed 30000]
                                                 [--data ../shared/data/characters/humanoid]
                                                 # writes results/standing_turn_<weights>[_<seed>].md

It reads `stood_up` alone, on bare surface points, with one network (default: the shipped orientation network,
which decides orientation in `animatable rig`); `posed_orientation.py` reads what the rig does as a whole.

Right way up: the input turned by the search lies within 45 degrees of upright and facing +Z (its nearest quarter
turn is none). The margins (`orientation.TURN_MARGIN`, `confidence.BODY_UNSURE`) were chosen on synthetic seed 20,000 (16) and the
dev set; the default seed 30,000 is fresh.
"""

import platform
import time

import numpy as np
import torch

from animatable.data.poses import random_pose, whole_body_turn
from animatable.data.synthetic import SampleConfig, posed_sample
from animatable.geometry.rotations import nearest_quarter_turn
from animatable.io import Frame, Splats
from animatable.predict import Predictor
from animatable.orientation import STANDING_ENTROPY, Reading, stood_up
from tables import character_parser, dev_bodies, synthetic_samples, write_results



def stands(predictor: Predictor, sample: dict, T: np.ndarray) -> tuple[bool, float, float, float]:
    """(right way up after the search, angle turned in degrees, seconds with the first reading, the weights' entropy
    as it comes, as the search scores it) for a sample turned by T (3, 3), read as splats (its surface points,
    weights at them)."""
    points, normals = sample["points"].astype(np.float64) @ T.T, sample["normals"].astype(np.float64) @ T.T
    start = time.perf_counter()
    character = Splats(positions=points, frame=Frame("sample", "points-ply"))
    found = stood_up(Reading(character, points, normals, predictor(points, normals, points)), predictor)
    seconds = time.perf_counter() - start
    R, angle = (np.eye(3), 0.0) if found is None else (found.turn[:3, :3], found.angle)
    entropy = float(predictor.entropy(points[::2], normals[::2], np.eye(3)[None])[0])
    return bool(np.array_equal(nearest_quarter_turn(R @ T)[0], np.eye(3))), angle, seconds, entropy


def tipped(T: np.ndarray) -> bool:
    """Whether the turn T (3, 3) moves the up axis (lying, upside down), not only about it."""
    return not np.isclose(nearest_quarter_turn(T)[0][1, 1], 1.0)


def main():
    parser = character_parser(30_000, "synthetic seed (20,000 chose the margins)")
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictor.load(args.weights)
    rng = np.random.default_rng(0)
    cfg = SampleConfig(n_points=predictor.n_points, n_queries=16)
    rows = []
    for i, s in enumerate(synthetic_samples(args.seed, args.synthetic, cfg)):
        T = whole_body_turn(rng)
        rows.append(("synthetic", f"#{i}", *stands(predictor, s, T), *stands(predictor, s, np.eye(3)), tipped(T)))
    for path, _, body, mask in dev_bodies(args.data, predictor.skeleton):
        s = posed_sample(body, random_pose(body.skeleton, rng, intensity=0.5), rng, cfg, mask)
        T = whole_body_turn(rng)
        rows.append(("real", path.stem, *stands(predictor, s, T), *stands(predictor, s, np.eye(3)), tipped(T)))
    lines = [f"machine: {platform.machine()}, 2 CPU cores, no GPU; command: benchmarks/standing_turn.py "
             f"--weights {args.weights.name} --synthetic {args.synthetic} --seed {args.seed}", "",
             "| set | character | turned input: right way up | turned ° | s | entropy | tipped | upright input: left alone "
             "| turned ° | s | entropy |", "|---|---|---|---|---|---|---|---|---|---|---|"]
    for kind, name, right, turned, s, entropy, up_right, up_turned, up_s, up_entropy, tip in rows:
        if kind == "real":
            lines.append(f"| {kind} | {name} | {'yes' if right else 'no'} | {turned:.0f} | {s:.2f} | {entropy:.2f} | "
                         f"{'yes' if tip else 'no'} | {'yes' if up_turned == 0 else 'no'} | {up_turned:.0f} | {up_s:.2f} | "
                         f"{up_entropy:.2f} |")
    for kind in ("synthetic", "real"):
        sel = [r for r in rows if r[0] == kind]
        if sel:
            lines.append(f"| **{kind}, {len(sel)}** | | **{sum(r[2] for r in sel)} of {len(sel)}** | | median "
                         f"{np.median([r[4] for r in sel]):.2f} | | {sum(r[10] for r in sel)} | "
                         f"**{sum(r[7] == 0 for r in sel)} of {len(sel)}** | | median {np.median([r[8] for r in sel]):.2f} | |")
    tips = [r for r in rows if r[10]]
    lines += ["", f"Entropy as read (what the search scores, nats): upright inputs {min(r[9] for r in rows):.2f}-"
                  f"{max(r[9] for r in rows):.2f}; tipped inputs {min(r[5] for r in tips):.2f}-{max(r[5] for r in tips):.2f}, "
                  f"{sum(r[5] < STANDING_ENTROPY for r in tips)} of {len(tips)} below STANDING_ENTROPY ({STANDING_ENTROPY}), "
                  f"of them stood up right: {sum(r[2] for r in tips if r[5] < STANDING_ENTROPY)}"]
    write_results(f"standing_turn_{args.weights.stem}" + ("" if args.seed == 30_000 else f"_{args.seed}"), lines)


if __name__ == "__main__":
    main()
