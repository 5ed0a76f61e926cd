"""How much of the surface unposing stretches (`report["stretched"]`: the share of edge length that grows or shrinks
by more than 1.5x from the input to the rest character), on the dev set's humanoids as rest inputs and posed by
seeded random poses at half the joint limits — what the warning's threshold (`rigging.STRETCHED`) was set on — and
how far the posed inputs' rest characters lie from the rest input's (rest recovery, mean vertex distance in % of
height; part of it is the character's own stance, which the rest input keeps and a posed input's T-pose does not).

    .venv/bin/python benchmarks/stretch.py                    # writes benchmarks/results/stretch.md
    .venv/bin/python benchmarks/stretch.py --poses 4 --out stretch_4 \
        --picture docs/images/posed_to_t_pose.png --picture-of m2m_human_zombie,quaternius_astronaut_frog,quaternius_platformer_character
"""

import argparse
import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from animatable.eval.preview import preview_png

from animatable.data.poses import random_pose
from animatable.eval.evaluate import posed_as
from animatable.predict import Predictors
from animatable.rigging import STRETCHED, RigOptions, rig_character
from tables import DEV_SET, RESULTS, dev_bodies, write_results


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=DEV_SET)
    parser.add_argument("--poses", type=int, default=1, help="random poses per character (drawn in turn from one seed)")
    parser.add_argument("--out", default="stretch")
    parser.add_argument("--picture", type=Path, help="PNG of these characters' first pose and the T-poses rigged")
    parser.add_argument("--picture-of", default="", help="comma-separated character names for --picture")
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor, rng = Predictors()("standard"), np.random.default_rng(0)   # the shipped networks, as `animatable rig`
    command = "`.venv/bin/python benchmarks/stretch.py" + (f" --poses {args.poses} --out {args.out}`" if args.poses > 1 else "`")
    lines = ["# Stretch of the surface by unposing", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: {command}. Share of edge length stretched "
             f"or shrunk by more than 1.5x (the warning fires above {STRETCHED}); rest recovery: the posed inputs' rest "
             f"characters' mean vertex distance from the rest input's, in % of height. Posed columns: mean and worst "
             f"over {args.poses} pose(s) per character.", "",
             "| character | rest input | posed input | worst posed | rest recovery % | worst recovery % |",
             "|---|---|---|---|---|---|"]
    totals, pictures = [], []
    for path, mesh, body, _ in dev_bodies(args.data, predictor.skeleton):
        bare = replace(mesh, rig=None)
        height = float(np.ptp(body.vertices[:, 1]))
        rest = rig_character(bare, predictor, RigOptions())
        stretched, recovery = [], []
        for _ in range(args.poses):
            posed, _ = posed_as(bare, body, random_pose(body.skeleton, rng, intensity=0.5))
            rigged = rig_character(posed, predictor, RigOptions())
            stretched.append(rigged.report["stretched"])
            if args.picture and path.stem in args.picture_of.split(",") and len(stretched) == 1:
                pictures.append(preview_png(RESULTS / f".{path.stem}_picture.png", [
                    (posed.vertices, rigged.posed_heads()), (rigged.character.vertices, rigged.rig.heads),
                    (rest.character.vertices, rest.rig.heads)], bare.faces, predictor.skeleton.parents,
                    [f"{path.stem}: posed input", "its T-pose, rigged", "the rest input's T-pose"], size=2.4))
            distance = np.linalg.norm(rigged.character.vertices - rest.character.vertices, axis=1)
            recovery.append(100 * distance.mean() / height)
        row = (rest.report["stretched"], np.mean(stretched), max(stretched), np.mean(recovery), max(recovery))
        totals.append(row)
        lines.append(f"| {path.stem} | {row[0]:.3f} | {row[1]:.3f} | {row[2]:.3f} | {row[3]:.2f} | {row[4]:.2f} |")
        print(lines[-1], flush=True)
    mean = np.mean(totals, axis=0)
    lines.append(f"| **mean** | {mean[0]:.3f} | {mean[1]:.3f} | {mean[2]:.3f} | {mean[3]:.2f} | {mean[4]:.2f} |")
    write_results(args.out, lines)
    if pictures:
        stacked(pictures, args.picture)


def stacked(parts: list[Path], out: Path) -> None:
    """One PNG of the parts (same width) one under another; the parts are removed."""
    import matplotlib.image as image

    images = [image.imread(p) for p in parts]
    image.imsave(out, np.concatenate(images, axis=0))
    for p in parts:
        p.unlink()


if __name__ == "__main__":
    main()
