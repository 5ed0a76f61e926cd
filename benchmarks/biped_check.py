"""The "does not look like a humanoid biped" warning (`confidence.stance_warnings`) on the dev set: every character
in its humanoid and other (animal) folders rigged as `animatable rig` rigs it, with the warning's verdict, the
rig's body confidence and the depth of the samples against their height as read.

    .venv/bin/python benchmarks/biped_check.py [--data ../shared/data/characters]
"""

import argparse
import platform
from pathlib import Path

import numpy as np
import torch

from animatable.io import read_character
from animatable.predict import Predictors
from animatable.rigging import character_reading, rig_reading
from tables import DEV_SET, write_results

NOT_A_BIPED = "does not look like a humanoid biped"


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
            character = read_character(path)
            reading = character_reading(character, predictor)
            report = rig_reading(character, reading, predictor).report
            extent = np.ptp(reading.samples, axis=0)
            flagged = any(NOT_A_BIPED in w for w in report["warnings"])
            lines.append(f"| {folder} | {path.stem} | {'yes' if flagged else 'no'} | {report['confidence']:.2f} | "
                         f"{extent[2] / extent[1]:.2f} |")
    write_results("biped_check", lines)


if __name__ == "__main__":
    main()
