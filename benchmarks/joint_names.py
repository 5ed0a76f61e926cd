"""How well joint names alone say which standard bone each joint of a rig plays (`Rig.standard_names`: what users'
own rigs get in `animatable eval`, `--real` training and `animate`), against the joint maps the dev set ships
(`meta/<name>.json` -> `mixamo_map`) on the standard skeleton's bones.

    .venv/bin/python benchmarks/joint_names.py [--data ../shared/data/characters/humanoid]
"""

import argparse
import platform
from pathlib import Path

from animatable.data.real import joint_map, joints_by_bone
from animatable.io import read_character
from animatable.skeleton import load_skeleton
from tables import DEV_SET, write_results


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    skeleton = load_skeleton("standard")
    lines = [f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/joint_names.py`. "
             "Standard bones whose joint the names pick as the data's own map does (right), and bones the names give "
             "a joint the map does not (wrong or extra).", "",
             "| character | bones in the map | right | wrong or extra |", "|---|---|---|---|"]
    total = right = wrong = 0
    for path in sorted(args.data.glob("*.glb")):
        if (shipped := joint_map(path)) is None:
            continue
        rig = read_character(path).rig
        truth = {skeleton.index(f"mixamorig:{k}"): v for k, v in shipped.items() if f"mixamorig:{k}" in skeleton.names}
        read = {k: rig.names[j] for k, j in joints_by_bone(rig.standard_names(), skeleton).items()}  # by names alone
        good = sum(read.get(k) == v for k, v in truth.items())
        bad = sum(truth.get(k) != v for k, v in read.items())
        total, right, wrong = total + len(truth), right + good, wrong + bad
        lines.append(f"| {path.stem} | {len(truth)} | {good} | {bad} |")
    lines.append(f"| **all** | {total} | **{right}** | {wrong} |")
    write_results("joint_names", lines)


if __name__ == "__main__":
    main()
