"""The stance check's quick look (`orientation.in_question`): the orientation network's weight entropy at an eighth of
the samples (`orientation.quick_look`), as a character stands, against QUICK_UNSURE — which inputs it puts in
question (the orientation network then reads them itself and runs the turn search). Held-out synthetic characters
(posed, read as splats) and the dev set's humanoids (rest, and posed), each as it comes and turned the way files come
(one of the 24 quarter-turn orientations, jittered up to 20 degrees). Tipped: the turn moves the up axis (lying,
upside down); those should all be put in question, as few as can be of the upright ones (each costs a full reading).

    .venv/bin/python benchmarks/quick_stance.py [--weights FILE] [--synthetic 32] [--seed 20000]
"""

import platform

import numpy as np
import torch

from animatable import orientation
from animatable.data.poses import random_pose, whole_body_turn
from animatable.data.synthetic import SampleConfig, posed_sample
from animatable.predict import Predictor
from standing_turn import tipped
from tables import character_parser, dev_bodies, synthetic_samples, write_results

THRESHOLDS = (0.8, 0.9, 1.0, 1.1, 1.2, 1.3)


def quick_entropy(predictor: Predictor, sample: dict, T: np.ndarray) -> float:
    """The quick look's entropy as it stands (nats) of a sample turned by T (3, 3)."""
    points, normals = sample["points"].astype(np.float64) @ T.T, sample["normals"].astype(np.float64) @ T.T
    step = orientation.QUICK_STEP
    return float(predictor.entropy(points[::step], normals[::step], np.eye(3)[None], n_queries=orientation.QUICK_QUERIES,
                                   n_latents=orientation.QUICK_LATENTS)[0])


def main():
    parser = character_parser(20_000, "synthetic seed (20,000 chose QUICK_UNSURE; 30,000 is fresh)")
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictor.load(args.weights)
    rng = np.random.default_rng(0)
    cfg = SampleConfig(n_points=predictor.n_points, n_queries=16)
    rows = []                                                               # (set, name, entropy, tipped)
    for i, s in enumerate(synthetic_samples(args.seed, args.synthetic, cfg)):
        T = whole_body_turn(rng)
        rows += [("synthetic", f"#{i}", quick_entropy(predictor, s, np.eye(3)), False),
                 ("synthetic", f"#{i} turned", quick_entropy(predictor, s, T), tipped(T))]
    for path, _, body, mask in dev_bodies(args.data, predictor.skeleton):
        rest = posed_sample(body, random_pose(body.skeleton, rng, intensity=0.0), rng, cfg, mask)
        posed = posed_sample(body, random_pose(body.skeleton, rng, intensity=0.5), rng, cfg, mask)
        T = whole_body_turn(rng)
        rows += [("real", f"{path.stem} rest", quick_entropy(predictor, rest, np.eye(3)), False),
                 ("real", f"{path.stem} posed", quick_entropy(predictor, posed, np.eye(3)), False),
                 ("real", f"{path.stem} posed, turned", quick_entropy(predictor, posed, T), tipped(T))]
    lines = ["# The stance check's quick look", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/quick_stance.py "
             f"--weights {args.weights.name} --synthetic {args.synthetic} --seed {args.seed}`. The orientation network's "
             f"weight entropy at every {orientation.QUICK_STEP}th sample ({orientation.QUICK_QUERIES} queries, "
             f"{orientation.QUICK_LATENTS} latents) as each input stands; in question: at or above the threshold "
             f"(shipped: QUICK_UNSURE = {orientation.QUICK_UNSURE}). Tipped inputs should all be in question; each "
             "upright one in question costs a second full reading.", "",
             "| set | threshold | tipped in question | upright in question |", "|---|---|---|---|"]
    for kind in ("synthetic", "real"):
        sel = [r for r in rows if r[0] == kind]
        tips, ups = [r[2] for r in sel if r[3]], [r[2] for r in sel if not r[3]]
        for t in THRESHOLDS if sel else ():
            lines.append(f"| {kind} | {t} | {sum(e >= t for e in tips)} of {len(tips)} | {sum(e >= t for e in ups)} of "
                         f"{len(ups)} |")
        if sel:
            lines.append(f"| {kind} | entropy range | {min(tips):.2f}-{max(tips):.2f} | {min(ups):.2f}-{max(ups):.2f} |")
    lines += ["", "| dev-set input | tipped | quick entropy |", "|---|---|---|"]
    lines += [f"| {name} | {'yes' if tip else 'no'} | {e:.2f} |" for kind, name, e, tip in rows if kind == "real"]
    write_results(f"quick_stance_{args.seed}", lines)


if __name__ == "__main__":
    main()
