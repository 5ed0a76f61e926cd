"""Whether raising a pelvis read outside the mesh into it (`pelvis.lifted_pelvis`) helps: mean body bone-head error
(% of height) of the network's joints as read (`eval.real.evaluate_real`'s inputs, read by `predict.Predictor`) and
with the hips and thighs lifted, on the dev set's rest and posed inputs over several pose seeds, and on held-out
synthetic samples drawn like the shipped weights' training data, without and with bodies cut into rigid parts
(`SampleConfig.segmented`, the dev set's robots are built so). Also how many inputs the lift moved, and what the
lift costs on rig_speed.py's meshes (the bundled sample at 1k to 1M faces; median of 3).

    .venv/bin/python benchmarks/pelvis.py [--seeds 3] [--synthetic 80]   # writes results/pelvis.md
"""

import argparse
import platform
import time
from pathlib import Path

import numpy as np
import torch

from animatable.data.batches import sample_pool
from animatable.data.real import real_bodies
from animatable.data.synthetic import SampleConfig
from animatable.eval.evaluate import template_bones
from animatable.eval.real import real_inputs
from animatable.pelvis import lifted_pelvis
from animatable.predict import WEIGHTS, Predictor
from rig_speed import SIZES, resized
from tables import DEV_SET, TRAINED_NOTE, mean_groups, synthetic_samples, write_results

FIVE = ("m2m_human_male", "quaternius_cyberpunk_character", "quaternius_modular_king",
        "quaternius_platformer_character", "robot_expressive")   # the five never trained on (no mech)
# the shipped weights' training shares (animatable/configs/fine_cpu_s36.json)
TRAINED_LIKE = dict(chibi=0.3, short_legged=0.25, animal_parts=0.3, joint_shift=0.25, long_arms=0.2)


def errors(predictor: Predictor, sample: dict, vertices, faces, queries, truth, mask, height) -> tuple[float, float, bool]:
    """Mean body bone-head error (% of ``height``) as read and lifted, and whether the lift moved a joint."""
    s = predictor.skeleton
    p = predictor(sample["points"].astype(np.float64), sample["normals"].astype(np.float64), queries,
                  pool=sample_pool(sample))
    lifted = lifted_pelvis(p.heads, s, vertices, faces)
    body = mask & ~s.fingers
    err = lambda heads: float(100 * np.linalg.norm(heads - truth, axis=1)[body].mean() / height)
    return err(p.heads), err(lifted), bool(np.abs(lifted - p.heads).max() > 0)


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--synthetic", type=int, default=80)
    parser.add_argument("--data", type=Path, default=DEV_SET)
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictor.load(WEIGHTS)
    trained = set(predictor.model.trained_on)
    bodies = list(real_bodies(args.data))
    dev = []                                                                 # (character, kind, read, lifted, moved)
    for seed in range(args.seeds):
        for body, mask, kind, s, vertices, _ in real_inputs(bodies, predictor.n_points, seed, predictor.n_pool):
            name = Path(body.info["source"]).stem
            dev.append((name, kind, *errors(predictor, s, vertices, body.faces, vertices, s["heads"], mask,
                                                  np.ptp(body.vertices[:, 1]))))
    command = f"`.venv/bin/python benchmarks/pelvis.py --seeds {args.seeds} --synthetic {args.synthetic}`"
    lines = [f"# The pelvis lifted into the mesh\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. Command: {command} "
             f"(weights `{WEIGHTS.name}`). Mean body bone-head error, % of height, as the network reads the joints → with "
             f"the hips and thighs lifted (`pelvis.lifted_pelvis`); in brackets, how many inputs the lift moved. Dev set: "
             f"rest and posed inputs (`eval.real.real_inputs`), pose seeds 0–{args.seeds - 1}." + TRAINED_NOTE + "\n",
             "| characters | rest | posed |", "|---|---|---|"]

    def cell(keep, kind):
        rows = [r for r in dev if r[1] == kind and keep(r[0])]
        return (f"{np.mean([r[2] for r in rows]):.2f} → {np.mean([r[3] for r in rows]):.2f} "
                f"({sum(r[4] for r in rows)} of {len(rows)})")

    for name in sorted({r[0] for r in dev}):
        lines.append(f"| {name}{' †' if name in trained else ''} | {cell(lambda c: c == name, 'rest')} | "
                     f"{cell(lambda c: c == name, 'posed')} |")
    for label, keep in mean_groups(trained) + [("**mean, the five never trained on but the mech**", lambda c: c in FIVE)]:
        lines.append(f"| {label} | {cell(keep, 'rest')} | {cell(keep, 'posed')} |")
    lines += ["", f"Held-out synthetic samples (seed 30,000, {args.synthetic} each, 20 % at rest; shares as the shipped "
              "weights trained on):", "", "| bodies | body joint error | moved |", "|---|---|---|"]
    for segmented in (0.0, 0.5):
        config = SampleConfig(n_points=predictor.n_points, n_queries=1024, pool=predictor.n_pool, mesh=True,
                              segmented=segmented, **TRAINED_LIKE)
        rows = [errors(predictor, smp, smp["vertices"].astype(np.float64), smp["faces"],
                       smp["query_points"].astype(np.float64), smp["heads"], smp["bone_mask"], smp["posed_height"])
                for smp in synthetic_samples(30_000, args.synthetic, config)]
        label = "as trained" if not segmented else f"as trained, {segmented:.0%} cut into rigid parts"
        lines.append(f"| {label} | {np.mean([r[0] for r in rows]):.3f} → {np.mean([r[1] for r in rows]):.3f} | "
                     f"{sum(r[2] for r in rows)} of {len(rows)} |")
    lines += ["", "What the lift costs (the template skeleton scaled into each mesh, `eval.evaluate.template_bones`):", "",
              "| mesh | faces | `lifted_pelvis` (s) |", "|---|---|---|"]
    for label, target in SIZES:
        mesh = resized(target)
        heads = template_bones(predictor.skeleton, mesh.vertices)[0]
        seconds = []
        for _ in range(3):
            start = time.perf_counter()
            lifted_pelvis(heads, predictor.skeleton, mesh.vertices, mesh.faces)
            seconds.append(time.perf_counter() - start)
        lines.append(f"| {label} | {len(mesh.faces):,} | {np.median(seconds):.3f} |")
    write_results("pelvis", lines)


if __name__ == "__main__":
    main()
