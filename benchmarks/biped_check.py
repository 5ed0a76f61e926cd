"""The "does not look like a humanoid biped" warning (`confidence.stance_warnings`) on the dev set: every character
in its humanoid and other (animal) folders read as `animatable rig` reads it (`rigging.character_reading`: turned
where the turn search turns it), with the check's verdict, the body confidence and the depth of the samples against
their height, as the rig's report computes them.

    .venv/bin/python benchmarks/biped_check.py [--data ../shared/data/characters]
"""

import argparse
import platform
from pathlib import Path

import numpy as np
import torch

from animatable.confidence import stance_warnings
from animatable.io import read_character
from animatable.predict import Predictors
from animatable.rigging import character_reading
from tables import DEV_SET, write_results


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=DEV_SET.parent)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictors()()
    lines = [f"# Biped check\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python "
             f"benchmarks/biped_check.py`. Weights `fine_cpu.pt` (orientation `orient_cpu.pt`). Each character rigged "
             "from its file as it stands; depth: the samples' extent front to back over their height, as read (after "
             "any turn).\n", "| folder | character | flagged not a biped | body confidence | depth / height |", "|---|---|---|---|---|"]
    for folder in ("humanoid", "other"):
        for path in sorted((args.data / folder).glob("*.glb")):
            r = character_reading(read_character(path), predictor)
            _, body, biped = stance_warnings(r.character, predictor.skeleton, r.pred.heads, r.pred.spread, r.samples)
            extent = np.ptp(r.samples, axis=0)
            lines.append(f"| {folder} | {path.stem} | {'no' if biped else 'yes'} | {body:.2f} | {extent[2] / extent[1]:.2f} |")
    write_results("biped_check", lines)


if __name__ == "__main__":
    main()
