"""The two cues behind the facing check (`orientation.turned_around`), per input, read both ways round: how far the
toes' weights reach forward (share of the height) and the mean weight entropy at the decoded vertices, as the input
comes and turned half round. Each character is read facing +Z (it should stay) and facing away (it should turn).
The rule's thresholds are chosen from this table on synthetic seed 20,000, the bundled sample and the dev set;
`facing.py` then checks them on a fresh seed. ``--posed``: the dev set posed as `animatable eval` poses it instead.

    .venv/bin/python benchmarks/facing_cues.py [--weights FILE] [--synthetic 32] [--seed 20000] [--posed]
                                                # writes benchmarks/results/facing_cues_WEIGHTS[_posed].md
"""

import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch

from animatable.data.real import standard_body
from animatable.data.synthetic import SampleConfig
from animatable.eval.evaluate import character_rng, posed_input
from animatable.io import Frame, Splats, read_character
from animatable.orientation import HALF_TURN, Reading, facing_vote, foot_reach, toe_reach
from animatable.geometry import transforms
from animatable.data.batches import unit_frame
from animatable.pipeline import SAMPLE
from animatable.predict import Predictor, decoded_rows, mean_entropy
from animatable.rigging import surface_samples
from tables import character_parser, synthetic_samples, write_results


def cues(predictor: Predictor, reading: Reading) -> tuple[float, ...]:
    """(toe reach as it is, turned round; weight entropy as it is, turned round; foot reach as it is, turned) for
    one reading."""
    s = predictor.skeleton
    rows = decoded_rows(len(reading.pred.weights))
    back = reading.read_turned(transforms.about(HALF_TURN, unit_frame(reading.samples)[0]), predictor)
    return (toe_reach(reading.pred, reading.character.points, s), toe_reach(back.pred, back.character.points, s),
            mean_entropy(reading.pred.weights[rows]), mean_entropy(back.pred.weights[rows]),
            foot_reach(reading.pred, reading.samples, s), foot_reach(back.pred, back.samples, s))


def tallies(upright: list[tuple]) -> list[str]:
    """How often each cue is wrong, alone and together, and what the rules make of the characters, from the rows of
    characters facing +Z (the reading turned round is then the one facing away; gates before the second reading
    aside)."""
    right = [(tp > tm, em > ep, fp > fm) for *_, tp, tm, ep, em, fp, fm in upright]   # (toes, entropy, feet)
    count = lambda f: sum(bool(f(t, e, f_)) for t, e, f_ in right)
    turned = lambda as_filed: sum(facing_vote(tm, tp, em, ep, fm, fp, as_filed)[0]     # -Z read, turned to +Z
                                  for *_, tp, tm, ep, em, fp, fm in upright)
    wrong = lambda as_filed: sum(facing_vote(*r[3:], as_filed)[0] for r in upright)     # +Z read, turned to -Z
    n = len(right)
    return [f"Of {n} characters: toes wrong for {count(lambda t, e, f: not t)}, entropy for {count(lambda t, e, f: not e)}, "
            f"feet for {count(lambda t, e, f: not f)}; toes and feet together for {count(lambda t, e, f: not (t or f))}, "
            f"entropy and toes for {count(lambda t, e, f: not (e or t))}, entropy and feet for {count(lambda t, e, f: not (e or f))}, "
            f"all three for {count(lambda t, e, f: not (t or e or f))}.", "",
            f"Rule (`orientation.facing_vote`) as filed, \"surer, toes and feet reaching forward, all three\": facing away "
            f"turned round {turned(True)} of {n}, facing +Z wrongly turned {wrong(True)} of {n}; stood up by the search, "
            f"\"surer and (toes or feet)\": {turned(False)} and {wrong(False)}. The earlier rule \"toes and surer\": "
            f"{count(lambda t, e, f: t and e)} and {count(lambda t, e, f: not t and not e)}."]


def both_ways(kind: str, name: str, c: tuple[float, ...]) -> list[tuple]:
    """The rows of one character facing +Z and facing away: facing away, the reading as it is and the one turned round
    are the +Z character's two readings swapped (the same samples, turned)."""
    swapped = tuple(v for pair in zip(c[1::2], c[0::2]) for v in pair)
    return [(kind, name, "+Z", *c), (kind, name, "-Z", *swapped)]


def splat_reading(predictor: Predictor, points: np.ndarray, normals: np.ndarray) -> Reading:
    return Reading(Splats(positions=points, frame=Frame("sample", "points-ply")), points, normals,
                   predictor(points, normals, points))


def mesh_reading(predictor: Predictor, mesh) -> Reading:
    samples, normals = surface_samples(mesh, predictor.n_points, np.random.default_rng(0))
    return Reading(mesh, samples, normals, predictor(samples, normals, mesh.points))


def eval_posed(mesh, skeleton):
    """The rigged mesh posed as `animatable eval` poses it (`evaluate.character_rng`), without its rig; None without a
    hips joint."""
    try:
        body, _ = standard_body(mesh, skeleton)
    except ValueError:
        return None
    return posed_input(replace(mesh, rig=None), body, character_rng(Path(mesh.frame.path).stem))[0]


def main():
    parser = character_parser(20_000)
    parser.add_argument("--posed", action="store_true", help="the dev set posed as `animatable eval` poses it, no synthetic")
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictor.load(args.weights)
    rows = []                                                                 # (set, name, facing, 4 cues)
    cfg = SampleConfig(n_points=predictor.n_points, n_queries=16)
    for i, s in enumerate(synthetic_samples(args.seed, 0 if args.posed else args.synthetic, cfg)):
        p, n = s["points"].astype(np.float64), s["normals"].astype(np.float64)
        rows += both_ways("synthetic", f"#{i}", cues(predictor, splat_reading(predictor, p, n)))
    meshes = [] if args.posed else [("sample", SAMPLE)]
    meshes += [("real", p) for p in (sorted(args.data.glob("*.glb")) if args.data.exists() else [])]
    for kind, path in meshes:
        mesh = read_character(path)
        mesh = eval_posed(mesh, predictor.skeleton) if args.posed else replace(mesh, rig=None, normals=None)
        if mesh is None:
            continue
        rows += both_ways(kind, path.stem, cues(predictor, mesh_reading(predictor, mesh)))
    lines = ["# Facing cues", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/facing_cues.py "
             f"--weights {args.weights.name} " + ("--posed" if args.posed else f"--synthetic {args.synthetic} --seed {args.seed}")
             + "`. Toes: how far the toe "
             "bones' weights reach forward beyond the ankles (share of the height); entropy: mean weight entropy at "
             "the decoded vertices (nats). \"Turned\": read again turned half round. Right answer: a character facing "
             "-Z should be turned, one facing +Z not.", "",
             "| set | character | faces | toes | toes turned | entropy | entropy turned | feet | feet turned |",
             "|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r[0]} | {r[1]} | {r[2]} | " + " | ".join(f"{v:.3f}" for v in r[3:]) + " |" for r in rows]
    lines += ["", *tallies([r for r in rows if r[2] == "+Z"])]
    write_results(f"facing_cues_{args.weights.stem}" + ("_posed" if args.posed else ""), lines)


if __name__ == "__main__":
    main()
