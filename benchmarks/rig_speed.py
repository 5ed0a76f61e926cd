"""`animatable rig` speed and memory against mesh size (paper Fig. S9): the bundled sample decimated or subdivided
to about 1k, 8k, 10k-vertex, 50k, 100k and 1M faces.

Each size runs in a fresh process, so its peak memory (max RSS) is its own. Reported: in-process rig time (median of
3 after one warm-up; stages: sample, network, orientation (turn search and facing check), weights, unpose) and write time, and the whole command's wall time
(`animatable rig FILE -o OUT`: Python start, imports, model load, read, rig, write).

    .venv/bin/python benchmarks/rig_speed.py            # writes benchmarks/results/rig_speed.md
    .venv/bin/python benchmarks/rig_speed.py --weights blend   # `animatable rig --weights blend`: rig_speed_blend.md
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from animatable.model.precision import has_fast_bf16
from animatable.skinning import WEIGHT_SOURCES
from tables import write_results

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT / "samples" / "mannequin.glb"
SIZES = [("1k faces", 1_000), ("8k faces", 8_000), ("10k vertices", -10_000), ("50k faces", 50_000),
         ("100k faces", 100_000), ("1M faces", 1_000_000)]


def resized(target: int):
    """The sample with about ``target`` faces (or -target vertices): grid clustering down, midpoint splits up."""
    from animatable.data.accessories import subdivided
    from animatable.data.bodies import Body
    from animatable.geometry.clusters import cluster_means, grid_clusters, nondegenerate
    from animatable.io import Frame, Mesh, read_character

    src = read_character(SAMPLE)
    body = Body(vertices=src.vertices, faces=src.faces, weights=np.ones((src.n_verts, 1), np.float32),
                heads=np.zeros((1, 3)), tails=np.zeros((1, 3)), skeleton=None, info={})
    count = (lambda b: len(b.vertices)) if target < 0 else (lambda b: len(b.faces))
    goal = abs(target)
    while count(body) < goal:
        body = subdivided(body)
    if count(body) > goal * 1.1:
        lo, hi = 1e-4, 1.0
        for _ in range(30):                                                # bisect the grid cell size
            cell = np.sqrt(lo * hi)
            cluster, counts = grid_clusters(body.vertices, cell)
            faces = nondegenerate(cluster[body.faces])
            n = len(counts) if target < 0 else len(faces)
            if abs(n - goal) < 0.03 * goal:
                break
            lo, hi = (cell, hi) if n > goal else (lo, cell)
        body = replace(body, vertices=cluster_means(body.vertices, cluster, counts), faces=faces)
    return Mesh.one_part(body.vertices, body.faces, Frame("bench", "glb", unit="m"))


def timed_rigs(mesh, n: int, weights: str) -> list[tuple[float, object]]:
    """(seconds, result) of ``n`` in-process rigs of ``mesh`` with the shipped networks and a weight source
    (`RigOptions.weights`), after a warm-up."""
    from animatable.predict import Predictors
    from animatable.rigging import RigOptions, rig_character

    predictor, options = Predictors()("standard"), RigOptions(weights=weights)  # the shipped networks, as `animatable rig`
    rig_character(mesh, predictor, options)                                 # warm-up
    runs = []
    for _ in range(n):
        start = time.perf_counter()
        result = rig_character(mesh, predictor, options)
        runs.append((time.perf_counter() - start, result))
    return runs


def one(target: int, weights: str) -> dict:
    """Run inside a fresh process: time the rig stages on one size."""
    from animatable.io.gltf_export import write_glb

    mesh = resized(target)
    total, result = sorted(timed_rigs(mesh, 3, weights), key=lambda r: r[0])[1]     # the median of 3
    stages = result.report["timings"]
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        result.save(Path(tmp) / "out.glb")
        write_s = time.perf_counter() - start
        path = write_glb(Path(tmp) / "in.glb", mesh)
        start = time.perf_counter()
        subprocess.run([str(ROOT / ".venv/bin/animatable"), "rig", str(path), "-o", str(Path(tmp) / "cli.glb"), "-q",
                        "--weights", weights],
                       check=True, capture_output=True)
        command_s = time.perf_counter() - start
    return {"vertices": len(mesh.vertices), "faces": len(mesh.faces), "rig_s": total, **stages, "write_s": write_s,
            "command_s": command_s, "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}


def main(weights: str) -> None:
    rows = []
    for label, target in SIZES:
        out = subprocess.run([sys.executable, __file__, "--one", str(target), weights], check=True, capture_output=True, text=True)
        row = {"size": label, **json.loads(out.stdout.strip().splitlines()[-1])}
        rows.append(row)
        print(row, flush=True)
    lines = ["# `animatable rig` speed and memory", "",
             f"Machine: the project's, 2 CPU cores, no GPU; {'bf16 autocast (native)' if has_fast_bf16() else 'fp32 (no native bf16 on this CPU)'}; weights `fine_cpu.pt`, "
             f"`--weights {weights}`. Command: `.venv/bin/python benchmarks/rig_speed.py"
             f"{'' if weights == 'learned' else ' --weights ' + weights}`. In-process times are the median of 3 runs after a warm-up; "
             f"the command time is one run of `animatable rig IN.glb -o OUT.glb --weights {weights}` (Python start, imports, model load, "
             "read, rig, write); peak memory is the max RSS of the process that ran the size (the subprocess command not included).", "",
             "| mesh | vertices | faces | rig in process (s) | sample | network | orientation | weights | unpose | write GLB (s) | whole command (s) | peak memory (GB) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['size']} | {r['vertices']:,} | {r['faces']:,} | {r['rig_s']:.3f} | {r['sample']:.3f} | {r['network']:.3f} | {r['stand']:.3f} | "
                     f"{r['weights']:.3f} | {r['unpose']:.3f} | {r['write_s']:.3f} | {r['command_s']:.2f} | {r['peak_rss_gb']:.2f} |")
    write_results("rig_speed" if weights == "learned" else f"rig_speed_{weights}", lines)


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--one":
        print(json.dumps(one(int(sys.argv[2]), sys.argv[3])))
    else:
        parser = argparse.ArgumentParser()
        parser.add_argument("--weights", choices=WEIGHT_SOURCES, default="learned")
        main(parser.parse_args().weights)
