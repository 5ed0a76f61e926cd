"""Freed memory kept for reuse (`model.allocator.keep_freed_memory`) against glibc's default, on `animatable rig`'s
in-process time and peak memory: the bundled sample at 10k vertices and 1M faces (as `rig_speed.py` resizes it),
fresh processes alternating between the two, each the median of 5 rigs after a warm-up.

    .venv/bin/python benchmarks/allocator.py            # writes benchmarks/results/allocator.md
"""

from __future__ import annotations

import json
import resource
import subprocess
import sys

import numpy as np

from tables import write_results

SIZES = [("10k vertices", -10_000, 4), ("1M faces", 1_000_000, 2)]      # label, rig_speed target, alternations


def one(target: int, kept: bool) -> dict:
    """Inside a fresh process: rig time, network time and peak memory with or without the thresholds raised."""
    import animatable.model.allocator as allocator
    from rig_speed import resized, timed_rigs

    if not kept:
        allocator.keep_freed_memory = lambda: False                         # glibc's defaults stay
    runs = timed_rigs(resized(target), 5)
    return {"rig_s": float(np.median([s for s, _ in runs])),
            "network_s": float(np.median([r.report["timings"]["network"] for _, r in runs])),
            "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20}


def main() -> None:
    lines = ["# glibc's allocator: freed memory kept for reuse", "",
             "Machine: the project's, 2 CPU cores, no GPU, fp32. Command: `.venv/bin/python benchmarks/allocator.py`. "
             "Each row: the median over fresh processes (alternating default / kept) of each process's median of 5 "
             "in-process rigs after a warm-up; peak memory is the largest max RSS of those processes.", "",
             "| mesh | processes each | allocator | rig in process (s) | network (s) | peak memory (GB) |", "|---|---|---|---|---|---|"]
    for label, target, repeats in SIZES:
        got = {False: [], True: []}
        for _ in range(repeats):
            for kept in (False, True):
                out = subprocess.run([sys.executable, __file__, "--one", str(target), str(int(kept))], check=True,
                                     capture_output=True, text=True)
                got[kept].append(json.loads(out.stdout.strip().splitlines()[-1]))
                print(label, kept, got[kept][-1], flush=True)
        for kept, name in ((False, "glibc default"), (True, "kept for reuse")):
            rows = got[kept]
            lines.append(f"| {label} | {repeats} | {name} | {np.median([r['rig_s'] for r in rows]):.3f} | "
                         f"{np.median([r['network_s'] for r in rows]):.3f} | {max(r['peak_rss_gb'] for r in rows):.2f} |")
    write_results("allocator", lines)


if __name__ == "__main__":
    if len(sys.argv) == 4 and sys.argv[1] == "--one":
        print(json.dumps(one(int(sys.argv[2]), bool(int(sys.argv[3])))))
    else:
        main()
