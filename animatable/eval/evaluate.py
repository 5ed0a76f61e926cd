"""`animatable eval`: strip each rigged character's rig, make its inputs (rest, posed, turned, A-pose), rig them, and score the result
against the original rig (skeleton, weights, deformation, pose-to-rest, speed), beside the baselines a user has:
bone heat and Blender's automatic weights on the true skeleton (weights only), and a template skeleton scaled
into the bounding box (the floor). Everything is compared on the standard skeleton: the character's joints are
matched to standard bones by name, bones it lacks are left out, and weights of unmatched joints roll up to their
nearest matched ancestor (`data.real.standard_body`)."""

from __future__ import annotations

import logging
import time
import zlib
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..data.poses import lowered_arms, random_pose, whole_body_turn
from ..data.real import standard_body
from ..data.synthetic import pose_transforms
from ..geometry import transforms
from ..geometry.rotations import HALF_TURN
from ..geometry.skinning import linear_blend
from ..io import Mesh, read_character
from ..predict import Predictor
from ..rigging import FLOOR, RigOptions, on_base, rig_reading, standing_alone, surest_rig
from ..rigs import rig_from_bones
from ..skinning.heat import HeatOptions, heat_weights
from .metrics import test_poses, weight_error
from .real import rolled_up
from .skeleton_metrics import skeleton_scores

POSE_INTENSITY = 0.5        # posed inputs: seeded random poses at half the joint limits
A_POSE = 45.0               # the A-pose input's upper arms hang this many degrees below horizontal, as characters
                            # are mostly modelled and generated (benchmarks/stance.py's 45° column)
VISUAL_BONES = ("mixamorig:LeftArm", "mixamorig:RightUpLeg")  # weight heat maps in the visual sheet


def evaluate_folder(folder: str | Path, predictor: Predictor, blender: bool = False, seed: int = 0,
                    progress: bool = True) -> list[dict]:
    """One row per character and input kind (`eval_inputs`) for every rigged GLB/VRM in ``folder``."""
    from tqdm import tqdm

    paths = sorted(p for p in Path(folder).iterdir() if p.suffix.lower() in (".glb", ".gltf", ".vrm"))
    rows = []
    for path in tqdm(paths, desc="evaluating", unit="character", disable=not progress):
        mesh = read_character(path)
        if mesh.rig is None:
            continue
        try:
            rows += evaluate_character(mesh, predictor, character_rng(path.stem, seed), blender)
        except ValueError as err:                                           # no hips, no skin: not comparable
            logging.getLogger(__name__).warning("skipping %s: %s", path.name, err)
    return rows


def character_rng(name: str, seed: int = 0) -> np.random.Generator:
    """The seeded generator behind one character's posed and turned inputs: its own stream, from its name, so each
    character gets its own pose and turn (a generator seeded alike for all gave all 11 the same turn) and adding a
    character changes no other's."""
    return np.random.default_rng([seed, zlib.crc32(name.encode())])


def evaluate_character(mesh: Mesh, predictor: Predictor, rng: np.random.Generator, blender: bool = False) -> list[dict]:
    body, mask = standard_body(mesh, predictor.skeleton)
    s = body.skeleton
    height = float(np.ptp(body.vertices[:, 1]))
    scale = float(np.ptp(body.vertices, axis=0).max())                      # the paper's unit: longest bbox side
    truth_rig = rig_from_bones(s, body.heads, body.tails, body.weights)
    poses = _test_poses(truth_rig, mask)
    name = Path(mesh.frame.path).stem
    inputs, _ = eval_inputs(replace(mesh, rig=None), body, rng)
    rows, rest_result = [], None
    for kind, (character, heads, tails) in inputs.items():
        start = time.perf_counter()
        reading, result = surest_rig(character, predictor)                 # read without a base it stands on
        seconds = time.perf_counter() - start
        K = s.n_bones                                                       # a base's own joint, if any, comes after
        ph, pt = (b[:K] for b in result.posed_bones())
        W = rolled_up(result.weights[:, :K], s, mask)
        row = {"character": name, "input": kind, "vertices": mesh.n_verts, "bones": int(mask.sum()), "seconds": seconds,
               **scores(ph, pt, heads, tails, mask, s.fingers, height, scale, "ours"),
               "ours_weight_err": weight_error(W, body.weights)}
        if kind == "rest":
            rest_result = result
            cols = [s.index(b) for b in VISUAL_BONES]
            row["ours_deform_pct"] = deformation(truth_rig, ph, pt, W, body, poses, height)
            alone, base = standing_alone(character)
            for source in ("heat", "blend"):                               # the other weight sources, same reading
                other = rig_reading(alone, reading, predictor, RigOptions(weights=source))
                other = on_base(other, character, base, reading.turn)
                other = rolled_up(other.weights[:, :K], s, mask)
                row[f"ours_{source}_weight_err"] = weight_error(other, body.weights)
                row[f"ours_{source}_deform_pct"] = deformation(truth_rig, ph, pt, other, body, poses, height)
            row["_visual"] = {"vertices": body.vertices, "truth_heads": body.heads, "heads": ph, "mask": mask,
                              "weights": W[:, cols], "truth_weights": body.weights[:, cols]}
            row.update(_baselines(mesh, body, mask, truth_rig, poses, height, scale, blender))
        elif kind == "turned":                                              # the turn search's job
            row["turned_deg"] = result.report["turned_deg"]
        else:                                                               # pose-to-rest: rest from posed vs from rest
                                                                            # (posed, A-pose)
            row["rest_recovery_pct"] = float(100 * np.linalg.norm(result.character.vertices - rest_result.character.vertices,
                                                                  axis=1).mean() / height)
        rows.append(row)
    return rows


def eval_inputs(bare: Mesh, body, rng: np.random.Generator) -> tuple[dict, np.ndarray]:
    """The eval's inputs of one rig-less character with its standard body, by kind — "rest" (as it comes), "posed"
    (`posed_input`), "turned" (that pose turned one of the ways files come, `data.poses.whole_body_turn`), "A-pose"
    (the rest with its upper arms hung A_POSE below horizontal, `data.poses.lowered_arms`; no draw, so the others'
    stay as they were) — each (character, true heads (K, 3), true tails (K, 3)); and the turn (3, 3) that made
    "turned" from "posed"."""
    moved = lambda M: (transforms.apply(M, body.heads[:, None])[:, 0], transforms.apply(M, body.tails[:, None])[:, 0])
    posed, M = posed_input(bare, body, rng)
    posed_heads, posed_tails = moved(M)
    R = whole_body_turn(rng)
    T = transforms.about(R, posed.vertices.mean(0))
    a_pose, A = posed_as(bare, body, lowered_arms(body.skeleton, body.heads, (A_POSE, A_POSE)))
    return {"rest": (bare, body.heads, body.tails), "posed": (posed, posed_heads, posed_tails),
            "turned": (replace(posed, vertices=transforms.apply(T, posed.vertices)),        # lying, upside down, ...
                       transforms.apply(T, posed_heads), transforms.apply(T, posed_tails)),
            "A-pose": (a_pose, *moved(A))}, R


def posed_input(bare: Mesh, body, rng: np.random.Generator) -> tuple[Mesh, np.ndarray]:
    """The eval's posed input: the rig-less mesh skinned by its standard body (`data.real.standard_body`) into a
    seeded random pose at POSE_INTENSITY of the joint limits, standing on the rest input's floor (`on_floor`), and the
    (K, 4, 4) pose transforms."""
    posed, M = posed_as(bare, body, random_pose(body.skeleton, rng, intensity=POSE_INTENSITY))
    lift = on_floor(posed.vertices, bare.vertices)
    return replace(posed, vertices=transforms.apply(lift, posed.vertices)), lift @ M


def on_floor(points: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """(4, 4) the lift that stands ``points`` (V, 3) on the floor of ``rest`` (V, 3), each floor a low quantile of
    the heights (`rigging.FLOOR`): a pose bends the legs about the hips, which stay put, so a posed body's feet
    would float where a posed character's stand, and the T-pose the rig brings back stands where its feet are."""
    return transforms.compose(t=np.array([0.0, np.quantile(rest[:, 1], FLOOR) - np.quantile(points[:, 1], FLOOR), 0.0]))


def posed_as(bare: Mesh, body, R: np.ndarray) -> tuple[Mesh, np.ndarray]:
    """The rig-less mesh skinned by its standard body into the pose of local rotations R (K, 3, 3), and the (K, 4, 4)
    pose transforms."""
    M = pose_transforms(body, R)
    return replace(bare, vertices=linear_blend(body.vertices, body.weights.astype(np.float64), M), normals=None), M


def stance_of(mesh: Mesh, body, skeleton, angle: float, turned: bool = False) -> tuple[Mesh, np.ndarray]:
    """The rig-less ``mesh`` skinned by its standard body with its upper arms hung ``angle`` degrees below horizontal
    (`data.poses.lowered_arms`; ``turned``: then turned half round the up axis, facing away), and the (K, 4, 4) pose
    transforms that take its rest bones there."""
    character, M = posed_as(replace(mesh, rig=None), body, lowered_arms(skeleton, body.heads, (angle, angle)))
    if not turned:
        return character, M
    T = transforms.about(HALF_TURN, character.vertices.mean(0))
    return replace(character, vertices=transforms.apply(T, character.vertices)), T @ M


def scores(heads, tails, truth_heads, truth_tails, mask, fingers, height, scale, prefix: str) -> dict:
    """Skeleton metrics on the bones the character has (% of the longest bbox side) and mean per-bone head error
    (% of height), body and fingers apart."""
    sk = skeleton_scores(heads[mask], tails[mask], truth_heads[mask], truth_tails[mask], scale)
    err = 100 * np.linalg.norm(heads - truth_heads, axis=1) / height
    out = {f"{prefix}_{k}": v for k, v in sk.items()}
    out[f"{prefix}_bone_err_pct"] = {int(k): float(err[k]) for k in np.flatnonzero(mask)}  # per standard bone
    out[f"{prefix}_joint_err_pct"] = float(err[mask & ~fingers].mean())
    out[f"{prefix}_finger_err_pct"] = float(err[mask & fingers].mean()) if (mask & fingers).any() else float("nan")
    return out


def deformation(truth_rig, heads, tails, weights, body, poses, height) -> float:
    """Mean vertex distance (% of height) between the truth rig and a rig of (heads, tails, weights) on the same rest
    vertices, both posed by the same joint-local rotations (P, K, 3, 3)."""
    rig = rig_from_bones(body.skeleton, heads, tails, weights)
    a, b = (_posed(r, body.vertices, poses) for r in (rig, truth_rig))
    return float(100 * np.linalg.norm(a - b, axis=-1).mean() / height)


def _posed(rig, vertices, R) -> np.ndarray:
    local = np.tile(rig.rest_local(), (len(R), 1, 1, 1))
    local[..., :3, :3] = R
    return rig.deform(vertices, local)


def _test_poses(rig, mask) -> np.ndarray:
    """(3, K, 3, 3) seeded random joint rotations up to 35°, identity on bones the character lacks."""
    R = test_poses(rig, n=3, seed=0)[..., :3, :3]
    return np.where(mask[None, :, None, None], R, np.eye(3))


def template_bones(skeleton, vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The template skeleton scaled uniformly to the character's height, centred on its bounding box, feet on its floor."""
    lo, hi = vertices.min(0), vertices.max(0)
    t_lo, t_hi = np.minimum(skeleton.heads.min(0), skeleton.tails.min(0)), np.maximum(skeleton.heads.max(0), skeleton.tails.max(0))
    k = (hi[1] - lo[1]) / (t_hi[1] - t_lo[1]) * 0.95                        # the template's bones stop short of the skin
    shift = np.array([(lo[0] + hi[0]) / 2, lo[1], (lo[2] + hi[2]) / 2]) - k * np.array([(t_lo[0] + t_hi[0]) / 2, t_lo[1], (t_lo[2] + t_hi[2]) / 2])
    return skeleton.heads * k + shift, skeleton.tails * k + shift


def _baselines(mesh, body, mask, truth_rig, poses, height, scale, blender: bool) -> dict:
    s = body.skeleton
    out = {}
    W = heat_weights(body.vertices, body.faces, body.heads, body.tails, active=mask, options=HeatOptions()).weights
    out["heat_weight_err"] = weight_error(W, body.weights)
    out["heat_deform_pct"] = deformation(truth_rig, body.heads, body.tails, W, body, poses, height)
    th, tt = template_bones(s, body.vertices)
    out.update(scores(th, tt, body.heads, body.tails, mask, s.fingers, height, scale, "template"))
    W = rolled_up(heat_weights(body.vertices, body.faces, th, tt, options=HeatOptions()).weights, s, mask)
    out["template_weight_err"] = weight_error(W, body.weights)
    out["template_deform_pct"] = deformation(truth_rig, th, tt, W, body, poses, height)
    if blender:
        from .blender import blender_weights

        rig = mesh.rig
        active = rig.weights.sum(0) > 0
        W, *_ = blender_weights(Path(mesh.frame.path), mesh, rig, [n for n, a in zip(rig.names, active) if a])
        blended, _ = standard_body(replace(mesh, rig=replace(rig, weights=W.astype(np.float32))), s)
        out["blender_weight_err"] = weight_error(blended.weights, body.weights)
        out["blender_deform_pct"] = deformation(truth_rig, body.heads, body.tails, blended.weights, body, poses, height)
    return out


def evaluate_synthetic(predictor: Predictor, n: int, seed: int = 10_000) -> list[dict]:
    """Held-out synthetic samples (a seed no training run uses): skeleton metrics and weight error on the sample's
    query vertices. Needs the `anny` package (the train extra)."""
    from ..data.batches import sample_pool
    from ..data.shards import AnnySource, sample_at
    from ..data.synthetic import SampleConfig

    source, rows = AnnySource(), []
    config = SampleConfig(n_points=predictor.n_points, n_queries=2048, pool=predictor.n_pool)
    for i in range(n):
        smp = sample_at(source, seed, i, config)
        mask = smp["bone_mask"]
        heads, tails = smp["heads"].astype(np.float64), smp["tails"].astype(np.float64)
        height = float(smp["posed_height"])
        scale = float(np.ptp(smp["points"], axis=0).max())
        p = predictor(smp["points"].astype(np.float64), smp["normals"].astype(np.float64), smp["query_points"].astype(np.float64),
                      pool=sample_pool(smp))
        rows.append({"character": f"synthetic_{i:03d}", "input": "synthetic",
                     **scores(p.heads, p.tails, heads, tails, mask, predictor.skeleton.fingers, height, scale, "ours"),
                     "ours_weight_err": weight_error(rolled_up(p.weights, predictor.skeleton, mask), smp["query_weights"])})
    return rows
