"""From samples to network batches: the unit frame (re-centred, scaled), FPS latent indices, normal corruption."""

from __future__ import annotations

import numpy as np
import torch

from ..geometry import transforms
from ..geometry.dual_quaternions import dq_from_matrix, dq_to_matrix

POINT_FIELDS = ("points", "queries", "heads", "tails", "rest_heads", "rest_tails")


def unit_frame(points: np.ndarray, frame: float = 1.0) -> tuple[np.ndarray, float]:
    """Centre (3,) and scale of the frame in which ``points`` (N, 3) fill [-1/frame, 1/frame] (bounding-box based;
    ``frame``: the model's shrink, `ModelConfig.frame`)."""
    lo, hi = points.min(0), points.max(0)
    return (lo + hi) / 2, float(max((hi - lo).max() / 2, 1e-9)) * frame


def to_unit(sample: dict, centre: np.ndarray, scale: float) -> dict:
    """A sample's positions mapped by x -> (x - centre) / scale, and its pose-to-rest transforms conjugated to match."""
    out = dict(sample)
    out["queries"] = sample["query_points"]
    for key in POINT_FIELDS:
        if key in out:
            out[key] = ((out[key] - centre) / scale).astype(np.float32)
    if "pose_to_rest" in sample:
        M = dq_to_matrix(sample["pose_to_rest"].astype(np.float64))               # (K, 4, 4), world frame
        # in the unit frame: x -> R x + (R c - c + t) / s
        t = (np.einsum("kij,j->ki", M[:, :3, :3], centre) - centre + M[:, :3, 3]) / scale
        out["pose_to_rest"] = dq_from_matrix(transforms.compose(M[:, :3, :3], t)).astype(np.float32)
    return out


def corrupted_normals(normals: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Training-time normal corruption so splats and bad meshes work: a random share of normals flipped, jittered
    or zeroed, and a quarter of the samples lose all normals."""
    if rng.random() < 0.25:
        return np.zeros_like(normals)
    n = normals.copy()
    pick = rng.random(len(n))
    n[pick < 0.1] *= -1
    jitter = pick > 0.8
    n[jitter] += rng.normal(scale=0.3, size=(jitter.sum(), 3))
    return (n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-6)).astype(np.float32)


def latent_indices(points: np.ndarray, m: int) -> np.ndarray:
    """(m,) farthest-point-sampling indices into points (N, 3), starting from point 0 so batches are reproducible."""
    import fpsample

    return fpsample.bucket_fps_kdline_sampling(np.ascontiguousarray(points, np.float32), m, h=5, start_idx=0).astype(np.int64)


def collate(samples: list[dict], n_points: int, n_latents: int, rng: np.random.Generator, train: bool = True,
            frame: float = 1.0, frame_jitter: float = 0.0) -> dict:
    """Torch batch for `Rigger.forward` from samples: ``n_points`` of each sample's surface points, unit frame
    shrunk by ``frame`` (`ModelConfig.frame`; in training each sample's factor is drawn from frame ± frame_jitter),
    FPS latents, and (in training) corrupted normals."""
    rows = []
    for s in samples:
        pick = rng.choice(len(s["points"]), n_points, replace=len(s["points"]) < n_points)
        s = {**s, "points": s["points"][pick], "normals": s["normals"][pick]}
        centre, scale = unit_frame(s["points"], frame + (rng.uniform(-frame_jitter, frame_jitter) if train and frame_jitter else 0.0))
        s = {**to_unit(s, centre, scale), "centre": centre.astype(np.float32), "scale": np.float32(scale)}
        if train:
            s["normals"] = corrupted_normals(s["normals"], rng)
        s["latent_idx"] = latent_indices(s["points"], n_latents)
        rows.append(s)
    keys = ["points", "normals", "latent_idx", "queries", "query_weights", "heads", "tails", "rest_heads",
            "rest_tails", "pose_to_rest", "bone_mask", "centre", "scale"]
    return {k: torch.as_tensor(np.stack([r[k] for r in rows])) for k in keys if k in rows[0]}
