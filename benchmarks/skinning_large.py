"""Bone-heat skinning time on big meshes: the sample mannequin subdivided to about 0.1M, 0.4M and 1.7M faces.

    .venv/bin/python benchmarks/skinning_large.py

Above HeatOptions.max_points vertices the solve runs on area-weighted surface samples and the weights are
transferred back by inverse-distance blending, so the time grows with the vertex count only through sampling and
nearest-neighbour lookups.
"""

import platform
import time
from pathlib import Path

import numpy as np
import trimesh

from animatable.io import read_character
from animatable.skinning.heat import heat_weights

SAMPLE = Path(__file__).resolve().parents[1] / "samples" / "mannequin.glb"


def main():
    mesh = read_character(SAMPLE)
    rig = mesh.rig
    v, f = mesh.vertices, mesh.faces
    print(f"machine: {platform.machine()}, 2 CPU cores, no GPU; command: benchmarks/skinning_large.py")
    print("| faces | vertices | seconds | weights finite, rows sum to 1 |")
    print("|---|---|---|---|")
    for level in range(4):
        start = time.perf_counter()
        W = heat_weights(v, f, rig.heads, rig.tails).weights
        seconds = time.perf_counter() - start
        ok = np.isfinite(W).all() and np.allclose(W.sum(1), 1, atol=1e-5)
        print(f"| {len(f):,} | {len(v):,} | {seconds:.1f} | {ok} |", flush=True)
        v, f = trimesh.remesh.subdivide(v, f)


if __name__ == "__main__":
    main()
