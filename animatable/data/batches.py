"""From samples to network batches: the unit frame (re-centred, scaled), hierarchical sampling near the hands, FPS
latent indices, normal corruption."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import torch

from ..geometry import transforms
from ..geometry.dual_quaternions import dq_from_matrix, dq_to_matrix

if TYPE_CHECKING:
    from ..model.config import ModelConfig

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


# Hierarchical sampling (paper §3.3, S2.1): a hand's samples come from a ball about the centroid of its joints (the
# hand and finger bones' heads and tails) reaching HAND_REACH times as far as its farthest joint plus HAND_PAD of the
# unit frame, room for the first reading's error. Real characters' hands reach 0.15 of the unit frame from that
# centroid (median; 0.23 at the 90th percentile; anny's 0.12), and their balls so hold 2-4 % of the surface.
HAND_REACH = 1.25
HAND_PAD = 0.03
POOL = 8                            # a model with hand samples draws them from this many times its N surface samples


def pool_size(cfg: "ModelConfig") -> int:
    """How many surface samples beyond N a model's hand samples are drawn from (with the N): none without them."""
    return (POOL - 1) * cfg.n_points if cfg.hand_points else 0


def hand_balls(heads: np.ndarray, tails: np.ndarray, hands: tuple[np.ndarray, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Centres (2, 3) and radii (2,) of the balls the hand samples are drawn from, for bones (K, 3) in the unit
    frame and the skeleton's hand bones (`Skeleton.hands`)."""
    joints = [np.concatenate([heads[h], tails[h]]) for h in hands]                    # (2J, 3) per hand
    centres = np.stack([j.mean(0) for j in joints])
    reach = np.array([np.linalg.norm(j - c, axis=1).max() for j, c in zip(joints, centres)])
    return centres, HAND_REACH * reach + HAND_PAD


def ball_rows(points: np.ndarray, centre: np.ndarray, radius: float, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n,) indices of points (P, 3): n of those within ``radius`` of ``centre``, drawn without replacement, or
    the n nearest where fewer lie within."""
    d = np.linalg.norm(points - centre, axis=1)
    inside = np.flatnonzero(d < radius)
    if len(inside) >= n:
        return rng.choice(inside, n, replace=False)
    return np.argsort(d)[:n] if len(points) >= n else rng.choice(len(points), n)


def with_hands(points: np.ndarray, normals: np.ndarray, pool: tuple[np.ndarray, np.ndarray] | None, centres: np.ndarray,
               radii: np.ndarray, n_hand: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """The uniform samples (N, 3) and normals followed by ``n_hand`` samples in each hand's ball (`hand_balls`),
    drawn from them and the ``pool`` (more samples (P, 3) and their normals, same frame): (N + 2 n_hand, 3) each."""
    every = points if pool is None else np.concatenate([points, pool[0]])
    every_normals = normals if pool is None else np.concatenate([normals, pool[1]])
    rows = np.concatenate([ball_rows(every, c, r, n_hand, rng) for c, r in zip(centres, radii)])
    return np.concatenate([points, every[rows]]), np.concatenate([normals, every_normals[rows]])


def hand_latent_indices(points: np.ndarray, n_points: int, n_hand: int, hand_latents: int) -> np.ndarray:
    """(2 L,) latent indices into points (N + 2 n_hand, 3) laid out as `with_hands` makes them, FPS'd apart among
    each hand's samples (FPS over them all would thin the hands back out); they follow the uniform samples' M."""
    return np.concatenate([start + latent_indices(points[start: start + n_hand], hand_latents)
                           for start in (n_points, n_points + n_hand)])


def sample_pool(sample: dict) -> tuple[np.ndarray, np.ndarray] | None:
    """A sample's pool of more surface samples and their normals (`SampleConfig.pool`), None without one."""
    return (sample["pool_points"], sample["pool_normals"]) if "pool_points" in sample else None


def collate(samples: list[dict], cfg: "ModelConfig", rng: np.random.Generator, train: bool = True,
            frame_jitter: float = 0.0, hands: tuple[np.ndarray, ...] | None = None, hand_noise: float = 0.0,
            hand_joints: np.ndarray | None = None) -> dict:
    """Torch batch for `Rigger.forward` from samples: ``cfg.n_points`` of each sample's surface points, unit frame
    shrunk by ``cfg.frame`` (in training each sample's factor is drawn from frame ± frame_jitter), FPS latents,
    and (in training) corrupted normals. With ``hands`` (`Skeleton.hands`) and a model with hand samples, each
    sample also gets ``cfg.hand_points`` per hand from its surface samples and pool ("pool_points"), about its
    true hands moved by a normal draw of ``hand_noise`` (unit frame, per axis), with ``cfg.hand_latents`` each;
    ``hand_joints`` (B, K, 6), unit-frame heads and tails (a first reading's), put the hands there instead."""
    rows = []
    for i, s in enumerate(samples):
        pick = rng.choice(len(s["points"]), cfg.n_points, replace=len(s["points"]) < cfg.n_points)
        s = {**s, "points": s["points"][pick], "normals": s["normals"][pick]}
        centre, scale = unit_frame(s["points"], cfg.frame + (rng.uniform(-frame_jitter, frame_jitter) if train and frame_jitter else 0.0))
        s = {**to_unit(s, centre, scale), "centre": centre.astype(np.float32), "scale": np.float32(scale)}
        s["latent_idx"] = latent_indices(s["points"], cfg.n_latents)
        if hands is not None and cfg.hand_points:
            bones = (s["heads"], s["tails"]) if hand_joints is None else (hand_joints[i][:, :3], hand_joints[i][:, 3:])
            centres, radii = hand_balls(*bones, hands)
            centres = centres + rng.normal(scale=hand_noise, size=centres.shape) if hand_noise else centres
            pool = sample_pool(s)
            pool = None if pool is None else (((pool[0] - centre) / scale).astype(np.float32), pool[1])
            s["points"], s["normals"] = with_hands(s["points"], s["normals"], pool, centres, radii, cfg.hand_points, rng)
            s["latent_idx"] = np.concatenate([s["latent_idx"], hand_latent_indices(s["points"], cfg.n_points, cfg.hand_points,
                                                                                   cfg.hand_latents)])
        if train:
            s["normals"] = corrupted_normals(s["normals"], rng)
        rows.append(s)
    keys = ["points", "normals", "latent_idx", "queries", "query_weights", "heads", "tails", "rest_heads",
            "rest_tails", "pose_to_rest", "bone_mask", "centre", "scale"]
    return {k: torch.as_tensor(np.stack([r[k] for r in rows])) for k in keys if k in rows[0]}
