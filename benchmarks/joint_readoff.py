"""Joints read off the learned weights (`geometry.joints`, what `animatable rig` does) against the network's own
joint regression, on held-out synthetic characters and the dev set's real humanoids (rest and posed inputs).

    .venv/bin/python benchmarks/joint_readoff.py [--weights animatable/weights/fine_cpu.pt] [--synthetic 40]
        [--data ../shared/data/characters/humanoid]

Errors: mean bone-head distance in % of the character's height, pooled over every (character, bone it has) pair, by group; the torso group
(hips, spine, clavicles) keeps the network's joints in both columns (`predict.NETWORK_JOINTS`).
"""

import argparse
import platform
from pathlib import Path

import numpy as np
import torch

from animatable.data.poses import random_pose
from animatable.data.real import real_bodies
from animatable.data.shards import AnnySource, sample_at
from animatable.data.synthetic import SampleConfig, posed_sample
from animatable.predict import NETWORK_JOINTS, Predictor
from tables import DEV_SET



def groups(skeleton) -> dict[str, np.ndarray]:
    bare = np.array([n.split(":")[-1] for n in skeleton.names])
    torso = np.isin(bare, NETWORK_JOINTS)
    return {"torso": torso, "limbs, neck, head": ~torso & ~skeleton.fingers, "fingers": skeleton.fingers,
            "body (not fingers)": ~skeleton.fingers, "all": np.ones(len(bare), bool)}


def errors(predictor: Predictor, cases) -> np.ndarray:
    """(2, cases, K) head errors in % of height, network then read-off; NaN where a bone is missing."""
    out = []
    for points, normals, queries, truth, mask, height in cases:
        net = predictor(points, normals).heads
        read = predictor(points, normals, queries).heads
        e = np.stack([np.linalg.norm(net - truth, axis=1), np.linalg.norm(read - truth, axis=1)]) / height * 100
        e[:, ~mask] = np.nan
        out.append(e)
    return np.stack(out, 1)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, default=None)
    parser.add_argument("--synthetic", type=int, default=40)
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictor.load(args.weights) if args.weights else Predictor.load()
    sets = {}
    source, cfg = AnnySource(), SampleConfig(n_points=predictor.n_points, n_queries=4096)
    synthetic = [sample_at(source, 20_000, i, cfg) for i in range(args.synthetic)]   # a seed no training run uses
    sets["synthetic held-out"] = [(s["points"], s["normals"], s["query_points"].astype(np.float64), s["heads"],
                                   s["bone_mask"], float(s["posed_height"])) for s in synthetic]
    if args.data.is_dir():
        rng = np.random.default_rng(0)
        for kind, intensity in (("real, rest", 0.0), ("real, posed", 0.5)):
            sets[kind] = []
            for body, mask in real_bodies(args.data):
                s = posed_sample(body, random_pose(body.skeleton, rng, intensity=intensity), rng,
                                 SampleConfig(n_points=predictor.n_points, n_queries=len(body.vertices)), mask)
                sets[kind].append((s["points"], s["normals"], s["query_points"].astype(np.float64), s["heads"], mask,
                                   float(np.ptp(body.vertices[:, 1]))))
    print(f"machine: {platform.machine()}, 2 CPU cores, no GPU; command: benchmarks/joint_readoff.py "
          f"--weights {args.weights or 'animatable/weights/fine_cpu.pt'} --synthetic {args.synthetic}\n")
    print("Mean bone-head error, % of height: the network's joints → joints read off its weights.\n")
    by_group = groups(predictor.skeleton)
    print("| inputs | characters | " + " | ".join(by_group) + " |\n|---|---|" + "---|" * len(by_group))
    for name, cases in sets.items():
        E = errors(predictor, cases)                                           # (2, C, K)
        cells = [f"{np.nanmean(E[0][:, m]):.2f} → **{np.nanmean(E[1][:, m]):.2f}**" for m in by_group.values()]
        print(f"| {name} | {len(cases)} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
