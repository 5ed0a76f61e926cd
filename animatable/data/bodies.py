"""Rest-pose bodies for the synthetic engine: the CC0 MPFB2 body of `anny` over its phenotype space, turned into the
standard T-pose, and cartoon proportions by per-bone scaling (along and across each bone) that keeps bones and weights
exactly consistent."""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import cached_property

import numpy as np

from ..geometry import kinematics, transforms
from ..geometry.rotations import rotation_between
from ..geometry.skinning import linear_blend
from ..skeleton import Skeleton, load_skeleton

PHENOTYPES = ("gender", "age", "muscle", "weight", "height", "proportions")  # anny's controls, each in [0, 1]
T_POSE_BONES = ("Arm", "ForeArm", "Hand", "UpLeg", "Leg")                    # turned onto the template's directions


@dataclass(frozen=True, eq=False)
class Body:
    vertices: np.ndarray            # (V, 3) rest pose (standard T-pose), Y-up, metres
    faces: np.ndarray               # (F, 3) int
    weights: np.ndarray             # (V, K) float32, rows sum to 1
    heads: np.ndarray               # (K, 3) rest bone heads
    tails: np.ndarray               # (K, 3) rest bone tails
    skeleton: Skeleton
    info: dict                      # how it was made (phenotype, bone scales, ...)


def posed_by_bones(body: Body, local: np.ndarray) -> Body:
    """The body moved by joint-local transforms (K, 4, 4) about its rest heads (rest rotations are the identity):
    vertices by linear blend skinning, heads and tails by their bone. Used to T-pose and to stylise."""
    rest = transforms.compose(t=body.heads)
    M = kinematics.global_transforms(local, body.skeleton.parents) @ np.linalg.inv(rest)  # (K, 4, 4)
    return replace(body, vertices=linear_blend(body.vertices, body.weights.astype(np.float64), M),
                   heads=M[:, :3, 3] + np.einsum("kij,kj->ki", M[:, :3, :3], body.heads),
                   tails=M[:, :3, 3] + np.einsum("kij,kj->ki", M[:, :3, :3], body.tails))


def on_the_floor(body: Body) -> Body:
    """The body moved up or down so its lowest vertex is at y = 0."""
    lift = np.array([0.0, -body.vertices[:, 1].min(), 0.0])
    return replace(body, vertices=body.vertices + lift, heads=body.heads + lift, tails=body.tails + lift)


def rest_local(body: Body) -> np.ndarray:
    """(K, 4, 4) joint-local rest transforms: pure offsets from the parent's head."""
    return kinematics.local_transforms(transforms.compose(t=body.heads), body.skeleton.parents)


def t_posed(body: Body) -> Body:
    """The body with each arm and leg bone turned (with its subtree) onto the template T-pose direction."""
    s = body.skeleton
    wanted = {s.index(f"mixamorig:{side}{b}") for side in ("Left", "Right") for b in T_POSE_BONES}
    delta = np.tile(np.eye(3), (s.n_bones, 1, 1))                          # world rotation per bone
    for k in range(s.n_bones):
        above = delta[s.parents[k]] if s.parents[k] >= 0 else np.eye(3)
        delta[k] = above
        if k in wanted:
            now = above @ (body.tails[k] - body.heads[k])
            delta[k] = rotation_between(now, s.tails[k] - s.heads[k]) @ above
    local = rest_local(body)
    par = np.where(s.parents >= 0, s.parents, 0)
    local[:, :3, :3] = np.where((s.parents >= 0)[:, None, None], np.swapaxes(delta[par], 1, 2) @ delta, delta)
    return posed_by_bones(body, local)


def dev_set_joints(body: Body) -> Body:
    """The body with two joints moved to where rigs outside anny put them: each clavicle's head (``Shoulder``)
    level with its upper arm's, and the hips' head level with the thighs' (mean height). anny's `mixamo` rig starts
    the clavicle 3.4-4.7 % of the height above the arm, by the neck, and the hips 1.8-2.6 % above the thighs; the
    dev set's three rig families (Mesh2Motion, Quaternius, three.js's robot) start the clavicle 0-6.4 % below the
    arm (median 1.8 %) and the hips 0.3-6.8 % below the thighs in 10 of 12, and the seventh weights, trained on
    anny's, put them 6.8 % and 3.4 % too high on all ten characters (benchmarks/results/joint_bias.md). Only those
    three heads move (x and z kept); vertices, weights and tails stay."""
    s = body.skeleton
    heads = body.heads.copy()
    y = lambda name: heads[s.index(f"mixamorig:{name}"), 1]
    for side in ("Left", "Right"):
        heads[s.index(f"mixamorig:{side}Shoulder"), 1] = y(f"{side}Arm")
    heads[s.index("mixamorig:Hips"), 1] = (y("LeftUpLeg") + y("RightUpLeg")) / 2
    return replace(body, heads=heads)


def stylised(body: Body, scales: np.ndarray) -> Body:
    """Cartoon proportions: bone k and the geometry it carries grow about its head by ``scales[k, 0]`` along the
    bone and ``scales[k, 1]`` across it ((K, 2); a (K,) array scales both ways alike), so limbs can be short and
    thick or a torso wide; children move with the parent's growth. Bones and weights stay exactly consistent."""
    s = body.skeleton
    scales = np.asarray(scales, np.float64)
    scales = np.stack([scales, scales], -1) if scales.ndim == 1 else scales
    axis = body.tails - body.heads
    axis /= np.linalg.norm(axis, axis=1, keepdims=True) + 1e-12                # (K, 3) unit bone directions
    along = np.einsum("ki,kj->kij", axis, axis)                                # (K, 3, 3) projector onto the bone
    A = scales[:, 0, None, None] * along + scales[:, 1, None, None] * (np.eye(3) - along)  # (K, 3, 3)
    heads = body.heads.copy()
    for k in range(s.n_bones):
        p = s.parents[k]
        if p >= 0:
            heads[k] = heads[p] + A[p] @ (body.heads[k] - body.heads[p])
    # vertex transform of bone k: v -> heads'[k] + A[k] (v - heads[k])
    M = transforms.compose(A, heads - np.einsum("kij,kj->ki", A, body.heads))
    tails = heads + np.einsum("kij,kj->ki", A, body.tails - body.heads)
    vertices = linear_blend(body.vertices, body.weights.astype(np.float64), M)
    return replace(body, vertices=vertices, heads=heads, tails=tails, info={**body.info, "bone_scales": scales.tolist()})


BONE_GROUPS = {  # bare bone name -> group whose scale it takes (unlisted bones: 1, e.g. fingers follow their hand)
    "Head": "Head", "Neck": "Neck", "Hips": "Spine", "Spine": "Spine", "Spine1": "Spine", "Spine2": "Spine",
    "Shoulder": "Shoulder", "Arm": "Arm", "ForeArm": "Arm", "Hand": "Hand", "UpLeg": "Leg", "Leg": "Leg",
    "Foot": "Foot", "ToeBase": "Foot"}
LENGTHS = {"Head": (0.8, 3.0), "Neck": (0.6, 1.5), "Spine": (0.75, 1.4), "Shoulder": (0.7, 1.6), "Arm": (0.6, 1.5),
           "Hand": (0.6, 1.8), "Leg": (0.55, 1.4), "Foot": (0.6, 1.8)}
WIDTHS = {"Head": (0.85, 1.3), "Neck": (0.7, 2.0), "Spine": (0.8, 1.7), "Arm": (0.7, 2.2), "Leg": (0.7, 2.0)}  # x length
# chibi: a head a third to a half of the height on a short body and legs (LENGTHS alone never put the hips below
# a third of the height, the head's base below two thirds: benchmarks/results/proportions.md)
CHIBI_LENGTHS = {**LENGTHS, "Head": (2.5, 4.5), "Neck": (0.4, 1.0), "Spine": (0.55, 1.0), "Shoulder": (0.6, 1.2),
                 "Arm": (0.45, 0.9), "Leg": (0.1, 0.7), "Foot": (0.8, 1.8), "Hand": (0.8, 1.8)}
# chibi limbs are stubby: short, but as thick as a plain limb or thicker (these are not relative to the length), as
# the dev set's platformer character (hips at 13 % of its height) has them
# and the pelvis (the Hips bone alone, across) may be wide, setting the legs far apart: the dev set's platformer,
# frog and robot have their thighs' heads 13-14 % of the height from the midline, where chibi draws reached 10 % at
# the 95th percentile without it (benchmarks/results/proportions.md, "leg spread")
CHIBI_LIMB_WIDTHS = {"Arm": (0.8, 1.8), "Leg": (0.8, 1.8), "Hips": (1.0, 2.4)}
# short-legged: cartoon bodies between the two (aliens, robots, frogs, dwarves): a long torso and a plain-to-big head
# on short, thick legs, so the hips sit at a quarter to two fifths of the height with the head's base still high up
# (the plain draw never puts the hips below a third, and the chibi one keeps the head's base below two thirds)
SHORT_LEGGED_LENGTHS = {**LENGTHS, "Head": (1.0, 2.5), "Spine": (1.0, 1.6), "Arm": (0.6, 1.3), "Leg": (0.3, 0.65),
                        "Foot": (0.8, 1.8)}
SHORT_LEGGED_LIMB_WIDTHS = {"Leg": (0.8, 1.8)}
BUILDS = {"plain": (LENGTHS, {}), "chibi": (CHIBI_LENGTHS, CHIBI_LIMB_WIDTHS),
          "short-legged": (SHORT_LEGGED_LENGTHS, SHORT_LEGGED_LIMB_WIDTHS)}


def sideless_names(skeleton: Skeleton) -> np.ndarray:
    """(K,) bone names without the rig prefix and side: "mixamorig:LeftForeArm" -> "ForeArm"."""
    return np.array([n.split(":")[-1].replace("Left", "").replace("Right", "") for n in skeleton.names])


def random_bone_scales(skeleton: Skeleton, rng: np.random.Generator, strength: float = 1.0,
                       build: str = "plain") -> np.ndarray:
    """(K, 2) per-bone scales along and across each bone for a random cartoon character, symmetric left/right.
    ``build`` (BUILDS): "plain": heads up to 3x, limbs, torso, hands and feet from 0.6x to 1.6x long, limbs up to
    2.2x as thick for their length (short stout limbs, wide torsos); "chibi": heads 2.5-4.5x on short bodies with
    stubby limbs and a pelvis up to 2.4x wide; "short-legged": a long torso on short thick legs. ``strength`` 0 gives
    all ones."""
    def pick(lo, hi):
        return float(np.exp(rng.uniform(np.log(lo), np.log(hi)) * strength))

    lengths, limb_widths = BUILDS[build]
    length = {g: pick(*r) for g, r in lengths.items()}
    width = {g: length[g] * (pick(*WIDTHS[g]) if g in WIDTHS else 1.0) for g in LENGTHS}
    width.update({g: pick(*r) for g, r in limb_widths.items()})             # absolute: not thinner for being short
    out = np.ones((skeleton.n_bones, 2))
    for k, bare in enumerate(sideless_names(skeleton)):
        group = BONE_GROUPS.get(bare)
        if group is not None:
            out[k] = length[group], width[bare if bare in width else group]  # a bone of its own width (Hips)
    return out


# the joints inside a limb and along the spine moved along it: anny puts every elbow at 53 % of the shoulder-to-wrist
# reach and every knee at 55 % of the hip-to-ankle one, where the dev set's rigs have elbows at 32-61 % and knees at
# 40-54 % (benchmarks/results/proportions.md, "upper arm"); a pair's upper bone grows by r and its lower one by 1/r,
# so the reach barely changes
JOINT_SHIFTS = {("Arm", "ForeArm"): (0.62, 1.25), ("UpLeg", "Leg"): (0.72, 1.08)}
SPINE_SHIFT = (0.75, 1.33)  # each spine bone's own length factor (Hips, Spine, Spine1, Spine2), geometric mean 1


def shifted_joints(skeleton: Skeleton, scales: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(K, 2) ``scales`` with the elbows, knees and spine joints moved along their chains (`JOINT_SHIFTS`,
    `SPINE_SHIFT`), alike on both sides; the scales across the bones are kept."""
    out = scales.copy()
    bare = sideless_names(skeleton)
    for (upper, lower), (lo, hi) in JOINT_SHIFTS.items():
        r = np.exp(rng.uniform(np.log(lo), np.log(hi)))
        out[bare == upper, 0] *= r
        out[bare == lower, 0] /= r
    spine = np.isin(bare, ("Hips", "Spine", "Spine1", "Spine2"))
    f = rng.uniform(np.log(SPINE_SHIFT[0]), np.log(SPINE_SHIFT[1]), spine.sum())
    out[spine, 0] *= np.exp(f - f.mean())
    return out


# long arms with big hands: the dev set's robot spans 1.46 times its height hand to hand, its fists a fifth of its
# height long, where anny's plain draws pass 1.2 in 5 % (benchmarks/results/proportions.md, "width"); its torso
# came out 9 % of its height too low, and 0.4 % off once its hands were cut away (a development script)
LONG_ARMS = (1.15, 1.6)     # the upper arm's and forearm's length factor
BIG_HANDS = (1.4, 2.6)      # the hand's and fingers' size factor, along and across


def long_armed(skeleton: Skeleton, scales: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """(K, 2) ``scales`` with the arms grown longer (`LONG_ARMS`, along) and the hands with their fingers bigger
    (`BIG_HANDS`, both ways), alike on both sides."""
    out = scales.copy()
    arms = [skeleton.index(f"mixamorig:{side}{b}") for side in ("Left", "Right") for b in ("Arm", "ForeArm")]
    out[arms, 0] *= np.exp(rng.uniform(*np.log(LONG_ARMS)))
    out[np.concatenate(skeleton.hands)] *= np.exp(rng.uniform(*np.log(BIG_HANDS)))
    return out


class AnnyBodies:
    """The MPFB2 body from `anny` with its 52-bone `mixamo` rig, in our standard bone order and axes.

    The first construction builds anny's cache (about a minute, ~0.8 GB); later ones load in under a second.
    """

    def __init__(self, skeleton: Skeleton | None = None):
        import anny
        import torch

        self.skeleton = skeleton or load_skeleton("standard")
        with _quiet():
            self.model = anny.Anny(rig="mixamo")
        self._torch = torch
        labels = list(self.model.bone_labels)
        self.order = np.array([labels.index(n) for n in self.skeleton.names])  # ours -> anny
        idx = self.model.vertex_bone_indices.numpy()
        w = self.model.vertex_bone_weights.numpy().astype(np.float64)
        to_ours = np.argsort(self.order)                                   # anny -> ours
        W = np.zeros((len(idx), self.skeleton.n_bones))
        np.add.at(W, (np.repeat(np.arange(len(idx)), idx.shape[1]), to_ours[idx.ravel()]), w.ravel())
        self.weights = (W / W.sum(1, keepdims=True)).astype(np.float32)

    @cached_property
    def faces(self) -> np.ndarray:
        return self.model.get_triangular_faces().numpy().astype(np.int64)

    def bodies(self, phenotypes: np.ndarray) -> list[Body]:
        """T-posed bodies for phenotype rows (B, 6) in [0, 1] (order: `PHENOTYPES`)."""
        torch = self._torch
        B = len(phenotypes)
        with torch.no_grad():
            out = self.model(pose_parameters=torch.eye(4, dtype=torch.float64)[None, None].expand(B, self.model.bone_count, 4, 4).clone(),
                             phenotype_kwargs=torch.as_tensor(phenotypes, dtype=torch.float64))
        y_up = lambda a: np.stack([a[..., 0], a[..., 2], -a[..., 1]], -1)  # Blender Z-up, -Y forward -> Y-up, +Z forward
        verts = y_up(out["rest_vertices"].numpy())
        heads = y_up(out["rest_bone_heads"].numpy())[:, self.order]
        tails = y_up(out["rest_bone_tails"].numpy())[:, self.order]
        result = []
        for b in range(B):
            body = t_posed(Body(vertices=verts[b], faces=self.faces, weights=self.weights, heads=heads[b], tails=tails[b],
                                skeleton=self.skeleton, info={"phenotype": dict(zip(PHENOTYPES, map(float, phenotypes[b])))}))
            result.append(on_the_floor(dev_set_joints(body)))
        return result


class _quiet:
    """Silences anny's deprecation warnings and warp's start-up banner."""

    def __enter__(self):
        import contextlib
        import io
        import warnings

        self._stack = contextlib.ExitStack()
        self._stack.enter_context(warnings.catch_warnings())
        warnings.simplefilter("ignore")
        self._stack.enter_context(contextlib.redirect_stdout(io.StringIO()))
        return self

    def __exit__(self, *exc):
        self._stack.close()
        return False
