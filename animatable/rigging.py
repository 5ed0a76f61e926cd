"""Rigging one character: surface samples -> learned bones, pose and weights -> rest (T-pose) character whose file
opens in the input's pose -> a rigged character with a report that says where the tool is unsure.

The result stays in the input's frame (units, position, up axis); the bind pose is the standard T-pose and the
default pose is the input's, so skinned vertices equal the input's (see `geometry.unposing`).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .data.batches import unit_frame
from .geometry import kinematics, transforms
from .geometry.rotations import QUARTER_TURNS, matrix_to_quat, nearest_rotation, quat_multiply, rotation_angle
from .geometry.sampling import face_normals, sample_surface
from .geometry.unposing import pose_to_rest, rest_bones, stretched_share, tidy_bones, unposed_points
from .io import InputError, Mesh, Splats
from .predict import Prediction, Predictor
from .rigs import Rig, rig_from_bones
from .skeleton import Skeleton
from .skinning.heat import pruned

SPREAD_SCALE = 0.03     # bone confidence = exp(-spread / (SPREAD_SCALE * height))
# Thresholds on region / whole-body confidence, set on the dev set (12 humanoids, 7 animals; docs/rigging.md):
REGION_UNSURE = 0.25    # a body region below this gets "uncertain"
BODY_UNSURE = 0.4       # the whole body below this: "check the result"
NOT_BIPED = 0.15        # below this (or below NOT_BIPED_INSIDE with most joints outside the mesh): not a biped
NOT_BIPED_INSIDE = 0.3
MAX_DEPTH = 0.9         # a standing biped facing +Z is less deep (front to back) than this share of its height
TURN_MARGIN = 0.15      # a turn must lower the mean weight entropy by this much (nats) to be taken
UP_TURNS = QUARTER_TURNS[QUARTER_TURNS[:, 1, 1] < 0.5]  # (20, 3, 3) the quarter turns that move the up axis; the
                        # four about it (facing) are not searched: the weights' entropy barely tells a character
                        # facing away from one facing +Z (25 upright characters: 0.02-0.5 nats, once the wrong way)
STRETCHED = 0.15        # unposing that stretches more of the surface than this (by 1.5x) warns: on the dev set a
                        # good rig stretches <= 0.10 of it from random poses, a misplaced skeleton 0.17-0.27
MAX_EDGES = 300_000     # the stretch is measured on at most this many edges
SURE_FACING = 0.075     # toes reaching this far forward (share of the height) beyond the ankles: facing +Z, no check
FACING_MARGIN = 0.04    # the half-turned reading's toes must reach this much further forward to be taken
FLOOR = 0.002           # the floor is this low quantile of the heights, not the lowest point: one stray vertex
                        # (a badly bound prop) must not lift or sink the whole rest character


@dataclass(frozen=True)
class RigOptions:
    fingers: bool = True            # False: finger weights merge into the hands (Mixamo's 22+ bone layout)
    keep_pose: bool = False         # True: bind in the input pose instead of the T-pose
    weights: str = "learned"        # "learned" (the network) or "heat" (bone heat on the predicted skeleton)
    influences: int = 4             # joints per vertex, 4 or 8
    seed: int = 0                   # surface sampling


@dataclass(frozen=True, eq=False)
class RiggedCharacter:
    """A character with its rig: geometry at the bind pose, the rig (bind = rest, default pose = the input's pose)
    and the report (bones in the input's frame and pose, confidence, warnings, timings)."""
    character: Mesh | Splats
    rig: Rig
    report: dict = field(default_factory=dict)
    influences: int = 4

    @property
    def heads(self) -> np.ndarray:
        """(K, 3) bone heads at the bind pose."""
        return self.rig.heads

    @property
    def tails(self) -> np.ndarray:
        return self.rig.tails

    @property
    def weights(self) -> np.ndarray:
        """(V, K) blend weights, at most ``influences`` non-zero per row."""
        return self.rig.weights

    @property
    def pose(self) -> np.ndarray:
        """(K, 4, 4) joint-local transforms that pose the bind skeleton into the input's pose."""
        return self.rig.default_local()

    def posed_bones(self) -> tuple[np.ndarray, np.ndarray]:
        """Bone heads and tails (K, 3) in the input's pose (the default pose)."""
        M = self.rig.skinning_transforms(self.pose)                         # (K, 4, 4) bind -> default pose
        return transforms.apply(M, self.rig.heads[:, None])[:, 0], transforms.apply(M, self.rig.tails[:, None])[:, 0]

    def posed_heads(self) -> np.ndarray:
        """(K, 3) bone heads in the input's pose."""
        return self.posed_bones()[0]

    def posed_points(self) -> np.ndarray:
        """(V, 3) the geometry skinned into the default pose: the input's vertices."""
        return self.rig.deform(points_of(self.character), self.pose)

    def animate(self, motion, in_place: bool = False) -> "RiggedCharacter":
        """The same character carrying a motion (a `Motion`, a built-in name or a BVH path) as its clip."""
        from .motion import Motion, retarget
        from .pipeline import load_motion

        motion = motion if isinstance(motion, Motion) else load_motion(motion)
        return replace(self, rig=self.rig.with_clips([retarget(motion, self.rig, in_place=in_place)]))

    def save(self, path: str | Path, pose: str = "input") -> Path:
        """Write GLB (FBX via Blender; for splats also a rigged PLY). ``pose="rest"`` opens in the T-pose."""
        from .pipeline import write_rigged

        if pose not in ("input", "rest"):
            raise ValueError(f"pose must be 'input' or 'rest', not {pose!r}")
        return write_rigged(Path(path), self.character, self.rig if pose == "input" else replace(self.rig, pose=None),
                            self.influences)


def points_of(character: Mesh | Splats) -> np.ndarray:
    return character.positions if isinstance(character, Splats) else character.vertices


def surface_samples(character: Mesh | Splats, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) points and normals the network sees: area-uniform on a mesh with face normals; a random subset of
    splats or points with zero normals (the network is trained to do without; PCA normals have no reliable sign),
    drawn from the opaque splats and without floaters."""
    if isinstance(character, Mesh) and len(character.faces):
        normals, areas = face_normals(character.vertices, character.faces)
        points, face, _ = sample_surface(character.vertices, character.faces, n, rng, areas=areas)
        return points, normals[face]
    points = points_of(character)
    opacities = getattr(character, "opacities", None)
    if opacities is not None and (opacities >= MIN_OPACITY).sum() >= n // 4:
        points = points[opacities >= MIN_OPACITY]
    pool = points[rng.choice(len(points), min(len(points), 2 * n), replace=False)]
    pool = pool[~floaters(pool)]
    return pool[rng.choice(len(pool), n, replace=len(pool) < n)], np.zeros((n, 3))


MIN_OPACITY = 0.1       # splats fainter than this are not shown to the network (they still get weights)


def floaters(points: np.ndarray, k: int = 8) -> np.ndarray:
    """(N,) bool, points far from the figure: isolated (mean distance to k neighbours beyond the median by 8 robust
    deviations) or beyond twice the 90th-percentile distance from the median point."""
    from scipy.spatial import cKDTree

    d = cKDTree(points).query(points, k + 1)[0][:, 1:].mean(1)
    mad = np.median(np.abs(d - np.median(d))) + 1e-12
    r = np.linalg.norm(points - np.median(points, axis=0), axis=1)
    return (d > np.median(d) + 8 * mad) | (r > 2 * np.quantile(r, 0.9))


STAGES = ("sample", "network", "stand", "weights", "unpose")   # rig_character's stages, timed in the report


def rig_character(character: Mesh | Splats, predictor: Predictor, options: RigOptions = RigOptions(),
                  progress: Callable[[str], None] | None = None) -> RiggedCharacter:
    """The whole rig of one character read from a file (see `io.read_character`); ``progress`` is told the name
    of each stage (`STAGES`) as it ends."""
    timings = {}
    clock = time.perf_counter()

    def lap(name):
        nonlocal clock
        now = time.perf_counter()
        timings[name] = round(now - clock, 4)
        clock = now
        if progress is not None:
            progress(name)

    rng = np.random.default_rng(options.seed)
    given, turn, angle = character, facing_turn(character), 0.0
    if not np.array_equal(turn, np.eye(4)):
        character = turned(character, turn)
    samples, normals = surface_samples(character, predictor.n_points, rng)
    lap("sample")
    pred = predictor(samples, normals, points_of(character))
    lap("network")
    found = stood_up(character, samples, normals, pred, predictor)
    if found is not None:
        stand, character, samples, normals, pred, angle = found
        turn = stand @ turn
    around = turned_around(character, samples, normals, pred, predictor)
    if around is not None:
        half, character, samples, normals, pred = around
        turn = half @ turn
    lap("stand")
    back = transforms.rigid_inverse(turn)                                   # standing frame -> input frame
    skeleton = predictor.skeleton
    weights = pred.weights if options.weights == "learned" else _heat(character, pred, skeleton, options.influences)
    lap("weights")
    # Rest rotations come from the predicted joints alone: the network's pose-to-rest head is not yet accurate
    # enough to trust its twist (MODEL_CARD.md), so the rotation before the swing is the identity. They swing the
    # network's own joints, which hold steadier from pose to pose than joints read off the weights (the dev set's
    # rest recovery was 1.5x worse with those), while the bones sit at the read-off joints, closer to the truth.
    tidy = lambda h: tidy_bones(h, np.tile(np.eye(3), (skeleton.n_bones, 1, 1)), skeleton.parents,
                                skeleton.connected, skeleton.heads, skeleton.tails, always=t_pose_bones(skeleton))
    tails, to_rest = tidy(pred.heads)
    if pred.regressed is not None:
        to_rest = tidy(pred.regressed)[1]
    heads, spread = pred.heads, pred.spread
    if not options.fingers:
        skeleton, weights, (heads, tails, to_rest, spread) = _without_fingers(skeleton, weights, heads, tails, to_rest, spread)
    weights = pruned(weights, options.influences)
    if options.keep_pose:
        rig, rest_character = rig_from_bones(skeleton, transforms.apply(back, heads), transforms.apply(back, tails), weights), given
    else:
        rig, rest_character = _rest_rig(character, skeleton, heads, tails, to_rest, weights, back)
    lap("unpose")
    report = build_report(character, skeleton, heads, tails, spread, samples, back)
    if not options.keep_pose:
        stretch = stretched_share(points_of(given), points_of(rest_character), edges_of(given, rng))
        report["stretched"] = round(stretch, 3)
        if stretch > STRETCHED:
            report["warnings"].append(f"the T-pose stretches {100 * stretch:.0f}% of the surface by more than 1.5x: the "
                                      "skeleton is likely misplaced; check the rig (--keep-pose binds it as it stands)")
    report.update(weights=options.weights, keep_pose=options.keep_pose, turned_deg=round(angle, 1),
                  turned_around=around is not None, timings=timings)
    return RiggedCharacter(rest_character, rig, report, options.influences)


def stood_up(character, samples: np.ndarray, normals: np.ndarray, pred: Prediction, predictor: Predictor):
    """(turn (4, 4), turned character, samples, normals, prediction, angle) when a character the fine stage cannot
    read well as it stands (``pred`` warns — lying, upside down, not a biped — or is unsure overall) reads well
    turned another way up, else None.

    The blend weights are sure (low entropy) of a character standing as the network was trained and unsure of one
    lying down or upside down: of the 20 quarter turns that move the up axis, the one with the surest weights is
    tried if it beats the input as it is by TURN_MARGIN, and kept only if its reading raises no stance warning and is
    surer than the input's and than BODY_UNSURE (a quadruped turned onto its hind legs reads as a doubtful biped).
    Half the samples serve the search."""
    warnings, as_is, _ = stance_warnings(character, predictor.skeleton, pred.heads, pred.spread, samples)
    if not warnings and as_is >= BODY_UNSURE:
        return None
    entropy = predictor.entropy(samples[::2], normals[::2], np.concatenate([np.eye(3)[None], UP_TURNS]))  # (21,)
    if entropy[1:].min() > entropy[0] - TURN_MARGIN:
        return None
    R = UP_TURNS[entropy[1:].argmin()]
    M = transforms.about(R, unit_frame(samples)[0])
    up, up_samples, up_normals = turned(character, M), transforms.apply(M, samples), normals @ R.T
    up_pred = predictor(up_samples, up_normals, points_of(up))
    warnings, body, _ = stance_warnings(up, predictor.skeleton, up_pred.heads, up_pred.spread, up_samples)
    if warnings or body < max(BODY_UNSURE, as_is):
        return None
    return M, up, up_samples, up_normals, up_pred, float(rotation_angle(R))


def toe_reach(pred: Prediction, points: np.ndarray, skeleton: Skeleton) -> float:
    """How far forward (+Z) the toe bones' weights reach beyond the ankles, as a share of the height: the mean over
    both feet of the toe-weighted centroid of the points (Q, 3) (where ``pred`` has weights) less the foot's head."""
    height = float(np.ptp(points[:, 1])) or 1.0
    reach = []
    for side in ("Left", "Right"):
        toe, foot = skeleton.index(f"mixamorig:{side}ToeBase"), skeleton.index(f"mixamorig:{side}Foot")
        w = pred.weights[:, toe]
        reach.append((w @ points[:, 2] / max(float(w.sum()), 1e-9) - pred.heads[foot, 2]) / height)
    return float(np.mean(reach))


def mean_entropy(pred: Prediction) -> float:
    """Mean entropy (nats) of the blend weights over the queries: low where the network is sure of the character."""
    w = pred.weights
    return float(-(w * np.log(np.maximum(w, 1e-9))).sum(1).mean())


def turned_around(character, samples: np.ndarray, normals: np.ndarray, pred: Prediction, predictor: Predictor):
    """(half turn (4, 4), turned character, samples, normals, prediction) for a character that faces away (-Z), else
    None. A character facing away still reads confidently, as its mirror image; but the toe bones' weights follow
    the feet, which point the way the character faces: where they reach less than SURE_FACING forward and the
    reading is sure (an unsure one is wrong for other reasons, and a posed knight read unsurely was turned round
    wrongly by the other two tests), the character is read again turned half round the up axis, and kept so if its toes reach FACING_MARGIN further and
    its weights are surer (lower mean entropy: the network is surer of a character facing the way it was trained,
    by a small margin but consistently; benchmarks/results/facing.md). Skeletons without toes are left as they are."""
    s = predictor.skeleton
    if pred.weights is None or not {"mixamorig:LeftToeBase", "mixamorig:RightToeBase"} <= set(s.names):
        return None
    reach = toe_reach(pred, points_of(character), s)
    if reach >= SURE_FACING or body_confidence(pred.spread, samples, s) < BODY_UNSURE:
        return None
    R = np.diag([-1.0, 1.0, -1.0])
    M = transforms.about(R, unit_frame(samples)[0])
    back, back_samples, back_normals = turned(character, M), transforms.apply(M, samples), normals @ R.T
    back_pred = predictor(back_samples, back_normals, points_of(back))
    if toe_reach(back_pred, points_of(back), s) < reach + FACING_MARGIN or mean_entropy(back_pred) >= mean_entropy(pred):
        return None
    return M, back, back_samples, back_normals, back_pred


def facing_turn(character: Mesh | Splats) -> np.ndarray:
    """(4, 4) the turn that makes the character face +Z as the network was trained: a half turn about the up axis
    through its centre for a file whose convention is to face -Z (VRM 0.x), else the identity."""
    if character.frame.facing == "+Z":
        return np.eye(4)
    return transforms.about(np.diag([-1.0, 1.0, -1.0]), unit_frame(points_of(character))[0])


def turned(character: Mesh | Splats, M: np.ndarray) -> Mesh | Splats:
    """A copy of the character moved by the rigid transform M (4, 4): points, normals and splat orientations."""
    R = M[:3, :3]
    turn = lambda n: None if n is None else n @ R.T
    if isinstance(character, Splats):
        rotations = None if character.rotations is None else quat_multiply(matrix_to_quat(R)[None], character.rotations)
        return replace(character, positions=transforms.apply(M, character.positions), rotations=rotations,
                       normals=turn(character.normals))
    return replace(character, vertices=transforms.apply(M, character.vertices), normals=turn(character.normals))


def edges_of(character: Mesh | Splats, rng: np.random.Generator) -> np.ndarray:
    """(E, 2) vertex pairs that sample the surface's connections: a mesh's triangle edges (of up to MAX_EDGES / 3
    faces), else each of up to MAX_EDGES / 4 points with its 4 nearest neighbours."""
    if isinstance(character, Mesh) and len(character.faces):
        faces = character.faces
        if 3 * len(faces) > MAX_EDGES:
            faces = faces[rng.choice(len(faces), MAX_EDGES // 3, replace=False)]
        return np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    from scipy.spatial import cKDTree

    points = points_of(character)
    pick = rng.choice(len(points), min(len(points), MAX_EDGES // 4), replace=False)
    near = cKDTree(points).query(points[pick], 5)[1][:, 1:]                  # (P, 4) nearest others
    return np.stack([np.repeat(pick, 4), near.ravel()], 1)


def t_pose_bones(skeleton: Skeleton) -> np.ndarray:
    """(K,) bool, the bones a T-pose fixes whatever the input's stance: upper arms, forearms and hands."""
    return np.array([n.split(":")[-1] in ARM_BONES for n in skeleton.names])


ARM_BONES = {f"{side}{b}" for side in ("Left", "Right") for b in ("Arm", "ForeArm", "Hand")}


def _heat(character, pred: Prediction, skeleton: Skeleton, influences: int) -> np.ndarray:
    from .skinning.heat import HeatOptions, heat_weights

    faces = character.faces if isinstance(character, Mesh) and len(character.faces) else None
    result = heat_weights(points_of(character), faces, pred.heads, pred.tails, mirror=skeleton.mirror_index(),
                          options=HeatOptions(influences=influences))
    return result.weights


def _without_fingers(skeleton: Skeleton, weights, *per_bone):
    """The skeleton without finger bones, finger weights merged into their hands, per-bone arrays cut to match."""
    keep = ~skeleton.fingers
    remap = np.cumsum(keep) - 1
    owner = remap[skeleton.kept_ancestor(keep)]                            # (K,) column each bone's weight joins
    merged = np.zeros((len(weights), int(keep.sum())), np.float32)
    np.add.at(merged.T, owner, weights.T)
    return skeleton.without_fingers(), merged, tuple(a[keep] for a in per_bone)


def _rest_rig(character, skeleton: Skeleton, heads, tails, R, weights, back: np.ndarray) -> tuple[Rig, Mesh | Splats]:
    """T-pose rig and rest geometry from the posed bones and their pose-to-rest rotations R (K, 3, 3); the rig's
    default pose is the input's pose, moved by ``back`` (4, 4) from the frame the character was rigged in to the
    input's (it may have been stood up)."""
    rest_heads, rest_tails = rest_bones(heads, tails, R, skeleton.parents)
    points = points_of(character)
    rest, inv = unposed_points(points, weights, pose_to_rest(heads, rest_heads, R))
    lift = np.array([0.0, np.quantile(points[:, 1], FLOOR) - np.quantile(rest[:, 1], FLOOR), 0.0])  # feet stay on the floor
    rest_heads, rest_tails, rest = rest_heads + lift, rest_tails + lift, rest + lift
    M = pose_to_rest(heads, rest_heads, R)                                  # (K, 4, 4) input pose -> rest
    posed_joints = back @ transforms.rigid_inverse(M) @ transforms.compose(t=rest_heads)  # (K, 4, 4) world, input pose
    rig = rig_from_bones(skeleton, rest_heads, rest_tails, weights, pose=kinematics.local_transforms(posed_joints, skeleton.parents))
    if isinstance(character, Splats):
        rotations = character.rotations
        if rotations is not None:
            rotations = quat_multiply(matrix_to_quat(nearest_rotation(inv)), character.rotations)
        return rig, replace(character, positions=rest, rotations=rotations, normals=None, rig=None)
    normals = None
    if character.normals is not None:                                       # normals turn by the inverse transpose
        n = np.einsum("vji,vj->vi", np.linalg.inv(inv), character.normals)
        normals = n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    return rig, replace(character, vertices=rest, normals=normals, rig=None)


REGIONS = {"left arm": ("LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand"),
           "right arm": ("RightShoulder", "RightArm", "RightForeArm", "RightHand"),
           "left leg": ("LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"),
           "right leg": ("RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"),
           "spine and head": ("Hips", "Spine", "Spine1", "Spine2", "Neck", "Head")}


def build_report(character, skeleton: Skeleton, heads, tails, spread, samples, back: np.ndarray = np.eye(4)) -> dict:
    """Bones in the input file's axes, per-bone confidence and the warnings a user should read; ``back`` (4, 4)
    takes the frame the character was rigged in to the input's."""
    confidence = bone_confidence(spread, samples)
    to_file = character.frame.to_file @ back
    h, t = transforms.apply(to_file, heads), transforms.apply(to_file, tails)
    bones = [{"name": n, "parent": skeleton.names[p] if p >= 0 else None, "head": h[k].round(5).tolist(),
              "tail": t[k].round(5).tolist(), "confidence": round(float(confidence[k]), 3)}
             for k, (n, p) in enumerate(zip(skeleton.names, skeleton.parents))]
    regions = region_confidence(confidence, skeleton)
    warnings, body, biped = stance_warnings(character, skeleton, heads, spread, samples)
    if biped:
        if body < BODY_UNSURE:
            warnings.append(f"the rig is uncertain overall (confidence {body:.2f}); check it before use")
        warnings += [f"{r} uncertain (confidence {c:.2f})" for r, c in regions.items() if c < REGION_UNSURE]
    return {"input": character.frame.path, "kind": "splats" if isinstance(character, Splats) else "mesh",
            "vertices": int(len(points_of(character))), "unit": character.frame.unit, "up_axis": character.frame.up,
            "facing": character.frame.facing,
            "skeleton": skeleton.name, "confidence": round(body, 3), "bones": bones, "regions": {r: round(c, 3) for r, c in regions.items()},
            "warnings": warnings}


def stance_warnings(character, skeleton: Skeleton, heads: np.ndarray, spread: np.ndarray,
                    samples: np.ndarray) -> tuple[list[str], float, bool]:
    """(warnings that the input is not one humanoid standing up and facing +Z, the whole body's confidence, whether
    it reads as a biped at all) for predicted heads (K, 3) with the mirror passes' spread (K,)."""
    body = body_confidence(spread, samples, skeleton)
    warnings = shape_warnings(samples, heads, [n.split(":")[-1] for n in skeleton.names])
    extent = np.ptp(samples, axis=0)
    biped = not (extent[2] > MAX_DEPTH * extent[1] or body < NOT_BIPED
                 or (body < NOT_BIPED_INSIDE and inside_share(character, heads, skeleton) < 0.3))
    if not biped:
        warnings.append(f"input does not look like a humanoid biped standing up and facing +Z (confidence {body:.2f}, "
                        f"depth {extent[2] / max(extent[1], 1e-12):.2f} of its height); the rig is likely wrong")
    return warnings, body, biped


def bone_confidence(spread: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """(K,) per-bone confidence from the mirror passes' disagreement, relative to the samples' height."""
    return np.exp(-spread / (SPREAD_SCALE * (float(np.ptp(samples[:, 1])) or 1.0)))


def region_confidence(confidence: np.ndarray, skeleton: Skeleton) -> dict[str, float]:
    """Mean confidence of each body region (`REGIONS`) and of each hand's fingers."""
    short = [n.split(":")[-1] for n in skeleton.names]
    regions = {r: float(np.mean([confidence[short.index(b)] for b in members if b in short])) for r, members in REGIONS.items()}
    for side in ("Left", "Right"):
        fingers = [k for k, n in enumerate(short) if skeleton.fingers[k] and n.startswith(side)]
        if fingers:
            regions[f"{side.lower()} fingers"] = float(confidence[fingers].mean())
    return regions


def whole_body(regions: dict[str, float]) -> float:
    """The whole body's confidence: the mean of the non-finger regions'."""
    return float(np.mean([c for r, c in regions.items() if "fingers" not in r]))


def body_confidence(spread: np.ndarray, samples: np.ndarray, skeleton: Skeleton) -> float:
    """The whole body's confidence from the mirror passes' disagreement (K,)."""
    return whole_body(region_confidence(bone_confidence(spread, samples), skeleton))


def inside_share(character, heads: np.ndarray, skeleton: Skeleton) -> float:
    """Share of the body (non-finger) joints inside a mesh by ray parity; 1 for splats and point clouds."""
    if not isinstance(character, Mesh) or not len(character.faces):
        return 1.0
    from .geometry.inside import inside_mesh

    return float(inside_mesh(character.vertices, character.faces, heads[~skeleton.fingers]).mean())


def shape_warnings(samples: np.ndarray, heads: np.ndarray, short: list[str]) -> list[str]:
    """Warnings about the input as a whole: not upright, upside down, several figures, not a biped."""
    out = []
    extent = np.ptp(samples, axis=0)
    if extent[1] < 0.5 * max(extent[0], extent[2]):
        out.append("input is not upright: expected a standing character, Y (or the file's up axis) up; it may be lying down or not a biped")
    y = {n: heads[short.index(n), 1] for n in ("Head", "Hips", "LeftFoot", "RightFoot") if n in short}
    if len(y) == 4 and not (y["Head"] > y["Hips"] > max(y["LeftFoot"], y["RightFoot"])):
        out.append("input does not look like an upright biped (head, hips and feet are not stacked); it may be upside down")
    n_figures = figures(samples)
    if n_figures > 1:
        out.append(f"input looks like {n_figures} separate figures; rig one character per file")
    return out


def figures(samples: np.ndarray, cells: int = 24, share: float = 0.15) -> int:
    """How many separate large clusters the surface samples form (voxel components holding >= ``share`` each)."""
    from scipy import ndimage

    lo, size = samples.min(0), max(float(np.ptp(samples, axis=0).max()), 1e-12)
    idx = np.minimum(((samples - lo) / size * cells).astype(int), cells - 1)
    grid = np.zeros((cells,) * 3, bool)
    grid[tuple(idx.T)] = True
    grid = ndimage.binary_dilation(grid)                                    # bridge one empty cell
    labels, _ = ndimage.label(grid, structure=np.ones((3, 3, 3)))
    counts = np.bincount(labels[tuple(idx.T)])[1:]
    return int((counts >= share * len(samples)).sum())
