"""Where the predicted joints sit against the dev set's own rigs, bone by bone: the signed mean offset (x right-left,
y up, z forward; % of the character's height) over the humanoids rigged from their rest input, the mean error, and
the error left once each character's offsets are corrected by the other characters' mean offset (leave one out).
An offset that every character shares is a convention of the training rig (anny's `mixamo` rig) that the dev set's
rigs do not follow, not a misreading of the shape; the last column says how much of the error that is.

    .venv/bin/python benchmarks/joint_bias.py --weights animatable/weights/fine_cpu.pt   # writes results/joint_bias[_STEM].md
"""

import argparse
import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from animatable.predict import WEIGHTS, Predictor, shipped
from animatable.rigging import RigOptions, rig_character
from tables import DEV_SET, dev_bodies, results_name, write_results

MISREAD = 2.0   # a character whose body-joint error is over this many times the median is misread as a whole:
                # its offsets say nothing of conventions and are left out of the shared offset


def offsets(mesh, body, mask: np.ndarray, predictor: Predictor) -> tuple[np.ndarray, np.ndarray]:
    """(K, 3) predicted minus true bone heads in % of height, and (K,) the body bones the character has, for a dev
    mesh with its standard body and bone mask (`tables.dev_bodies`)."""
    heads, _ = rig_character(replace(mesh, rig=None), predictor, RigOptions()).posed_bones()
    return 100 * (heads - body.heads) / np.ptp(body.vertices[:, 1]), mask & ~predictor.skeleton.fingers


def mean_error(off: np.ndarray, mask: np.ndarray) -> float:
    return float(np.linalg.norm(off[mask], axis=1).mean())


def left_out_error(d: dict[str, tuple[np.ndarray, np.ndarray]], name: str, misread: set[str]) -> float:
    """Mean body-joint error of ``name`` after subtracting, bone by bone, the other characters' mean offset."""
    off, mask = d[name]
    others = [d[o] for o in d if o != name and o not in misread]
    have = np.array([m for _, m in others])                                 # (C, K)
    mean = np.einsum("ck,cki->ki", have, np.array([o for o, _ in others])) / np.maximum(have.sum(0), 1)[:, None]
    return mean_error(off - mean, mask)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=DEV_SET)
    parser.add_argument("--weights", default=str(WEIGHTS))
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = shipped(weights=args.weights)                               # read as `animatable rig` reads
    d = {p.stem: offsets(mesh, body, mask, predictor) for p, mesh, body, mask in dev_bodies(args.data, predictor.skeleton)}
    names = predictor.skeleton.names
    raw = {n: mean_error(*d[n]) for n in d}
    misread = {n for n in d if raw[n] > MISREAD * np.median(list(raw.values()))}
    typical = [n for n in d if n not in misread]
    lines = ["# Joint offsets against the dev set's rigs", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/joint_bias.py` "
             f"(weights `{Path(args.weights).name}`). Rest inputs of {len(d)} humanoids; the per-bone rows leave out "
             f"{', '.join(sorted(misread))} (body-joint error over {MISREAD:g}x the median: misread as a whole). Offsets: predicted minus true head, % of height "
             "(x to the character's left, y up, z forward).", "",
             "| bone | characters | mean offset x | y | z | mean error | error of the mean offset |", "|---|---|---|---|---|---|---|"]
    for k in np.flatnonzero(np.any([d[n][1] for n in typical], 0)):
        o = np.array([d[n][0][k] for n in typical if d[n][1][k]])
        mean = o.mean(0)
        lines.append(f"| {names[k].split(':')[-1]} | {len(o)} | {mean[0]:+.1f} | {mean[1]:+.1f} | {mean[2]:+.1f} | "
                     f"{np.linalg.norm(o, axis=1).mean():.1f} | {np.linalg.norm(mean):.1f} |")
    lines += ["", "| character | body joint error % | with the others' mean offsets removed % |", "|---|---|---|"]
    fixed = {n: left_out_error(d, n, misread) for n in d}
    lines += [f"| {n} | {raw[n]:.2f} | {fixed[n]:.2f} |" for n in d]
    lines.append(f"| **mean** | **{np.mean(list(raw.values())):.2f}** | **{np.mean(list(fixed.values())):.2f}** |")
    write_results(results_name("joint_bias", args.weights, WEIGHTS), lines)


if __name__ == "__main__":
    main()
