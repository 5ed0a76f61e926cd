"""How far the dev set's own rigs disagree on where a joint goes in the same anatomy: for each humanoid at rest,
relations that the body fixes but the rigger chooses — the hips joint above the thighs' heads, the ankles above
the floor, the shoulder (clavicle) heads above the upper arms', the elbow's share of the arm from shoulder joint to
wrist — in the rig and as `animatable rig` reads the character. The spread of the rigs' own values is error that no
reader of the shape alone can avoid: one fixed convention, the rigs' median, still misses each rig by the
"one convention" row.

    .venv/bin/python benchmarks/rig_conventions.py        # writes results/rig_conventions.md
"""

import argparse
import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from animatable.pipeline import load_predictor
from animatable.rigging import RigOptions, rig_character
from tables import DEV_SET, dev_bodies, write_results

RELATIONS = ("hips above the thighs, % of height", "ankles above the floor, % of height",
             "shoulders above the upper arms, % of height", "elbow's share of the arm, %")


def relations(heads: np.ndarray, floor: float, height: float, index) -> np.ndarray:
    """(4,) the `RELATIONS` of bone heads (K, 3), both sides averaged; ``index`` maps a bone name to its row."""
    y = lambda bone: np.mean([heads[index(f"{side}{bone}"), 1] for side in ("Left", "Right")])
    arm = [np.linalg.norm(heads[index(f"{s}ForeArm")] - heads[index(f"{s}Arm")]) /
           np.linalg.norm(heads[index(f"{s}Hand")] - heads[index(f"{s}Arm")]) for s in ("Left", "Right")]
    return np.array([100 * (heads[index("Hips"), 1] - y("UpLeg")) / height, 100 * (y("Foot") - floor) / height,
                     100 * (y("Shoulder") - y("Arm")) / height, 100 * np.mean(arm)])


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = load_predictor()                                            # with the orientation network, as the rig
    skeleton = predictor.skeleton
    index = lambda bone: skeleton.index(f"mixamorig:{bone}")
    trained = set(predictor.model.trained_on)
    names, truth, ours = [], [], []
    for path, mesh, body, _ in dev_bodies(args.data, skeleton):
        floor, height = body.vertices[:, 1].min(), np.ptp(body.vertices[:, 1])
        heads, _ = rig_character(replace(mesh, rig=None), predictor, RigOptions()).posed_bones()
        names.append(path.stem + (" †" if path.stem in trained else ""))
        truth.append(relations(body.heads, floor, height, index))
        ours.append(relations(heads, floor, height, index))
    truth, ours = np.array(truth), np.array(ours)                            # (C, 4)
    lines = [f"# Rig conventions\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python "
             "benchmarks/rig_conventions.py` (weights `fine_cpu.pt`). Each humanoid of the dev set rigged from its rest "
             "input; per relation, the rig's own value / ours. † marks the characters these weights were trained on. "
             "\"one convention\": the mean distance of the rigs' values from their median, what a reader that always "
             "places the joint the same way misses by.\n",
             "| character | " + " | ".join(RELATIONS) + " |", "|---|" + "---|" * len(RELATIONS)]
    for name, t, o in zip(names, truth, ours):
        lines.append(f"| {name} | " + " | ".join(f"{a:+.1f} / {b:+.1f}" for a, b in zip(t, o)) + " |")
    lines.append("| **spread of the rigs (std)** | " + " | ".join(f"{v:.2f}" for v in truth.std(0)) + " |")
    lines.append("| **spread of ours (std)** | " + " | ".join(f"{v:.2f}" for v in ours.std(0)) + " |")
    lines.append("| **one convention (the rigs' median)** | " +
                 " | ".join(f"{v:.2f}" for v in np.abs(truth - np.median(truth, 0)).mean(0)) + " |")
    lines.append("| **ours against each rig** | " + " | ".join(f"{v:.2f}" for v in np.abs(ours - truth).mean(0)) + " |")
    write_results("rig_conventions", lines)


if __name__ == "__main__":
    main()
