"""Validation of trained weights on real rigged characters: rest and posed inputs made from each character's own
rig, scored against it (bone error in % of height on the bones the rig has, weight error on its vertices)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

from ..data.batches import latent_indices, unit_frame
from ..data.poses import random_pose
from ..data.real import real_bodies
from ..data.synthetic import SampleConfig, posed_sample
from ..model.network import Rigger


@torch.no_grad()
def predict(model: Rigger, points: np.ndarray, normals: np.ndarray, queries: np.ndarray) -> dict:
    """Joints (K, 6), pose-to-rest (K, 8) in the input's frame and weights (Q, K) for one shape."""
    centre, scale = unit_frame(points)
    unit = lambda a: torch.as_tensor(((a - centre) / scale)[None], dtype=torch.float32)
    batch = {"points": unit(points), "normals": torch.as_tensor(normals[None], dtype=torch.float32),
             "latent_idx": torch.as_tensor(latent_indices((points - centre) / scale, model.cfg.n_latents)[None]),
             "queries": unit(queries)}
    with torch.autocast("cpu", dtype=torch.bfloat16):
        out, _ = model(batch)
    joints = out["joints"][0].float().numpy() * scale + np.tile(centre, 2)
    return {"joints": joints, "weights": out["weight_logits"][0].float().softmax(-1).numpy()}


def evaluate_real(model: Rigger, folder: str | Path, seed: int = 0) -> list[dict]:
    """Per character and input kind (rest, posed): mean bone-head error (% of height) and weight error."""
    rng = np.random.default_rng(seed)
    rows = []
    for body, mask in real_bodies(folder):
        height = np.ptp(body.vertices[:, 1])
        for kind in ("rest", "posed"):
            R = random_pose(body.skeleton, rng, intensity=0.0 if kind == "rest" else 0.5)
            s = posed_sample(body, R, rng, SampleConfig(n_points=model.cfg.n_points, n_queries=2048), mask)
            p = predict(model, s["points"], s["normals"], s["query_points"])
            err = np.linalg.norm(p["joints"][:, :3] - s["heads"], axis=1)[mask].mean()
            rows.append({"character": Path(body.info["source"]).stem, "input": kind, "bones": int(mask.sum()),
                         "joint_err_pct": float(100 * err / height),
                         "weight_err": float(0.5 * np.abs(p["weights"] - s["query_weights"]).sum(1).mean())})
    return rows
