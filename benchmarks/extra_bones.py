"""Ears and tails on real characters: where `animatable rig --skeleton ears-tail` puts the extra bones against the
character's own ear and tail joints (any joint chain named *ear*.L/R or *tail*), against the template's ears and
tail moved onto the predicted head and hips.

    .venv/bin/python benchmarks/extra_bones.py [--data ../shared/data/characters/humanoid]

Errors in % of the character's height: chain root (where the ear leaves the head, the tail the hips) and tip.
With --synthetic N also held-out synthetic characters grown ears and a tail: the extra bones' head error, and the
body bones' error of the ears-tail model against the standard model on the same characters.
"""

import argparse
import platform
import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

import animatable
from animatable.io import read_character
from animatable.skeleton import load_skeleton
from tables import DEV_SET, synthetic_samples

CHAINS = {"LeftEar": (r"ear.*(\.l|_l|left)$|left.*ear", ("LeftEar1", "LeftEar2")),
          "RightEar": (r"ear.*(\.r|_r|right)$|right.*ear", ("RightEar1", "RightEar2")),
          "Tail": (r"tail", ("Tail1", "Tail5"))}


def own_chain(rig, pattern: str) -> tuple[np.ndarray, np.ndarray] | None:
    """Root head and tip (the last joint's tail) of the character's chain whose names match ``pattern``."""
    picked = [k for k, n in enumerate(rig.names) if re.search(pattern, n.lower())]
    if not picked:
        return None
    root = next(k for k in picked if rig.parents[k] not in picked)
    tip = next(k for k in picked if not any(rig.parents[j] == k for j in picked))
    return rig.heads[root], rig.tails[tip]


def synthetic(n: int):
    """Extra-bone and body errors (% of height) on n held-out synthetic characters with ears and a tail."""
    from animatable.data.synthetic import SampleConfig
    from animatable.predict import SHIPPED, Predictor

    extra = Predictor.load(SHIPPED["ears-tail"], load_skeleton("ears-tail"))
    standard = Predictor.load()
    body = ~standard.skeleton.fingers
    cfg = SampleConfig(n_points=extra.n_points, n_queries=2048, extra_bones=True)
    rows = []
    for s in synthetic_samples(30_000, n, cfg):
        height = float(s["posed_height"])
        a = extra(s["points"].astype(np.float64), s["normals"].astype(np.float64), s["query_points"].astype(np.float64))
        b = standard(s["points"].astype(np.float64), s["normals"].astype(np.float64))
        err = lambda h, t: np.linalg.norm(h - t, axis=1) / height * 100
        on_extra = s["query_weights"].argmax(1) >= 52                      # vertices of the ear and tail tubes
        rows.append((err(a.heads[52:], s["heads"][52:]).mean(), err(a.heads[:52], s["heads"][:52])[body].mean(),
                     err(b.heads, s["heads"][:52])[body].mean(), (a.weights[on_extra].argmax(1) >= 52).mean(),
                     (a.weights[on_extra].argmax(1) == s["query_weights"][on_extra].argmax(1)).mean()))
    r = np.nanmean(np.array(rows), axis=0)
    print(f"\nSynthetic, {n} held-out characters with ears and a tail (seed 30000): extra-bone head error "
          f"{r[0]:.1f} % of height; body joints {r[1]:.1f} % (ears-tail model) vs {r[2]:.1f} % (standard model on the "
          f"same characters); ear and tail vertices led by an ear or tail bone {100 * r[3]:.0f} %, by their own bone "
          f"{100 * r[4]:.0f} %")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=DEV_SET)
    parser.add_argument("--synthetic", type=int, default=0)
    args = parser.parse_args()
    torch.set_num_threads(2)
    template = load_skeleton("ears-tail")
    print(f"machine: {platform.machine()}, 2 CPU cores, no GPU; command: benchmarks/extra_bones.py --synthetic {args.synthetic}\n")
    print("| character | chain | root err % (ours) | tip err % (ours) | root err % (template) | tip err % (template) |\n|---|---|---|---|---|---|")
    for path in sorted(args.data.glob("*.glb")):
        mesh = read_character(path)
        chains = {name: own_chain(mesh.rig, pattern) for name, (pattern, _) in CHAINS.items()}
        chains = {k: v for k, v in chains.items() if v is not None}
        if not chains:
            continue
        height = float(np.ptp(mesh.vertices[:, 1]))
        rigged = animatable.rig(replace(mesh, rig=None), skeleton="ears-tail", keep_pose=True)
        names = rigged.rig.names
        at = lambda n, tail=False: (rigged.tails if tail else rigged.heads)[names.index(n)]
        for name, (root, tip) in chains.items():
            first, last = CHAINS[name][1]
            # the template chain moved onto the predicted parent (head tail for ears, hips head for the tail)
            anchor = at("mixamorig:Head", tail=True) if "Ear" in name else at("mixamorig:Hips")
            t_anchor = template.tails[template.index("mixamorig:Head")] if "Ear" in name else template.heads[template.index("mixamorig:Hips")]
            t_root, t_tip = (template.heads[template.index(first)], template.tails[template.index(last)])
            scale = height / np.ptp(template.heads[:, 1])
            errs = [np.linalg.norm(a - b) / height * 100 for a, b in (
                (at(first), root), (at(last, tail=True), tip),
                (anchor + (t_root - t_anchor) * scale, root), (anchor + (t_tip - t_anchor) * scale, tip))]
            print(f"| {path.stem} | {name} | " + " | ".join(f"{e:.1f}" for e in errs) + " |")
    if args.synthetic:
        synthetic(args.synthetic)


if __name__ == "__main__":
    main()
