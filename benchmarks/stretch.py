"""How much of the surface unposing stretches (`report["stretched"]`: the share of edge length that grows or shrinks
by more than 1.5x from the input to the rest character), on the dev set's humanoids as rest inputs and posed by a
seeded random pose at half the joint limits — what the warning's threshold (`rigging.STRETCHED`) was set on.

    .venv/bin/python benchmarks/stretch.py        # writes benchmarks/results/stretch.md
"""

import argparse
import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from animatable.data.poses import random_pose
from animatable.eval.evaluate import posed_as
from animatable.predict import Predictors
from animatable.rigging import STRETCHED, RigOptions, rig_character
from tables import DEV_SET, dev_bodies, write_results



def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor, rng = Predictors()("standard"), np.random.default_rng(0)   # the shipped networks, as `animatable rig`
    lines = ["# Stretch of the surface by unposing", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/stretch.py`. "
             f"Share of edge length stretched or shrunk by more than 1.5x; the warning fires above {STRETCHED}.", "",
             "| character | rest input | posed input |", "|---|---|---|"]
    for path, mesh, body, _ in dev_bodies(args.data, predictor.skeleton):
        bare = replace(mesh, rig=None)
        posed, _ = posed_as(bare, body, random_pose(body.skeleton, rng, intensity=0.5))
        stretched = [rig_character(c, predictor, RigOptions()).report["stretched"] for c in (bare, posed)]
        lines.append(f"| {path.stem} | {stretched[0]:.3f} | {stretched[1]:.3f} |")
        print(lines[-1], flush=True)
    write_results("stretch", lines)


if __name__ == "__main__":
    main()
