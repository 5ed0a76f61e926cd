"""Validation of trained weights on real rigged characters: rest and posed inputs made from each character's own
rig, scored against it (bone error in % of height on the bones the rig has; weight error on its vertices, learned
and by bone heat on the predicted skeleton). Predictions go through `predict.Predictor` as in `animatable rig`; the
rig's steps around the network (the turn search, joints put back inside the mesh: `rigging.character_reading`) are
left out, so this scores the network (`animatable eval` scores the whole rig)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..data.batches import sample_pool
from ..data.poses import random_pose
from ..data.real import real_bodies
from ..data.synthetic import SampleConfig, posed_sample
from ..predict import Predictor
from ..skinning import blended
from ..skinning.heat import HeatOptions, heat_weights
from .metrics import weight_error


def rolled_up(weights: np.ndarray, skeleton, mask: np.ndarray) -> np.ndarray:
    """(V, K) weights with each bone the character lacks (mask False) handed to its nearest present ancestor."""
    owner = skeleton.kept_ancestor(mask)
    out = np.zeros_like(weights)
    np.add.at(out.T, np.where(owner >= 0, owner, 0), weights.T)
    return out


def real_inputs(bodies: str | Path | list, n_points: int, seed: int = 0, pool: int = 0):
    """Each rigged character as a rest and a posed input (seeded random pose at half the joint limits): yields
    (body, bone mask, kind, sample with ``n_points`` surface samples (and a ``pool`` of more), its vertices (V, 3) in mesh order, their true
    weights (V, K)). ``bodies``: a folder of rigged characters, or what `data.real.real_bodies` read from one."""
    rng = np.random.default_rng(seed)
    for body, mask in real_bodies(bodies) if isinstance(bodies, (str, Path)) else bodies:
        for kind in ("rest", "posed"):
            R = random_pose(body.skeleton, rng, intensity=0.0 if kind == "rest" else 0.5)
            s = posed_sample(body, R, rng, SampleConfig(n_points=n_points, n_queries=len(body.vertices), pool=pool), mask)
            order = np.argsort(s["query_index"])                            # every vertex, back in mesh order
            yield body, mask, kind, s, s["query_points"][order].astype(np.float64), s["query_weights"][order]


def evaluate_real(predictor: Predictor, bodies: str | Path | list, seed: int = 0, heat: bool = True) -> list[dict]:
    """Per character and input kind (rest, posed): mean bone-head error (% of height; also over the body's bones and
    the fingers' apart, NaN for a character without fingers), learned weight error and
    (with ``heat``) the weight error of bone heat on the predicted skeleton and of the mean of both
    (`RigOptions.weights` "blend"), all on the character's vertices (`real_inputs`)."""
    skeleton = predictor.skeleton
    rows = []
    for body, mask, kind, s, vertices, truth in real_inputs(bodies, predictor.n_points, seed, predictor.n_pool):
        height = np.ptp(body.vertices[:, 1])
        p = predictor(s["points"], s["normals"], vertices, pool=sample_pool(s))
        err = 100 * np.linalg.norm(p.heads - s["heads"], axis=1) / height                # (K,) % of height
        fingers = mask & skeleton.fingers
        row = {"character": Path(body.info["source"]).stem, "input": kind, "bones": int(mask.sum()),
               "joint_err_pct": float(err[mask].mean()), "body_err_pct": float(err[mask & ~skeleton.fingers].mean()),
               "finger_err_pct": float(err[fingers].mean()) if fingers.any() else float("nan")}
        if p.weights is not None:                                           # the coarse stage has none
            row["weight_err"] = weight_error(rolled_up(p.weights, skeleton, mask), truth)
        if heat:
            W = heat_weights(vertices, body.faces, p.heads, p.tails, options=HeatOptions()).weights
            row["heat_weight_err"] = weight_error(rolled_up(W, skeleton, mask), truth)
            row["blend_weight_err"] = weight_error(rolled_up(blended(p.weights, W), skeleton, mask), truth)
        rows.append(row)
    return rows
