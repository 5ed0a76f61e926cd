"""Which way does a character face? `orientation.turned_around` on held-out synthetic characters (posed, read as splats
from their surface samples) and on the dev set's real humanoids (rest inputs, through `animatable.rig`), each as it
comes (facing +Z) and turned half round the up axis (facing away): how many facing away are turned round, and how
many facing +Z are wrongly turned. Also standing sideways (a quarter turn about the up axis, facing +X or -X, one
each in turn): how many end up rigged facing +Z (synthetic: `orientation.settled`; real: the character's own left
hand on its left).

    .venv/bin/python benchmarks/facing.py [--weights FILE] [--synthetic 32] [--seed 30000] [--cues-only]
                                          # writes benchmarks/results/facing.md (facing_WEIGHTS.md for weights other than
                                          # the shipped orientation network's; _cues_only without the classifier)

The rule (`orientation.turned_around`: toes short of SURE_FACING, the quick entropy not clearly lower as it stands,
the second reading's weights surer and its toes or the surface below its ankles further forward) was chosen on
synthetic seed 20,000 and the dev set's rest inputs (`facing_cues.py`), the seed 30,000 not looked at for it. In the
thirty-ninth session it was narrowed, for characters as their files stand, to all three cues, from strongly posed
characters of data seeds 30,000 and 50,000 (docs/rigging.md step 4): for that choice this seed is not fresh.
Then the shipped turn classifier has the last word (`orientation.faced`, as in the rig; not with --cues-only). Its
threshold was chosen on data seeds 30,000 and 50,000 too (`tools/turns_classifier.py facing --synthetic 100`).
"""

import platform
from dataclasses import replace

import numpy as np
import torch

from animatable.data.synthetic import SampleConfig
from animatable.io import Frame, Splats, read_character
from animatable.predict import FACING, ORIENTERS, Predictor, mean_entropy
from animatable.geometry.rotations import axis_angle_to_matrix, nearest_quarter_turn
from animatable.orientation import HALF_TURN as HALF, Reading, faced, settled, turned_around
from animatable.rigging import FACING_DOUBT, rig_character
from tables import character_parser, results_name, synthetic_samples, write_results



def synthetic_turned(predictor: Predictor, sample: dict, R: np.ndarray) -> tuple[bool, bool, float]:
    """(turned round, left as it is with a facing warning, mean weight entropy as it comes) for the sample turned by
    R (3, 3)."""
    points, normals = sample["points"].astype(np.float64) @ R.T, sample["normals"].astype(np.float64) @ R.T
    character = Splats(positions=points, frame=Frame("sample", "points-ply"))
    pred = predictor(points, normals, points)
    reading = Reading(character, points, normals, pred)
    out = faced(turned_around(reading, predictor) or reading, predictor)
    return out.around, out.facing_doubt, float(mean_entropy(pred.weights))


def real_turned(predictor: Predictor, character) -> tuple[bool, bool]:
    """(turned round, facing warning) for a mesh rigged as `animatable.rig` rigs it."""
    report = rig_character(character, predictor).report
    return report["turned_around"], FACING_DOUBT in report["warnings"]


def sideways(i: int) -> np.ndarray:
    """(3, 3) a quarter turn about the up axis: facing +X for even i, -X for odd."""
    return axis_angle_to_matrix(np.array([0.0, np.pi / 2 if i % 2 == 0 else -np.pi / 2, 0.0]))


def synthetic_sideways(predictor: Predictor, sample: dict, R: np.ndarray) -> bool:
    """Whether the sample turned by R (3, 3) is read facing +Z after the turn search and the facing check."""
    points, normals = sample["points"].astype(np.float64) @ R.T, sample["normals"].astype(np.float64) @ R.T
    reading = Reading(Splats(positions=points, frame=Frame("sample", "points-ply")), points, normals,
                      predictor(points, normals, points))
    return bool(np.array_equal(nearest_quarter_turn(settled(reading, predictor).turn[:3, :3] @ R)[0], np.eye(3)))


def real_sideways(predictor: Predictor, mesh, R: np.ndarray) -> bool:
    """Whether the mesh turned by R (3, 3) is rigged with its own left hand on its left."""
    rigged = rig_character(replace(mesh, vertices=mesh.vertices @ R.T, normals=None), predictor)
    posed = dict(zip(rigged.rig.names, rigged.posed_heads()))
    return bool((posed["mixamorig:LeftHand"] - posed["mixamorig:RightHand"]) @ R[:, 0] > 0)


def main():
    parser = character_parser(30_000)
    parser.add_argument("--cues-only", action="store_true", help="without the turn classifier (`predict.FACING`)")
    args = parser.parse_args()
    torch.set_num_threads(2)
    predictor = Predictor.load(args.weights, facing=None if args.cues_only else FACING)
    rows, surer = [], 0
    cfg = SampleConfig(n_points=predictor.n_points, n_queries=16)
    for i, s in enumerate(synthetic_samples(args.seed, args.synthetic, cfg)):
        (away, away_doubt, away_entropy), (wrong, doubt, entropy) = synthetic_turned(predictor, s, HALF), synthetic_turned(predictor, s, np.eye(3))
        rows.append(("synthetic", f"#{i}", away, away_doubt, wrong, doubt, synthetic_sideways(predictor, s, sideways(i))))
        surer += entropy < away_entropy
    for i, path in enumerate(sorted(args.data.glob("*.glb")) if args.data.exists() else []):
        mesh = replace(read_character(path), rig=None)
        away = real_turned(predictor, replace(mesh, vertices=mesh.vertices @ HALF.T, normals=None))
        rows.append(("real", path.stem, *away, *real_turned(predictor, mesh), real_sideways(predictor, mesh, sideways(i))))
    lines = ["# Facing away", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/facing.py "
             f"--weights {args.weights.name} --synthetic {args.synthetic} --seed {args.seed}{' --cues-only' * args.cues_only}`. Synthetic: held-out posed characters read as splats "
             "(their 4,096 surface samples); real: the dev set's humanoids as rest inputs through `animatable.rig`. "
             "Facing away: the input turned half round the up axis. Sideways: a quarter turn about it (facing +X for "
             "even rows, -X for odd), rigged facing +Z afterwards. Warned: the report's \"facing uncertain\" "
             "warning (turned round or not).", "",
             "| set | character | facing away: turned round | facing away: warned | facing +Z: wrongly turned | facing +Z: warned | sideways: faces +Z |",
             "|---|---|---|---|---|---|---|"]
    yes = lambda b: "yes" if b else "no"
    lines += [f"| real | {r[1]} | " + " | ".join(yes(b) for b in r[2:]) + " |" for r in rows if r[0] == "real"]
    for kind in ("synthetic", "real"):
        sel = [r for r in rows if r[0] == kind]
        if sel:
            lines.append(f"| **{kind}, {len(sel)}** | | " + " | ".join(f"**{sum(r[c] for r in sel)} of {len(sel)}**"
                                                                      for c in (2, 3, 4, 5, 6)) + " |")
    lines += ["", f"Mean weight entropy lower facing +Z than facing away: {surer} of {args.synthetic} synthetic characters."]
    write_results(results_name("facing", args.weights, ORIENTERS["standard"]) + "_cues_only" * args.cues_only, lines)


if __name__ == "__main__":
    main()
