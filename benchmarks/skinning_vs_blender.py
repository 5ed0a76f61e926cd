"""Geometric skinning (animatable) against Blender's automatic weights on the dev set's rigged humanoids, each with
its own skeleton: weight error, deformation error under 3 test poses, time.

    .venv/bin/python benchmarks/skinning_vs_blender.py [--data ../shared/data/characters/humanoid] [--no-blender]

Writes benchmarks/results/skinning_vs_blender.{json,md}. Needs Blender on the PATH for the Blender column.
"""

from __future__ import annotations

import argparse
import json
import platform
import shutil
import time
from pathlib import Path

import numpy as np
from animatable.eval.blender import blender_weights
from animatable.eval.metrics import deformation_error, test_poses, weight_error
from animatable.io import read_character
from animatable.skeleton import mirror_names
from animatable.skinning.heat import HeatOptions, heat_weights
from tables import DEV_SET

HERE = Path(__file__).resolve().parent


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", type=Path, default=DEV_SET)
    parser.add_argument("--no-blender", action="store_true")
    args = parser.parse_args()
    use_blender = not args.no_blender and shutil.which("blender") is not None
    rows = []
    for path in sorted(args.data.glob("*.glb")):
        mesh = read_character(path)
        rig = mesh.rig
        truth = rig.weights.astype(np.float64)
        active = truth.sum(0) > 0
        poses = test_poses(rig, n=3, seed=0)
        start = time.perf_counter()
        result = heat_weights(mesh.vertices, mesh.faces, rig.heads, rig.tails, active=active,
                              mirror=np.array([rig.names.index(m) for m in mirror_names(rig.names)]),
                              options=HeatOptions())
        ours_s = time.perf_counter() - start
        row = {"character": path.stem, "vertices": mesh.n_verts, "joints": int(active.sum()),
               "ours_weight_error": weight_error(result.weights, truth),
               "ours_deform_error_pct": deformation_error(rig, mesh.vertices, result.weights, truth, poses),
               "ours_seconds": ours_s, "ours_warnings": list(result.warnings)}
        if use_blender:
            deform = [n for n, a in zip(rig.names, active) if a]
            W, secs, wall, failed, unmatched = blender_weights(path, mesh, rig, deform)
            row.update(blender_weight_error=weight_error(W, truth),
                       blender_deform_error_pct=deformation_error(rig, mesh.vertices, W, truth, poses),
                       blender_seconds=secs, blender_wall_seconds=wall, blender_unweighted_fraction=failed,
                       blender_unmatched_vertex_fraction=unmatched)
        rows.append(row)
        print(json.dumps(row))
    (HERE / "results").mkdir(exist_ok=True)
    meta = {"machine": f"{platform.machine()}, 2 CPU cores, no GPU", "command": "benchmarks/skinning_vs_blender.py"}
    (HERE / "results/skinning_vs_blender.json").write_text(json.dumps({"meta": meta, "rows": rows}, indent=1))
    (HERE / "results/skinning_vs_blender.md").write_text(table(rows, use_blender))
    print(table(rows, use_blender))


def table(rows, use_blender) -> str:
    head = "| character | verts | weight err (ours) | deform err % (ours) | s (ours) |"
    sep = "|---|---|---|---|---|"
    if use_blender:
        head += " weight err (Blender) | deform err % (Blender) | s (Blender weighting) | unweighted (Blender) |"
        sep += "---|---|---|---|"
    lines = [head, sep]
    for r in rows:
        line = f"| {r['character']} | {r['vertices']} | {r['ours_weight_error']:.3f} | {r['ours_deform_error_pct']:.2f} | {r['ours_seconds']:.1f} |"
        if use_blender:
            line += (f" {r['blender_weight_error']:.3f} | {r['blender_deform_error_pct']:.2f} | {r['blender_seconds']:.1f} |"
                     f" {100 * r['blender_unweighted_fraction']:.1f}% |")
        lines.append(line)
    if rows:
        mean = lambda k: np.mean([r[k] for r in rows])
        line = f"| **mean** | | {mean('ours_weight_error'):.3f} | {mean('ours_deform_error_pct'):.2f} | {mean('ours_seconds'):.1f} |"
        if use_blender:
            wins = sum(r["ours_weight_error"] < r["blender_weight_error"] for r in rows)
            line += (f" {mean('blender_weight_error'):.3f} | {mean('blender_deform_error_pct'):.2f} | {mean('blender_seconds'):.1f} |"
                     f" {100 * mean('blender_unweighted_fraction'):.1f}% |")
            lines.append(line)
            lines.append(f"\nLower weight error than Blender on {wins} of {len(rows)} characters.")
        else:
            lines.append(line)
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
