"""Free-running against teacher-forced bone decoding, split by what a bone's parent tells it. Teacher forcing
feeds each bone its parent's true attributes (head, tail, pose); a bone connected to its parent has that tail as
its own head, so the teacher-forced error of those bones is a leak of the answer, a floor that no decoder fed
its own predictions can reach; the others (shoulders and thighs off the torso, the fingers' first joints) get a
nearby point. Beside each group's free-running error stands its parents' own: the difference is what a level of
decoding adds to the error it was handed.

    .venv/bin/python benchmarks/teacher_gap.py [--weights animatable/weights/fine_cpu.pt]   # writes results/teacher_gap[_STEM].md

Held-out synthetic samples of the training runs' validation (`train.validation_set`, seed VAL_SEED, 32);
bone-head error in % of height as `train.validate` reports it, and the mean distance of each connected bone's
free-running head from its parent's free-running tail (how closely the decoder follows the parent it was fed).
"""

import argparse
import platform
from pathlib import Path

import numpy as np
import torch

from animatable.model.network import load_rigger
from animatable.predict import WEIGHTS
from animatable.skeleton import load_skeleton
from animatable.train import TrainConfig, head_distances, validation_readings, validation_set
from tables import results_name, write_results


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, default=WEIGHTS)
    args = parser.parse_args()
    torch.set_num_threads(2)
    s = load_skeleton("standard")
    model = load_rigger(args.weights, s)
    cfg = TrainConfig()
    free, teacher, follow = [], [], []
    for batch, f, t, to_pct in validation_readings(model, validation_set(cfg, model.cfg), cfg):
        free.append(head_distances(f, batch) * to_pct)
        teacher.append(head_distances(t, batch) * to_pct)
        j = f["joints"].float()                                                     # (B, K, 6) heads, tails
        parent_tail = j[:, np.maximum(s.parents, 0), 3:]
        follow.append((j[..., :3] - parent_tail).norm(dim=-1) * to_pct)
    free, teacher, follow = (torch.cat(x).numpy() for x in (free, teacher, follow))   # (S, K) % of height
    child = s.parents >= 0
    roots, connected = ~child, child & s.connected
    groups = {"roots (no parent)": roots, "connected to the parent (head = its tail)": connected,
              "not connected (a free offset from the parent)": child & ~s.connected}
    lines = ["# Free-running against teacher-forced bone decoding", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/teacher_gap.py "
             f"--weights {args.weights.name}`. {len(free)} held-out synthetic samples (the training runs' validation "
             "set); mean bone-head error, % of height.", "",
             "| bones | count | teacher-forced | free-running | their parents, free-running | free-running head from its "
             "parent's free-running tail |", "|---|---|---|---|---|---|"]
    parent_free = free[:, np.maximum(s.parents, 0)]
    for name, m in groups.items():
        gap = f"{follow[:, m].mean():.2f}" if m is connected else ""
        up = f"{parent_free[:, m].mean():.2f}" if m is not roots else ""
        lines.append(f"| {name} | {int(m.sum())} | {teacher[:, m].mean():.2f} | {free[:, m].mean():.2f} | {up} | {gap} |")
    body = ~s.fingers
    lines.append(f"| body bones (no fingers) | {int(body.sum())} | {teacher[:, body].mean():.2f} | {free[:, body].mean():.2f} | | |")
    lines.append(f"| **all** | {len(s.names)} | {teacher.mean():.2f} | {free.mean():.2f} | | |")
    write_results(results_name("teacher_gap", args.weights, WEIGHTS), lines)


if __name__ == "__main__":
    main()
