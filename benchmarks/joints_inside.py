"""Whether putting joints read outside the mesh back inside it helps (`joints_inside`): mean bone-head error (% of
height) of the network's joints as read (`eval.real.real_inputs`, read by `predict.Predictor`) and with the pelvis
lifted (`lifted_pelvis`: body joints) and the fingers centred (`centred_fingers`: finger joints), on the dev set's
rest and posed inputs over several pose seeds, and on held-out synthetic samples drawn like the shipped weights'
training data, without and with bodies cut into rigid parts (`SampleConfig.segmented`, the dev set's robots are
built so). Also how many inputs each rule moved, and what they cost on rig_speed.py's meshes (the bundled sample at
1k to 1M faces; median of 3).

    .venv/bin/python benchmarks/joints_inside.py [--seeds 3] [--synthetic 80]   # writes results/joints_inside.md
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
from animatable.geometry.inside import inside_mesh
from animatable.joints_inside import centred_fingers, joints_inside, lifted_pelvis
from animatable.predict import WEIGHTS, Predictor
from rig_speed import SIZES, resized
from tables import DEV_SET, TRAINED_NOTE, mean_groups, synthetic_samples, write_results

FIVE = ("m2m_human_male", "quaternius_cyberpunk_character", "quaternius_modular_king",
        "quaternius_platformer_character", "robot_expressive")   # the five never trained on (no mech)
# the shipped weights' training shares (animatable/configs/fine_cpu_s36.json)
TRAINED_LIKE = dict(chibi=0.3, short_legged=0.25, animal_parts=0.3, joint_shift=0.25, long_arms=0.2)
RULES = {"body, pelvis lifted": (lifted_pelvis, False), "fingers, centred": (centred_fingers, True)}


def readings(predictor: Predictor, sample: dict, vertices, faces, queries, truth, mask, height) -> dict:
    """Per rule (RULES): mean bone-head error (% of ``height``) of its bones as read and after it (NaN without such
    bones), and whether it moved a joint."""
    s = predictor.skeleton
    p = predictor(sample["points"].astype(np.float64), sample["normals"].astype(np.float64), queries,
                  pool=sample_pool(sample))
    err = 100 * np.linalg.norm(p.heads - truth, axis=1) / height
    out = {}
    for label, (rule, fingers) in RULES.items():
        bones = mask & (s.fingers if fingers else ~s.fingers)
        moved = rule(p.heads, s, vertices, faces)
        after = 100 * np.linalg.norm(moved - truth, axis=1) / height
        mean = lambda e: float(e[bones].mean()) if bones.any() else float("nan")
        out[label] = (mean(err), mean(after), bool(np.abs(moved - p.heads).max() > 0))
    fingers = np.flatnonzero(mask & s.fingers)                               # inside the mesh: the rig's, the network's
    out["inside"] = [inside_mesh(vertices, faces, heads[fingers]) for heads in (truth, p.heads)]
    out["inside_err"] = err[fingers]
    return out


def cell(rows: list[dict], label: str) -> str:
    got = [r[label] for r in rows if not np.isnan(r[label][0])]
    return f"{np.mean([g[0] for g in got]):.2f} → {np.mean([g[1] for g in got]):.2f} ({sum(g[2] for g in got)} of {len(got)})"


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
    dev = []                                                                 # (character, kind, readings)
    for seed in range(args.seeds):
        for body, mask, kind, s, vertices, _ in real_inputs(bodies, predictor.n_points, seed, predictor.n_pool):
            dev.append((Path(body.info["source"]).stem, kind,
                        readings(predictor, s, vertices, body.faces, vertices, s["heads"], mask, np.ptp(body.vertices[:, 1]))))
    command = f"`.venv/bin/python benchmarks/joints_inside.py --seeds {args.seeds} --synthetic {args.synthetic}`"
    lines = [f"# Joints read outside the mesh, put back inside\n\nMachine: {platform.machine()}, 2 CPU cores, no GPU. "
             f"Command: {command} (weights `{WEIGHTS.name}`). Mean bone-head error, % of height, as the network reads "
             f"the joints → after the rule, over the body's bones (the pelvis lifted, `joints_inside.lifted_pelvis`) and "
             f"the fingers' (centred, `joints_inside.centred_fingers`); in brackets, how many inputs the rule moved. Dev "
             f"set: rest and posed inputs (`eval.real.real_inputs`), pose seeds 0–{args.seeds - 1}." + TRAINED_NOTE + "\n"]
    groups = [(n + (" †" if n in trained else ""), lambda c, n=n: c == n) for n in sorted({r[0] for r in dev})]
    groups += mean_groups(trained) + [("**mean, the five never trained on but the mech**", lambda c: c in FIVE)]
    for label in RULES:
        lines += [f"| {label} | rest | posed |", "|---|---|---|"]
        for name, keep in groups:
            pick = lambda kind: [r[2] for r in dev if r[1] == kind and keep(r[0])]
            if any(not np.isnan(r[label][0]) for r in pick("rest")):
                lines.append(f"| {name} | {cell(pick('rest'), label)} | {cell(pick('posed'), label)} |")
        lines.append("")
    true_in, net_in = (np.concatenate([r[2]["inside"][i] for r in dev]) for i in (0, 1))
    err = np.concatenate([r[2]["inside_err"] for r in dev])
    lines += [f"The dev set's finger joints inside the mesh: the rigs' {true_in.sum()} of {len(true_in)}, the network's "
              f"{net_in.sum()}; those the network put outside lie {err[~net_in].mean():.1f} % of the height off the truth, "
              f"those inside {err[net_in].mean():.1f} %.", ""]
    lines += [f"Held-out synthetic samples (seed 30,000, {args.synthetic} each, 20 % at rest; shares as the shipped "
              "weights trained on):", "", "| bodies | " + " | ".join(RULES) + " |", "|---|---|---|"]
    for segmented in (0.0, 0.5):
        config = SampleConfig(n_points=predictor.n_points, n_queries=1024, pool=predictor.n_pool, mesh=True,
                              segmented=segmented, **TRAINED_LIKE)
        rows = [readings(predictor, smp, smp["vertices"].astype(np.float64), smp["faces"],
                         smp["query_points"].astype(np.float64), smp["heads"], smp["bone_mask"], smp["posed_height"])
                for smp in synthetic_samples(30_000, args.synthetic, config)]
        label = "as trained" if not segmented else f"as trained, {segmented:.0%} cut into rigid parts"
        lines.append(f"| {label} | " + " | ".join(cell(rows, rule) for rule in RULES) + " |")
    lines += ["", "What both rules cost together (`joints_inside.joints_inside`; the template skeleton scaled into each "
              "mesh, `eval.evaluate.template_bones`):", "", "| mesh | faces | seconds |", "|---|---|---|"]
    for label, target in SIZES:
        mesh = resized(target)
        heads = template_bones(predictor.skeleton, mesh.vertices)[0]
        seconds = []
        for _ in range(3):
            start = time.perf_counter()
            joints_inside(heads, predictor.skeleton, mesh.vertices, mesh.faces)
            seconds.append(time.perf_counter() - start)
        lines.append(f"| {label} | {len(mesh.faces):,} | {np.median(seconds):.3f} |")
    write_results("joints_inside", lines)


if __name__ == "__main__":
    main()
