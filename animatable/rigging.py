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
from threadpoolctl import threadpool_limits

from .geometry import kinematics, transforms
from .geometry.clusters import kept_faces
from .geometry.rotations import matrix_to_quat, nearest_rotation, quat_multiply, rotation_angle
from .geometry.pedestal import pedestal, point_pedestal
from .geometry.sampling import face_normals, sample_surface
from .geometry.skinning import linear_blend
from .geometry.unposing import agreeing_weights, pose_to_rest, rest_bones, stretched_share, surface_edges, tidy_bones, unposed_points
from .data.poses import arms_below, arms_off_level, lowered_arms
from .confidence import BODY_UNSURE, REGION_UNSURE, bone_confidence, region_confidence, stance_warnings
from .io import Mesh, Splats
from .orientation import Reading, facing_turn, levelled, settled, turned, with_up
from .joints_inside import joints_inside
from .predict import Prediction, Predictor, on_spine_line
from .rigs import Rig, rig_from_bones
from .skeleton import Skeleton
from .skinning import WEIGHT_SOURCES, blended
from .skinning.heat import pruned

STRETCHED = 0.10        # unposing that stretches more of the surface than this (by 1.5x) warns: on the dev set a
                        # good rig stretches <= 0.06 of it (ninth, eighth and seventh weights; fifth: <= 0.10) from
                        # rest inputs and random poses, the platformer's misplaced skeleton 0.05 at rest and 0.20
                        # posed (seventh: 0.12, 0.22; the posed frog's 0.18); since the forty-ninth session's
                        # network rotations <= 0.001 at rest, <= 0.04 posed, 0.101 the worst of 48 random poses (the
                        # mech) (benchmarks/results/stretch.md, stretch_4.md)
# A rig the stretch check doubts is read again with the samples shrunk by each of these (the weights' own frame is 1.1,
# trained on 1.0-1.2) and the surest reading kept: on the dev set's inputs rigged as `animatable eval` rigs them
# (rest and posed, three seeds) 4 of 72 were doubted, their body joints 8.97 -> 6.42 % of height (3 better, none
# worse); of 300 held-out synthetic ones 28 were, 11.59 -> 11.32 % (13 better, 10 worse); keeping the least stretched
# instead: 7.18 and 11.64; since the network's own rotations unpose (forty-ninth session) 2 of 72 and 3 of 300 are
# doubted, the dev set's mean 3.932 -> 3.962 % as kept (docs/rigging.md step 8, benchmarks/results/reframe.md)
REFRAMES = (1.0, 1.2, 1.3)
MAX_EDGES = 300_000     # the stretch is measured on at most this many edges
FACING_DOUBT = ("facing uncertain: its toes, feet and blend weights disagree on which way it faces; if the rig's left and "
                "right look swapped, turn the input to face +Z and rig it again")
AGREE = 0.12            # a vertex keeps only bones that unpose it within this share of the height of one another
                        # (`agreeing_weights`): the dev set posed by 4 random poses each (benchmarks/stretch.py
                        # --poses 4) stretched 0.024 of the surface without it, 0.018 with it (worst pose 0.057 ->
                        # 0.037); with the earlier swung rotations 0.044 -> 0.037, at 0.2 0.039; 0.06 also changed
                        # rest inputs' weights (the eval's weight error 0.260 -> 0.262)
UNDO_ROUNDS = 2         # the T-pose is read again this many times and the turn of the trunk and head the network
UNDONE_BONES = {"Hips", "Spine", "Spine1", "Spine2", "Neck", "Head"}   # still sees there undone, where under
UNDO_LIMIT = 15.0       # this many degrees (`_undone`). The dev set's posed inputs (the eval's, and 4 random poses
                        # each, benchmarks/stretch.py --poses 4) came back 5.87 -> 5.68 % and 6.82 -> 6.72 % of
                        # height from the rest input's T-pose (before the fingers turned with the hand's swing,
                        # `tidy_bones`: now 5.73 and 6.71); undoing every bone's, or the legs' too, 7.03 and 7.00
                        # (the feet, fingers and segmented robots read 20-70 degrees off at times), one round 6.75
                        # (development runs, docs/rigging.md step 7; 2 CPU cores, no GPU)
UNDO_DONE = 1.0         # degrees: a T-pose whose trunk and head read closer than this to rest is left as it is (the
                        # bundled sample's read 0.2 off: one pass, not two)
UNDO_FROM = 4.0         # degrees: a trunk or head bone turned this far marks a posed input; the dev set's rest and
                        # A-pose inputs (the eval's) read at most 2.8, its posed ones at least 4.7, the bundled
                        # sample 4.3 (its neck)
SWING_TOLERANCE = (10.0, 30.0)  # degrees off the template a bone starts and ends swinging onto it (SWINGS_ONLY)
FLOOR = 0.002           # the floor is this low quantile of the heights, not the lowest point: one stray vertex
                        # (a badly bound prop) must not lift or sink the whole rest character


@dataclass(frozen=True)
class RigOptions:
    fingers: bool = True            # False: finger weights merge into the hands (Mixamo's 22+ bone layout)
    keep_pose: bool = False         # True: bind in the input pose instead of the T-pose
    weights: str = "learned"        # "learned" (the network), "heat" (bone heat on the predicted skeleton) or "blend"
                                    # (their mean: closer than either on the dev set, at heat's cost; WEIGHT_SOURCES)
    influences: int = 4             # joints per vertex, 4 or 8
    seed: int = 0                   # surface sampling
    upright: bool = False           # the file stands upright (`rig --upright`): no search for which way is up, only
                                    # the facing check (the search can tip a character it reads unsurely, 2 of 48 of
                                    # the dev set's posed inputs: benchmarks/posed_orientation.py)
    up: str | None = None           # the file's up axis, "Y" or "Z" (`rig --up`), over the reader's; stands it upright

    def __post_init__(self):
        if self.weights not in WEIGHT_SOURCES:
            raise ValueError(f"weights must be one of {WEIGHT_SOURCES}, not {self.weights!r}")
        if self.up not in (None, "Y", "Z"):
            raise ValueError(f"up must be 'Y' or 'Z', not {self.up!r}")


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
        return self.rig.deform(self.character.points, self.pose)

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


def surface_samples(character: Mesh | Splats, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) points and normals the network sees: area-uniform on a mesh with face normals; a random subset of
    splats or points with zero normals (the network is trained to do without; PCA normals have no reliable sign),
    drawn from the opaque splats and without floaters (`surface_anchors`)."""
    return anchored_samples(character.points, *surface_anchors(character, n, rng))


def surface_anchors(character: Mesh | Splats, n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Where ``n`` surface samples lie on the character: (n, c) point indices and (n, c) barycentric weights — the
    corners of area-uniformly drawn triangles on a mesh (c = 3), else (c = 1) splats or points drawn from the opaque
    ones, without floaters. The same anchors sample the character moved (`anchored_samples`)."""
    if isinstance(character, Mesh) and len(character.faces):
        _, face, bary = sample_surface(character.vertices, character.faces, n, rng)
        return character.faces[face], bary
    points, kept = character.points, np.arange(len(character.points))
    opacities = getattr(character, "opacities", None)
    if opacities is not None and (opacities >= MIN_OPACITY).sum() >= n // 4:
        kept = np.flatnonzero(opacities >= MIN_OPACITY)
    pool = kept[rng.choice(len(kept), min(len(kept), 2 * n), replace=False)]
    pool = pool[~floaters(points[pool])]
    return pool[rng.choice(len(pool), n, replace=len(pool) < n)][:, None], np.ones((n, 1))


def anchored_samples(points: np.ndarray, corners: np.ndarray, bary: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(n, 3) samples at anchors (`surface_anchors`: corner indices into ``points`` (V, 3) and barycentric weights,
    each (n, c)) and their normals: the triangle's where c = 3, else zeros."""
    corner = points[corners]                                                # (n, c, 3)
    samples = np.einsum("nc,ncd->nd", bary, corner)
    if corners.shape[1] < 3:
        return samples, np.zeros_like(samples)
    normals, _ = face_normals(corner.reshape(-1, 3), np.arange(3 * len(corner)).reshape(-1, 3))
    return samples, normals


def reading_samples(character: Mesh | Splats, predictor: Predictor, rng: np.random.Generator):
    """The surface samples (N, 3), normals (N, 3) and hand samples' pool (`Predictor.n_pool`; None without) that
    ``predictor`` reads of the character (`surface_samples`), and where the samples lie on it (`surface_anchors`).
    The pool comes from a generator of its own, so the samples are the same with it or without."""
    anchors = surface_anchors(character, predictor.n_points, rng)
    pool = surface_samples(character, predictor.n_pool, rng.spawn(1)[0]) if predictor.n_pool else None
    return *anchored_samples(character.points, *anchors), pool, anchors


MIN_OPACITY = 0.1       # splats fainter than this are not shown to the network (they still get weights)


def floaters(points: np.ndarray, k: int = 8) -> np.ndarray:
    """(N,) bool, points far from the figure: isolated (mean distance to k neighbours beyond the median by 8 robust
    deviations) or beyond twice the 90th-percentile distance from the median point."""
    from scipy.spatial import cKDTree

    d = cKDTree(points).query(points, k + 1)[0][:, 1:].mean(1)
    mad = np.median(np.abs(d - np.median(d))) + 1e-12
    r = np.linalg.norm(points - np.median(points, axis=0), axis=1)
    return (d > np.median(d) + 8 * mad) | (r > 2 * np.quantile(r, 0.9))


STAGES = ("sample", "network", "stand", "weights", "unpose")   # the stages of rigging, timed in the report
REFRAME = "reframe"     # told as it starts, after "unpose", where a doubted rig is read again (`surest_rig`)


class Clock:
    """Times the stages of rigging (`STAGES`) and tells ``progress`` the name of each as it ends."""

    def __init__(self, progress: Callable[[str], None] | None = None):
        self.timings, self.progress, self.last = {}, progress, time.perf_counter()

    def lap(self, name: str) -> None:
        now = time.perf_counter()
        self.timings[name] = round(now - self.last, 4)
        self.last = now
        if self.progress is not None:
            self.progress(name)


# numpy's BLAS runs on one thread while rigging: its threads spin for ~0.1 s after a call, taking the cores from the
# network's next pass (the facing check's quick look took 0.17 s instead of 0.05 after the 10k-vertex sample's pass)
one_blas_thread = threadpool_limits.wrap(limits=1, user_api="blas")


@one_blas_thread
def rig_character(character: Mesh | Splats, predictor: Predictor, options: RigOptions = RigOptions(),
                  progress: Callable[[str], None] | None = None) -> RiggedCharacter:
    """The whole rig of one character read from a file (see `io.read_character`); ``progress`` is told the name
    of each stage (`STAGES`) as it ends."""
    clock = Clock(progress)
    if options.up is not None:
        character = with_up(character, options.up)
    return surest_rig(character, predictor, options, clock)[1]


def surest_rig(character: Mesh | Splats, predictor: Predictor, options: RigOptions = RigOptions(),
               clock: Clock | None = None) -> tuple[Reading, RiggedCharacter]:
    """The reading of a character and its rig; where the T-pose tears the surface, the surest of `reframed_rigs`
    (the rig the mirror passes agree on best: its confidence). A base it stands on is left out of the reading and
    bound to a joint of its own (`standing_alone`, `on_base`; the report's ``pedestal``: how many of its points),
    and says the character stands upright as the file has it (`RigOptions.upright`: only its facing is checked)."""
    clock = clock or Clock()
    alone, base = standing_alone(character)
    if base.any():                          # a figure standing on a base stands upright: no search for which way is up
        options = replace(options, upright=True)
    rigs = reframed_rigs(alone, predictor, options, clock)
    reading, result, frame = max(rigs, key=lambda t: t[1].report["confidence"])
    result = on_base(result, character, base, reading.turn)
    result.report.update(reframed=None if frame == predictor.frame else frame, timings=clock.timings,
                         pedestal=int(base.sum()))
    return reading, result


def standing_alone(character: Mesh | Splats) -> tuple[Mesh | Splats, np.ndarray]:
    """The character without the base it stands on (itself where it has none; the reading is of this) and (V,)
    bool, the base's points (`base_of`): `on_base` puts the base back into a rig of the first."""
    base = base_of(character)
    return (without(character, base) if base.any() else character), base


def base_of(character: Mesh | Splats) -> np.ndarray:
    """(V,) bool, the points of the base the character stands on (`geometry.pedestal`; none: all False)."""
    if isinstance(character, Mesh) and len(character.faces):
        return pedestal(character.vertices, character.faces)
    return point_pedestal(character.points)


def without(character: Mesh | Splats, drop: np.ndarray) -> Mesh | Splats:
    """The character less the points ``drop`` (V,) bool (a mesh as one part, less every face that touches them): the
    network's view of a character without its base; the rig puts the base back (`on_base`)."""
    if isinstance(character, Splats):
        return character.subset(~drop)
    normals = None if character.normals is None else character.normals[~drop]
    return Mesh.one_part(character.vertices[~drop], kept_faces(character.faces, ~drop), character.frame, normals=normals)


BASE_JOINT = "base"     # the joint a base the character stands on is bound to: a root of its own, no motion moves it


def on_base(result: RiggedCharacter, character: Mesh | Splats, base: np.ndarray, turn: np.ndarray) -> RiggedCharacter:
    """The rig of ``character`` from ``result``, the rig of it `without` its ``base`` (V,) bool (``result`` itself
    where there is none), read turned by ``turn`` (4, 4; `Reading.turn`): the base's points bound wholly to one more
    joint, BASE_JOINT, a root beside the hips' tree that stays where the base stands in every pose and motion."""
    if not base.any():
        return result
    rig, rest = result.rig, result.character
    to_bind = turn if rig.pose is not None else np.eye(4)                   # input frame -> the bind pose's frame
    points = np.empty_like(character.points)
    points[~base], points[base] = rest.points, transforms.apply(to_bind, character.points[base])
    height = float(np.ptp(points[:, 1]))
    head = np.r_[points[base][:, 0].mean(), rig.heads[:, 1].min(), points[base][:, 2].mean()]  # at the feet's floor:
    bind = transforms.compose(t=head)                                       # motions are scaled by the lowest joint
    weights = np.zeros((len(base), rig.n_joints + 1), rig.weights.dtype)
    weights[~base, :-1], weights[base, -1] = rig.weights, 1.0
    pose = None if rig.pose is None else np.concatenate([rig.pose, [transforms.rigid_inverse(to_bind) @ bind]])
    rig = replace(rig, names=rig.names + (BASE_JOINT,), parents=np.r_[rig.parents, -1],
                  bind=np.concatenate([rig.bind, [bind]]), tails=np.concatenate([rig.tails, [head + [0, 0.1 * height, 0]]]),
                  weights=weights, pose=pose, end_names=rig.end_names + ("",) if rig.end_names else ())
    R = to_bind[:3, :3]
    if isinstance(character, Splats):
        rotations = character.rotations
        if rotations is not None:
            rotations = rotations.copy()
            rotations[~base], rotations[base] = rest.rotations, quat_multiply(matrix_to_quat(R), rotations[base])
        full = replace(character, positions=points, rotations=rotations, normals=None, rig=None)
    else:
        normals = None
        if character.normals is not None and rest.normals is not None:
            normals = np.empty_like(character.normals)
            normals[~base], normals[base] = rest.normals, character.normals[base] @ R.T
        full = replace(character, vertices=points, normals=normals, rig=None)
    return replace(result, character=full, rig=rig, report={**result.report, "vertices": int(len(base))})


def reframed_rigs(character: Mesh | Splats, predictor: Predictor, options: RigOptions = RigOptions(),
                  clock: Clock | None = None) -> list[tuple[Reading, RiggedCharacter, float]]:
    """(reading, rig, frame) of the character as read; where the T-pose tears the surface (the stretch check: the
    skeleton is likely misplaced), also read again with its samples shrunk by each of `REFRAMES` instead of the
    weights' own frame (``clock`` times the first reading's stages and those readings together, REFRAME)."""
    clock = clock or Clock()
    reading = character_reading(character, predictor, options, clock)
    rigs = [(reading, rig_reading(character, reading, predictor, options, clock), predictor.frame)]
    if rigs[0][1].report.get("stretched", 0.0) <= STRETCHED:
        return rigs
    if clock.progress is not None:
        clock.progress(REFRAME)
    start = time.perf_counter()
    for frame in REFRAMES:
        other = predictor.at_frame(frame)
        again = character_reading(character, other, options)
        rigs.append((again, rig_reading(character, again, other, options), frame))
    clock.timings[REFRAME] = round(time.perf_counter() - start, 4)
    return rigs


@one_blas_thread
def character_reading(character: Mesh | Splats, predictor: Predictor, options: RigOptions = RigOptions(),
                      clock: Clock | None = None) -> Reading:
    """The network's reading of a character, turned to face +Z and stood up where it came otherwise, its pelvis and
    fingers inside the mesh, read again with its arms raised where they hang in a stance (`raised_reading`), its
    spine on the line from the hips to the neck (`predict.on_spine_line`) (stages sample, network, stand). One
    reading serves every weight source (`rig_reading`)."""
    clock = clock or Clock()
    rng = np.random.default_rng(options.seed)
    turn = facing_turn(character)
    if not np.array_equal(turn, np.eye(4)):
        character = turned(character, turn)
    samples, normals, pool, anchors = reading_samples(character, predictor, rng)
    clock.lap("sample")
    reading = Reading(character, samples, normals, predictor(samples, normals, character.points, pool=pool), turn=turn,
                      pool=pool, anchors=anchors)
    clock.lap("network")
    reading = settled(reading, predictor, search=not (options.upright or options.up))
    reading = with_joints_inside(arms_down_reading(levelled(reading, predictor) or reading, predictor), predictor)
    reading = raised_reading(reading, predictor, options.seed)
    reading = replace(reading, pred=replace(reading.pred, heads=on_spine_line(reading.pred.heads, predictor.skeleton)))
    clock.lap("stand")
    return reading


ARMS_DOWN_FROM = 15.0   # degrees below horizontal: where the arms-down network's quick look (`Predictor.quick_heads`)
                        # puts the upper arms this low or lower, it reads the character; its quick look reads T-posed
                        # dev characters at -5 to 3°, arms hung 45° at 26-45° (MODEL_CARD.md, the gate)


def arms_down_reading(reading: Reading, predictor: Predictor) -> Reading:
    """The reading, or the arms-down network's reading of the same samples (`Predictor.arms_down`) where that
    network's quick look puts the upper arms ARMS_DOWN_FROM or more below horizontal (the mean of
    `data.poses.arms_below`) or the first reading reads either arm uncertain (REGION_UNSURE). The arms-down network
    is the judge because the fine stage reads some arms hung 45° as level (the dev set's robot: -3° and -9°) and arms
    hung 75° anywhere from -6° to 65°."""
    if predictor.arms_down is None:
        return reading
    pred, skeleton, down = reading.pred, predictor.skeleton, predictor.arms_down
    regions = region_confidence(bone_confidence(pred.spread, reading.samples), skeleton)
    unsure = min(regions["left arm"], regions["right arm"]) < REGION_UNSURE
    if not unsure and arms_below(skeleton, down.quick_heads(reading.samples, reading.normals)).mean() < ARMS_DOWN_FROM:
        return reading
    return replace(reading, pred=down(reading.samples, reading.normals, reading.character.points, pool=reading.pool),
                   arms_down=True)


RAISED_FROM, RAISED_UP_TO = 20.0, 55.0   # degrees below horizontal: a reading whose upper arms hang this far (their
RAISED_SIDES = 20.0                     # mean; each side within RAISED_SIDES of the other: a stance, not a pose) is
                                        # read again with them raised (`raised_reading`); lower, the fine stage reads
                                        # them well as they are; steeper, raising tears the armpits (MODEL_CARD.md)
RAISED_LEVEL = 15.0                     # the raised reading is kept only where it reads both upper arms within this
                                        # of the T-pose's horizontal: where not, the first reading had them wrong


def raised_reading(reading: Reading, predictor: Predictor, seed: int = 0) -> Reading:
    """The reading of a character standing with its arms hung in a stance (an A-pose), read again by the fine stage
    with its upper arms raised to horizontal by this reading's own joints and weights (`raised_arms`), and the
    joints carried back by their bones' raise; the weights are the second reading's (each vertex's own). The fine
    stage reads T-posed characters best: it reads the dev set's A-poses raised better than either network reads them
    as they hang. Else, and where the second reading does not find the arms level (RAISED_LEVEL: the first had them
    wrong), the reading as it is."""
    pred, skeleton = reading.pred, predictor.skeleton
    below = arms_below(skeleton, pred.heads)
    if pred.weights is None or not RAISED_FROM <= below.mean() <= RAISED_UP_TO or abs(below[0] - below[1]) > RAISED_SIDES:
        return reading
    M = raised_arms(skeleton, pred.heads)                                   # (K, 4, 4) as read -> raised
    character = reading.character
    raised = with_points(character, linear_blend(character.points, pred.weights.astype(np.float64), M))
    samples, normals, pool, _ = reading_samples(raised, predictor, np.random.default_rng(seed))
    again = with_joints_inside(Reading(raised, samples, normals, predictor(samples, normals, raised.points, pool=pool),
                                       pool=pool), predictor)
    if arms_off_level(skeleton, again.pred.heads) > RAISED_LEVEL:
        return reading
    back = np.linalg.inv(M)                                                 # raised -> as read, per bone
    carried = lambda x: None if x is None else transforms.apply(back, x[:, None])[:, 0]
    p = again.pred
    return replace(reading, pred=replace(p, heads=carried(p.heads), tails=carried(p.tails), regressed=carried(p.regressed)),
                   raised=True)


def raised_arms(skeleton: Skeleton, heads: np.ndarray) -> np.ndarray:
    """(K, 4, 4) per-bone transforms that raise the upper arms of a body with joints ``heads`` (K, 3) to horizontal
    in the frontal plane (`data.poses.lowered_arms` to 0°), each arm's subtree with it; the identity elsewhere."""
    return kinematics.turned_about_heads(heads, skeleton.parents, lowered_arms(skeleton, heads, (0.0, 0.0)))


def with_points(character: Mesh | Splats, points: np.ndarray) -> Mesh | Splats:
    """The character with its points moved to ``points`` (V, 3), normals dropped (they no longer hold)."""
    if isinstance(character, Splats):
        return replace(character, positions=points, normals=None)
    return replace(character, vertices=points, normals=None)


def with_joints_inside(reading: Reading, predictor: Predictor) -> Reading:
    """The reading with its pelvis and finger joints put back inside the mesh where the network read them outside it
    (`joints_inside`); splats and point clouds have no inside, so stay as read."""
    character = reading.character
    if not isinstance(character, Mesh) or not len(character.faces):
        return reading
    heads = joints_inside(reading.pred.heads, predictor.skeleton, character.vertices, character.faces)
    return replace(reading, pred=replace(reading.pred, heads=heads))


@one_blas_thread
def rig_reading(given: Mesh | Splats, reading: Reading, predictor: Predictor, options: RigOptions = RigOptions(),
                clock: Clock | None = None) -> RiggedCharacter:
    """The rig of ``given`` from its reading (`character_reading`, with the same predictor): weights by
    ``options.weights``, then the T-pose character (stages weights, unpose)."""
    clock = clock or Clock()
    rng = np.random.default_rng([options.seed, 1])
    character, samples, pred = reading.character, reading.samples, reading.pred
    back = transforms.rigid_inverse(reading.turn)                                   # standing frame -> input frame
    skeleton = predictor.skeleton
    weights = pred.weights
    if options.weights != "learned":
        heat = _heat(character, pred, skeleton, options.influences)
        weights = heat if options.weights == "heat" else blended(weights, heat)
    clock.lap("weights")
    # Rest rotations: the network's pose-to-rest head undoes the pose; the arms then swing onto the T-pose
    # (`tidy_bones`). Swinging every bone onto the template instead (the rotation before the swing the identity,
    # bones more than 10-30 degrees off swung) left heads and hands turned as posed and straightened a rest input's
    # own stance: the dev set posed by 4 random poses each came back 7.90 % of height from its rest input's T-pose,
    # now 6.82, stretching 0.037 of the surface, now 0.018 (benchmarks/results/stretch_4.md). The swings are measured
    # on the network's own joints, which hold steadier from pose to pose than joints read off the weights, while the
    # bones sit at the read-off joints, closer to the truth. A posed input's T-pose is then read again for the turn
    # of the trunk and head the network still sees in it (`_undone`): 6.82 -> 6.72 % there.
    # Where the network's pose head is not trusted (`predict.SWINGS_ONLY`) the rotation before the swing is the
    # identity and every bone swings, by a share rising from 0 at 10 degrees off the template to 1 at 30.
    turns, tolerance = ((pred.to_rest, None) if predictor.undoes_pose else
                        (np.tile(np.eye(3), (skeleton.n_bones, 1, 1)), SWING_TOLERANCE))
    tails, to_rest = _tidied(pred, turns, skeleton, tolerance)
    if predictor.undoes_pose and not options.keep_pose and UNDO_ROUNDS:
        anchors = reading.anchors or surface_anchors(character, predictor.n_points, np.random.default_rng(options.seed))
        tails, to_rest = _undone(character, anchors, pred, tails, to_rest, weights, predictor, options.influences)
    heads, spread = pred.heads, pred.spread
    if not options.fingers:
        skeleton, weights, (heads, tails, to_rest, spread) = _without_fingers(skeleton, weights, heads, tails, to_rest, spread)
    weights = pruned(weights, options.influences)
    if options.keep_pose:
        rig, rest_character = rig_from_bones(skeleton, transforms.apply(back, heads), transforms.apply(back, tails), weights), given
    else:
        rig, rest_character = _rest_rig(character, skeleton, heads, tails, to_rest, weights, back, options.influences)
    clock.lap("unpose")
    report = build_report(character, skeleton, heads, tails, spread, samples, back)
    if not options.keep_pose:
        stretch = stretched_share(given.points, rest_character.points,
                                  surface_edges(given.points, given.faces if isinstance(given, Mesh) else None, rng, MAX_EDGES))
        report["stretched"] = round(stretch, 3)
        if stretch > STRETCHED:
            report["warnings"].append(f"the T-pose stretches {100 * stretch:.0f}% of the surface by more than 1.5x: the "
                                      "skeleton is likely misplaced; check the rig (--keep-pose binds it as it stands)")
    if reading.facing_doubt:
        report["warnings"].append(FACING_DOUBT)
    report.update(weights=options.weights, keep_pose=options.keep_pose, turned_deg=round(reading.angle, 1),
                  levelled_deg=round(reading.level, 1), arms_down=reading.arms_down, arms_raised=reading.raised,
                  turned_sideways=reading.sideways, turned_around=reading.around, timings=clock.timings,
                  facing_odds=None if reading.facing_odds is None else round(float(reading.facing_odds), 2),
                  facing_cues_split=reading.cues_split)
    return RiggedCharacter(rest_character, rig, report, options.influences)


def _tidied(pred: Prediction, turns: np.ndarray, skeleton: Skeleton, tolerance) -> tuple[np.ndarray, np.ndarray]:
    """Posed tails (K, 3) and pose-to-rest rotations (K, 3, 3) from the network's ``turns`` (K, 3, 3) (`tidy_bones`):
    the swings measured on the network's own joints where the heads were read off the weights."""
    tidy = lambda h: tidy_bones(h, turns, skeleton.parents, skeleton.connected, skeleton.heads, skeleton.tails,
                                swung=t_pose_bones(skeleton), tolerance=tolerance)
    tails, R = tidy(pred.heads)
    return tails, (R if pred.regressed is None else tidy(pred.regressed)[1])


def _undone(character, anchors: tuple[np.ndarray, np.ndarray], pred: Prediction, tails, R, weights,
            predictor: Predictor, influences: int) -> tuple[np.ndarray, np.ndarray]:
    """Tails and pose-to-rest rotations R (K, 3, 3) made to undo the pose more fully: the surface samples at
    ``anchors`` (`surface_anchors`) unposed by R are read again (`Predictor.quick_turns`), and the turn of the trunk
    and head the network still sees there (UNDONE_BONES, where under UNDO_LIMIT) is undone too, UNDO_ROUNDS times or
    until none of them reads UNDO_DONE off — where the input is posed: R turns one of those bones by UNDO_FROM or
    more. Only the samples' corners are unposed; ``weights`` (V, K) are pruned to ``influences`` there."""
    skeleton = predictor.skeleton
    undone = np.array([n in UNDONE_BONES for n in skeleton.bare_names])
    if not undone.any() or rotation_angle(R[undone]).max() < UNDO_FROM:
        return tails, R
    corners, bary = anchors
    used, at = np.unique(corners, return_inverse=True)                      # (U,) the points the samples need
    points, height = character.points[used], np.ptp(character.points[:, 1])
    weights = pruned(weights[used], influences)
    for _ in range(UNDO_ROUNDS):
        rest = _unposed(points, skeleton, pred.heads, tails, R, weights, influences, height)[3]
        residual = predictor.quick_turns(*anchored_samples(rest, at.reshape(corners.shape), bary))  # (K, 3, 3)
        angle = rotation_angle(residual)                                    # (K,) degrees
        keep = undone & (angle <= UNDO_LIMIT)
        if not (angle[keep] >= UNDO_DONE).any():                            # nothing left worth undoing
            break
        tails, R = _tidied(pred, np.where(keep[:, None, None], residual, np.eye(3)) @ R, skeleton, None)
    return tails, R


def t_pose_bones(skeleton: Skeleton) -> np.ndarray:
    """(K,) bool, the bones a T-pose fixes whatever the input's stance: upper arms, forearms and hands."""
    return np.array([n in ARM_BONES for n in skeleton.bare_names])


ARM_BONES = {f"{side}{b}" for side in ("Left", "Right") for b in ("Arm", "ForeArm", "Hand")}


def _heat(character, pred: Prediction, skeleton: Skeleton, influences: int) -> np.ndarray:
    from .skinning.heat import HeatOptions, heat_weights

    faces = character.faces if isinstance(character, Mesh) and len(character.faces) else None
    result = heat_weights(character.points, faces, pred.heads, pred.tails, mirror=skeleton.mirror_index(),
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


def _rest_rig(character, skeleton: Skeleton, heads, tails, R, weights, back: np.ndarray,
              influences: int) -> tuple[Rig, Mesh | Splats]:
    """T-pose rig and rest geometry from the posed bones and their pose-to-rest rotations R (K, 3, 3); the rig's
    default pose is the input's pose, moved by ``back`` (4, 4) from the frame the character was rigged in to the
    input's (it may have been stood up); ``weights`` (V, K) have at most ``influences`` bones per vertex."""
    points = character.points
    rest_heads, rest_tails, weights, rest, inv = _unposed(points, skeleton, heads, tails, R, weights, influences,
                                                          np.ptp(points[:, 1]))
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




def _unposed(points, skeleton: Skeleton, heads, tails, R, weights, influences: int, height: float):
    """Rest heads and tails (K, 3), the weights that agree (`agreeing_weights`, within AGREE of ``height``), the
    points (V, 3) unposed with them, and each point's inverse blend (V, 3, 3), from the posed bones and their
    pose-to-rest rotations R."""
    rest_heads, rest_tails = rest_bones(heads, tails, R, skeleton.parents)
    to_rest = pose_to_rest(heads, rest_heads, R)
    weights = agreeing_weights(points, weights, to_rest, AGREE * height, influences)
    return (rest_heads, rest_tails, weights) + unposed_points(points, weights, to_rest)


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
            "vertices": int(len(character.points)), "unit": character.frame.unit, "up_axis": character.frame.up,
            "facing": character.frame.facing,
            "skeleton": skeleton.name, "confidence": round(body, 3), "bones": bones, "regions": {r: round(c, 3) for r, c in regions.items()},
            "warnings": warnings}


