"""One training sample with exact ground truth: a rest body posed by joint rotations, surface samples, query
vertices with weights, posed and rest bones, and the per-bone pose-to-rest transform as a dual quaternion."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry import kinematics, transforms
from ..geometry.dual_quaternions import dq_from_matrix, dq_to_matrix
from ..geometry.sampling import face_normals, interpolate, sample_surface
from ..geometry.skinning import linear_blend
from ..skeleton import load_skeleton
from .accessories import animal_parts, chain_tubes, dressed, mittens, segmented
from .bodies import Body, long_armed, on_the_floor, random_bone_scales, shifted_joints, stylised
from .poses import PoseLibrary, random_pose, stance_pose


@dataclass(frozen=True)
class SampleConfig:
    n_points: int = 8192            # N surface samples fed to the encoder
    n_queries: int = 4096           # Q vertices with ground-truth weights
    rest_fraction: float = 0.2      # share of samples left in the T-pose
    stance: float = 0.0             # share of the other samples in a standing stance (data.poses.stance_pose: A-pose
                                    # to arms down)
    global_rotation: bool = False   # arbitrary whole-body rotation (the coarse stage's data)
    stylise: float = 1.0            # strength of random cartoon proportions (0: realistic bodies only)
    accessories: float = 0.5        # chance scale for clothes, hair, hats, props, eyeballs and mesh variety
    chibi: float = 0.0              # share of samples with chibi proportions (a big head on a short body)
    short_legged: float = 0.0       # share of samples with a long torso on short legs (data.bodies.BUILDS)
    animal_parts: float = 0.0       # share of samples grown ears and a tail weighted to the head and hips
    segmented: float = 0.0          # share of samples cut into rigid pieces, one per bone (data.accessories.segmented)
    joint_shift: float = 0.0        # share of samples whose elbows, knees and spine joints move along their chains
    long_arms: float = 0.0          # share of samples with long arms and big hands (data.bodies.long_armed)
    extra_bones: bool = False       # grow ears and a tail (the ears-tail skeleton, for the extra-bone fine-tune)
    motion_fraction: float = 0.5    # share of posed samples taking a frame of a motion clip (when a library is given)
    pool: int = 0                   # more surface samples, for hierarchical sampling near the hands (drawn from a
                                    # spawned generator, so every other field and later draw is as without them)
    mesh: bool = False              # also the posed mesh, "vertices" (V, 3) and "faces" (F, 3), for checks that need
                                    # its surface (benchmarks/joints_inside.py); samples of differing sizes do not stack


def pose_transforms(body: Body, R: np.ndarray) -> np.ndarray:
    """(K, 4, 4) skinning transforms (rest -> posed) for local rotations R (K, 3, 3) about the rest heads."""
    return kinematics.turned_about_heads(body.heads, body.skeleton.parents, R)


def posed_sample(body: Body, R: np.ndarray, rng: np.random.Generator, config: SampleConfig,
                 mask: np.ndarray | None = None) -> dict:
    """Ground truth arrays for ``body`` in pose R (K, 3, 3); ``mask`` (K,) marks the bones it really has (real rigs
    may lack some); float32 unless noted."""
    M = pose_transforms(body, R)                                            # (K, 4, 4)
    verts = linear_blend(body.vertices.astype(np.float32), body.weights, M.astype(np.float32))  # (V, 3), float32 is plenty here
    unit, areas = face_normals(verts, body.faces)
    points, face, bary = sample_surface(verts, body.faces, config.n_points, rng, areas)
    normals = unit[face]
    q = rng.choice(len(verts), size=config.n_queries, replace=len(verts) < config.n_queries)  # fixed Q for stacking
    heads = transforms.apply(M, body.heads[:, None])[:, 0]
    tails = transforms.apply(M, body.tails[:, None])[:, 0]
    f32 = lambda a: np.asarray(a, np.float32)
    extra = {"vertices": verts, "faces": body.faces} if config.mesh else {}
    if config.pool:
        pool, pool_face, _ = sample_surface(verts, body.faces, config.pool, rng.spawn(1)[0], areas)
        extra |= {"pool_points": f32(pool), "pool_normals": f32(unit[pool_face])}  # (P, 3) each
    return {
        **extra,
        "points": f32(points), "normals": f32(normals),                    # (N, 3) each
        "point_weights": f32(interpolate(body.weights, body.faces, face, bary)),  # (N, K)
        "query_points": f32(verts[q]), "query_weights": f32(body.weights[q]),     # (Q, 3), (Q, K)
        "query_index": q.astype(np.int32),                                 # (Q,) which rest vertices
        "posed_height": np.float32(np.ptp(verts[:, 1])),
        "heads": f32(heads), "tails": f32(tails),                          # (K, 3) posed
        "rest_heads": f32(body.heads), "rest_tails": f32(body.tails),      # (K, 3)
        "pose_to_rest": f32(dq_from_matrix(np.linalg.inv(M))),             # (K, 8)
        "bone_mask": np.ones(body.skeleton.n_bones, bool) if mask is None else np.asarray(mask, bool),  # (K,)
    }


def random_sample(body: Body, rng: np.random.Generator, config: SampleConfig = SampleConfig(),
                  mask: np.ndarray | None = None, library: PoseLibrary | None = None) -> dict:
    """A random cartoon version of ``body`` in a random pose (the T-pose for ``rest_fraction`` of samples, a standing
    stance for ``stance`` of the others)."""
    skeleton = body.skeleton
    u = rng.random() if config.chibi or config.short_legged else 1.0
    if u < config.chibi + config.short_legged:
        build = "chibi" if u < config.chibi else "short-legged"
        scales = random_bone_scales(skeleton, rng, strength=config.stylise, build=build)
    else:
        scales = random_bone_scales(skeleton, rng, strength=config.stylise * np.sqrt(rng.random()))  # skewed to strong
    if config.joint_shift and rng.random() < config.joint_shift:
        scales = shifted_joints(skeleton, scales, rng)
    if config.long_arms and rng.random() < config.long_arms:
        scales = long_armed(skeleton, scales, rng)
    body = stylised(body, scales)
    if config.segmented and rng.random() < config.segmented:
        body = segmented(body, rng)
    body = dressed(on_the_floor(body), rng, config.accessories)
    if config.animal_parts and not config.extra_bones and rng.random() < config.animal_parts:
        body = animal_parts(body, rng)
    if rng.random() < config.accessories / 8:                               # mitten hands: no finger bones
        body, hands = mittens(body)
        mask = hands if mask is None else mask & hands
    if config.extra_bones:
        body = chain_tubes(body, load_skeleton("ears-tail"), radius=rng.uniform(0.015, 0.045), rng=rng)
        mask = None if mask is None else np.concatenate([mask, np.ones(body.skeleton.n_bones - len(mask), bool)])
        skeleton = body.skeleton
    if rng.random() < config.rest_fraction:
        R = np.tile(np.eye(3), (skeleton.n_bones, 1, 1))
    elif config.stance and rng.random() < config.stance:
        R = stance_pose(skeleton, body.heads, rng)
    elif library is not None and len(library) and rng.random() < config.motion_fraction:
        R = np.tile(np.eye(3), (skeleton.n_bones, 1, 1))
        R[: library.rotations.shape[1]] = library.draw(rng)                 # extra bones (ears, tail) stay straight
        if config.global_rotation:
            R[0] = random_pose(skeleton, rng, intensity=0.0, global_rotation=True)[0] @ R[0]
    else:
        R = random_pose(skeleton, rng, global_rotation=config.global_rotation)
    return {**posed_sample(body, R, rng, config, mask), "bone_scales": scales.astype(np.float32)}


def rotated_sample(sample: dict, R: np.ndarray) -> dict:
    """The same sample with the whole posed character turned by the rotation R (3, 3) about the origin: what
    generating it with that extra root rotation gives, without skinning it again (rest fields unchanged)."""
    out = dict(sample)
    for key in ("points", "normals", "pool_points", "pool_normals", "query_points", "heads", "tails"):
        if key in sample:
            out[key] = (sample[key] @ R.T).astype(np.float32)
    M = dq_to_matrix(sample["pose_to_rest"].astype(np.float64))                # (K, 4, 4) posed -> rest
    out["pose_to_rest"] = dq_from_matrix(M @ transforms.compose(R.T)).astype(np.float32)
    return out
