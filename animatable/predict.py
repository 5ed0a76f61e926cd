"""The learned stage: surface samples of one character -> bones, pose-to-rest rotations and blend weights, in the
input's own frame. The shape is encoded once; its mirror image rides in the same batch, and the two answers are
averaged (left and right swapped back) — their disagreement per bone is the confidence the report gives. Where
weights are asked for, they are decoded at up to DECODED_QUERIES of the query points; there each limb and finger
joint (not the torso's, neck's and head's: NETWORK_JOINTS) moves to the centroid of its parent's and its own weight
boundary (`geometry.joints`; the upper arms and legs, knees and toes only part of the way there where the two
agree: READ_OFF_SHARE; MODEL_CARD.md has the measurements), the weights are multiplied by a nearness prior on
the bones so placed (`skinning.proximity`), and every other query point blends its nearest decoded ones. Weights with
hand samples (`ModelConfig.hand_points`, paper §3.3) read the shape twice: the second time with more samples about
each hand the first reading found, keeping the first's encoder context of the uniform samples (the same rows,
0.024 -> 0.008 s at 10k vertices, a development A/B); that reading gives the weights and the hands' bones, the
first the others."""

from __future__ import annotations

import copy
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from .data.batches import hand_balls, hand_latent_indices, latent_indices, pool_size, unit_frame, with_hands
from .data.bodies import sideless_names
from .geometry.dual_quaternions import dq_to_matrix
from .geometry.joints import joints_from_weights
from .geometry.sampling import nearest_blend, spacing, spread_subset
from .geometry.rotations import HALF_TURN, QUARTER_TURNS, matrix_to_quat, quat_to_matrix
from .model.network import Rigger, load_rigger
from .model.precision import autocast
from .model.turns import TurnClassifier, load_turns
from .skeleton import Skeleton, load_skeleton
from .skinning.proximity import with_proximity

WEIGHTS = Path(__file__).parent / "weights" / "fine_cpu.pt"
SHIPPED = {"standard": WEIGHTS, "ears-tail": Path(__file__).parent / "weights" / "fine_ears_tail.pt"}  # fine stage by skeleton
# The network whose readings settle which way a character stands and faces (`orientation.settled`), by skeleton:
# the turn search and the facing check read its certainty (mirror spread, weight entropy, toe reach) against
# thresholds chosen on it, and every fine-tune that improved the joints moved that calibration and rigged some
# characters the wrong way round (MODEL_CARD.md). So the fine stage that rigs can change while this one stays; a
# skeleton missing here settles orientation with its own rigger.
ORIENTERS = {"standard": Path(__file__).parent / "weights" / "orient_cpu.pt"}
# The network that reads characters standing with their arms down (A-pose to arms at the sides), by skeleton: the
# fine stage fine-tuned with a share of such stances (`data.poses.stance_pose`) reads them far better but T-posed ones
# a little worse (MODEL_CARD.md), so it reads only characters the fine stage reads with their arms down
# (`rigging.arms_down_reading`).
ARMS_DOWN = {"standard": Path(__file__).parent / "weights" / "arms_down_cpu.pt"}
# The turn classifier that has the last word on which way a character faces (`orientation.faced`): the fine stage's
# shape encoder fine-tuned with a head that names the quarter turn a character was turned by (`model.turns`,
# MODEL_CARD.md). It reads the shape alone, so every skeleton's rig reads it; where it is unsure either way the
# rigging network's own cues settle the facing.
FACING = Path(__file__).parent / "weights" / "facing_cpu.pt"
# Skeletons whose shipped network's pose head is not trusted to undo a pose: the ears-tail weights (fine-tuned from
# the fourth version) read the dev set's platformer's rest input 20-130 degrees off the identity down its arms and legs,
# where the standard weights read it within 3 (a development script); their rigs swing bones onto the template
# instead (`rigging.rig_reading`).
SWINGS_ONLY = {"ears-tail"}
MIRROR = np.diag([-1.0, 1.0, 1.0])
# Joints the network places better than the weight boundary does (held-out synthetic characters): a Mixamo spine
# and clavicle lie toward the back and top of the torso, not at the centre of the ring where weights hand over; the
# neck and head joints sit where the weights hand over at a slant (chin, hair, helmets), so the ring's centre misses
# them too (benchmarks/joint_readoff.py: with the ninth weights, neck 2.2 -> 2.0 and head 2.6 -> 2.1 % of height on
# synthetic seed 30,000; the dev set's rest inputs 4.3 -> 4.0 and 4.4 -> 3.9).
NETWORK_JOINTS = ("Hips", "Spine", "Spine1", "Spine2", "Neck", "Head", "LeftShoulder", "RightShoulder")
# How far the other joints move from the network's joint to the one read off the weights, by bone without its side
# (1 for the rest: forearms, hands, feet, fingers, extra bones). Where both readings err about alike and apart, a mix
# beats either: chosen per bone on held-out synthetic seed 20,000 from 0, ¼, ½, ¾, 1 (body joints 2.73 -> 2.66 % of
# height, twelfth weights), then checked on seed 30,000 (2.48 -> 2.39 with the gate below) and the dev set (3.45 ->
# 3.39 rest, 5.06 -> 5.05 posed; benchmarks/joint_readoff.py).
READ_OFF_SHARE = {"Arm": 0.5, "UpLeg": 0.5, "Leg": 0.75, "ToeBase": 0.75}
# ... but only where the two readings agree within this share of the samples' longest side, as they do in 95-97 % of
# held-out synthetic cases (95th percentile 0.056 and 0.049 on seeds 20,000 and 30,000): further apart, one of them
# is badly wrong, more often the network's (the dev set's cyberpunk character: its thighs' heads 10 % of the height
# off, 3 % read off, 6 % mixed), and the joint goes all the way.
READ_OFF_AGREE = 0.06
# The rig puts the spine joints between the hips and the neck on the straight line from its hips joint to its neck
# joint (`on_spine_line`, after the pelvis is put back inside the mesh), at these shares of the way: the mean of the
# synthetic training bodies' rigs (anny's Mixamo rig, plain generator; benchmarks/spine_line.py prints it). The
# network places them about as well on bodies like its training data, but strays off that line, along it and across
# it, on characters unlike them (benchmarks/results/spine_line.md).
SPINE_LINE = {"Spine": 0.25, "Spine1": 0.46, "Spine2": 0.70}
REACH = 0.5                         # a boundary ring's radius may be at most this share of the longer of its two bones
ENTROPY_QUERIES = 1024              # the turn search scores the weights' entropy at this many samples
ENTROPY_BATCH = 8                   # turns encoded together
# Weights are decoded at most at this many queries (each with its mirror image); the others blend their 4 nearest
# decoded ones. Against decoding all of 24k surface points, the weight error of held-out synthetic characters rises
# 0.0079 at 2,048 (0.0045 at 4,096, 0.0022 at 8,192), the dev set's 0.0009 / 0.0015 rest / posed (0.0008 / 0.0011 at
# 4,096; benchmarks/weight_queries.py, fourth weights; with the ninth 0.0056 and 0.0021 / 0.0034 at 2,048); the dev
# set's joints, read off the decoded ones, moved by 0.02 % of the height at most, and a 10k-vertex mesh's network
# pass took ~0.29 s instead of ~0.35 (development A/Bs, ninth session).
DECODED_QUERIES = 2048


@dataclass(frozen=True, eq=False)
class Prediction:
    heads: np.ndarray               # (K, 3) bone heads in the input's frame and pose
    tails: np.ndarray               # (K, 3)
    to_rest: np.ndarray             # (K, 3, 3) per-bone rotation from the input pose to the rest pose
    weights: np.ndarray | None      # (Q, K) float32, rows sum to 1; None without queries (the coarse stage)
    spread: np.ndarray              # (K,) distance between the direct and the mirrored answer, input units
    regressed: np.ndarray | None = None  # (K, 3) the network's own heads where ``heads`` were read off the weights


class Predictor:
    """A trained Rigger, loaded once, applied to one character at a time."""

    def __init__(self, model: Rigger, orienter: "Predictor | None" = None, shrink: float | None = None,
                 arms_down: "Predictor | None" = None, facing: "TurnReader | None" = None):
        self.model, self.skeleton = model, model.skeleton
        self.undoes_pose = True                                                     # its pose head's turns are used
                                                                                    # (`shipped`: SWINGS_ONLY)
        self.shrink = shrink                                                        # None: the weights' own frame
        self.mirror = self.skeleton.mirror_index()                                 # (K,)
        self.read_off = read_off_shares(self.skeleton)                            # (K,) in [0, 1]
        self.orienter = orienter or self                                           # settles up and facing (ORIENTERS)
        self.arms_down = arms_down                                                 # reads arms down (ARMS_DOWN)
        self.facing = facing                                                       # a last word on facing (FACING)

    @classmethod
    def load(cls, weights: str | Path = WEIGHTS, skeleton: Skeleton | None = None,
             orienter: str | Path | None = None, arms_down: str | Path | None = None,
             facing: str | Path | None = None) -> "Predictor":
        """The network in ``weights``; the turn search and the facing check read the one in ``orienter`` (the
        same network where None, or where it is the same file), characters with their arms down are read
        again by the one in ``arms_down``, and the turn classifier in ``facing`` has the last word on which way a
        character faces (neither where None)."""
        skeleton = skeleton or load_skeleton("standard")
        other = orienter is not None and Path(orienter).resolve() != Path(weights).resolve()
        return cls(load_rigger(weights, skeleton), cls(load_rigger(orienter, skeleton)) if other else None,
                   arms_down=cls(load_rigger(arms_down, skeleton)) if arms_down is not None else None,
                   facing=TurnReader(load_turns(facing)) if facing is not None else None)

    @property
    def n_points(self) -> int:
        return self.model.cfg.n_points

    @property
    def frame(self) -> float:
        """How far the samples are shrunk inside the unit frame: the weights' own (`ModelConfig.frame`) or ``shrink``."""
        return self.model.cfg.frame if self.shrink is None else self.shrink

    def at_frame(self, frame: float) -> "Predictor":
        """The same network (and orienter) reading its input shrunk by ``frame`` instead."""
        other = copy.copy(self)
        other.shrink, other.orienter = frame, other if self.orienter is self else self.orienter
        other.arms_down = None if self.arms_down is None else self.arms_down.at_frame(frame)
        return other

    @torch.no_grad()
    def __call__(self, points: np.ndarray, normals: np.ndarray, queries: np.ndarray | None = None,
                 anchors: np.ndarray | None = None, pool: tuple[np.ndarray, np.ndarray] | None = None) -> Prediction:
        """Surface samples (N, 3) with normals (N, 3) (zeros when unknown) and query points (Q, 3), input frame;
        without queries (or for a bones-only model) no weights. The network decodes weights at the queries indexed
        by ``anchors`` (A,) (default: a spread DECODED_QUERIES of them) and blends the rest from them. A model with
        hand samples (`ModelConfig.hand_points`) reads the samples once, then again with samples about each hand it
        found there, drawn from them and ``pool`` (more surface samples (P, 3) and their normals; `n_pool`): the
        second reading gives the weights and the hands' bones, the first the others (`_hands_from`)."""
        m = self.model
        if m.weights is None:
            queries = None
        centre, scale, unit, idx = self._framed(points)
        if queries is not None and anchors is None:
            anchors = decoded_rows(len(queries))                                    # (A,) decoded queries
        first, context = None, self._context(unit, normals)
        if m.cfg.hand_points:                                                       # hierarchical sampling
            first = self._bones(self._latents(context, idx))                        # the first reading
            pool = None if pool is None else ((pool[0] - centre) / scale, pool[1])
            balls = hand_balls(first[0][:, 0], first[0][:, 1], self.skeleton.hands)
            unit, normals = with_hands(unit, normals, pool, *balls, m.cfg.hand_points, np.random.default_rng(0))
            idx = np.concatenate([idx, hand_latent_indices(unit, len(points), m.cfg.hand_points, m.cfg.hand_latents)])
            hands = self._context(unit[len(points):], normals[len(points):])        # the uniform samples' is kept
            context = tuple(torch.cat(parts, 1) for parts in zip(context, hands))
        latents = self._latents(context, idx)                                       # (2, M, C)
        bones, R, R_back, spread = self._bones(latents) if first is None else self._hands_from(first, self._bones(latents))
        with autocast():
            weights = None if queries is None else self._weights((queries[anchors] - centre) / scale, latents)  # (A, K)
        bones = bones * scale + centre                                              # (K, 2, 3)
        heads, tails, regressed = bones[:, 0], bones[:, 1], None
        if weights is not None:
            regressed, at = heads, queries[anchors]
            heads, tails = self._read_off(points, at, weights, heads, tails)
            weights = with_proximity(weights, at, heads, tails)
            weights = weights if len(anchors) == len(queries) else nearest_blend(at, weights, queries)
        return Prediction(heads=heads, tails=tails, to_rest=mean_rotation(R, R_back), regressed=regressed,
                          weights=weights, spread=spread * scale)

    def quick_heads(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """(K, 3) bone heads, input frame, of one plain pass over the samples (N, 3) with normals (N, 3): no hand
        samples, no weights, no read-off (about half the cost of a reading: a look for a gate)."""
        centre, scale, bones = self._plain(points, normals)[:3]
        return bones[:, 0] * scale + centre

    def quick_turns(self, points: np.ndarray, normals: np.ndarray) -> np.ndarray:
        """(K, 3, 3) pose-to-rest rotations of one plain pass over the samples (N, 3) with normals (N, 3), as
        `quick_heads` reads."""
        return mean_rotation(*self._plain(points, normals)[3:5])

    @torch.no_grad()
    def _plain(self, points: np.ndarray, normals: np.ndarray) -> tuple:
        """The unit frame's centre and scale and `_bones` of one pass over the samples, no hand samples."""
        centre, scale, unit, idx = self._framed(points)
        return (centre, scale) + self._bones(self._latents(self._context(unit, normals), idx))

    def _framed(self, points: np.ndarray) -> tuple:
        return framed(points, self.frame, self.model.cfg.n_latents)

    @property
    def n_pool(self) -> int:
        """How many surface samples beyond `n_points` the model draws its hand samples from (0: none)."""
        return pool_size(self.model.cfg)

    def _hands_from(self, first: tuple, second: tuple) -> tuple:
        """The first reading's bones, rotations and spreads (`_bones`) with the hand and finger bones' rows taken
        from the second (with hand samples): the hand samples sharpen the fingers but, read from them, the body's
        bones came out worse (MODEL_CARD.md, twelfth version)."""
        hands = np.concatenate(self.skeleton.hands)
        out = tuple(a.copy() for a in first)
        for mine, theirs in zip(out, second):
            mine[hands] = theirs[hands]
        return out

    def _context(self, unit: np.ndarray, normals: np.ndarray) -> tuple[torch.Tensor, ...]:
        """The encoder's per-point context (`ShapeEncoder.context`, each (2, N, ·)) of unit-frame samples (N, 3)
        with normals, and of their mirror image."""
        with autocast():
            return self.model.encoder.context(torch.as_tensor(np.stack([unit, unit @ MIRROR]), dtype=torch.float32),
                                              torch.as_tensor(np.stack([normals, normals @ MIRROR]), dtype=torch.float32))

    def _latents(self, context: tuple[torch.Tensor, ...], idx: np.ndarray) -> torch.Tensor:
        """(2, M, C) shape latents of a `_context` at latent indices (M,) into its samples."""
        with autocast():
            return self.model.encoder.latents(context, torch.as_tensor(np.stack([idx, idx])))

    def _bones(self, latents: torch.Tensor):
        """From latents (2, M, C): bones (K, 2, 3) in the unit frame, the mean of the direct and the mirrored answer
        (sides swapped back); the two answers' pose-to-rest rotations (K, 3, 3) each; their heads' distance (K,)."""
        with autocast():
            joints, dq = self.model.structure.decode(self.model.bones(latents))    # (2, K, 6), (2, K, 8)
        joints = joints.float().numpy()
        R = dq_to_matrix(dq.float().double()).numpy()[..., :3, :3]                 # (2, K, 3, 3), unit frame
        back = joints[1][self.mirror].reshape(-1, 2, 3) @ MIRROR                   # mirrored answer, sides swapped back
        direct = joints[0].reshape(-1, 2, 3)
        return 0.5 * (direct + back), R[0], MIRROR @ R[1][self.mirror] @ MIRROR, np.linalg.norm(direct[:, 0] - back[:, 0], axis=1)

    @torch.no_grad()
    def entropy(self, points: np.ndarray, normals: np.ndarray, rotations: np.ndarray, n_queries: int = ENTROPY_QUERIES,
                n_latents: int | None = None) -> np.ndarray:
        """(R,) mean entropy of the blend weights at ``n_queries`` of the samples (N, 3) with normals (N, 3), for the
        samples turned by each of ``rotations`` (R, 3, 3) about their centre: low where the network reads the shape
        as a character it knows, high for a character on its side or upside down (benchmarks/standing_turn.py).
        ``n_latents``: fewer shape latents than the model was trained with, for a cheaper, rougher look (never more
        than the samples: a small model's quick look, every 8th of 256, has 32)."""
        m = self.model
        centre = unit_frame(points)[0]
        n_latents = min(n_latents or m.cfg.n_latents, len(points))
        idx = torch.as_tensor(latent_indices(points, n_latents))                    # FPS does not see a turn
        pick = np.linspace(0, len(points) - 1, min(n_queries, len(points))).round().astype(int)
        out = []
        for chunk in np.array_split(rotations, -(-len(rotations) // ENTROPY_BATCH)):
            turned = (points - centre) @ chunk.transpose(0, 2, 1)                   # (r, N, 3)
            frames = [unit_frame(t, self.frame) for t in turned]                        # each turn's own unit frame
            x = torch.as_tensor(np.stack([(t - c) / scale for t, (c, scale) in zip(turned, frames)]), dtype=torch.float32)
            with autocast():
                latents = m.encoder(x, torch.as_tensor(normals @ chunk.transpose(0, 2, 1), dtype=torch.float32),
                                    idx.expand(len(chunk), -1))                     # (r, M, C)
                w = m.weights(x[:, pick], latents).float().softmax(-1)              # (r, Q, K)
            out.append(mean_entropy(w.numpy()))
        return np.concatenate(out)

    def _read_off(self, points: np.ndarray, queries: np.ndarray, weights: np.ndarray, heads: np.ndarray,
                  tails: np.ndarray):
        """Heads and tails (K, 3) with the joints moved their share (`joint_shares`) of the way to those read off
        the weights (Q, K) at the queries (Q, 3) that lie on the sampled surface (points (N, 3)), so floaters do not
        pull them: a bone's tail is its connected child's new head, other tails move with their own head."""
        from scipy.spatial import cKDTree

        s = self.skeleton
        tree = cKDTree(points)
        pick = np.flatnonzero(tree.query(queries, distance_upper_bound=4 * spacing(tree, points))[0] < np.inf)
        length = np.linalg.norm(tails - heads, axis=1)                           # (K,) predicted bone lengths
        reach = np.maximum(length, np.where(s.parents >= 0, length[np.maximum(s.parents, 0)], 0.0))
        new = joints_from_weights(queries[pick], weights[pick], s.parents, heads, self.read_off > 0, REACH * reach)
        share = joint_shares(self.read_off, heads, new, np.ptp(points, axis=0).max())
        new = heads + share[:, None] * (new - heads)                            # each joint its share of the way
        tails = tails + (new - heads)
        child = np.flatnonzero(s.connected & (s.parents >= 0))                    # one connected child per bone at most
        tails[s.parents[child]] = new[child]
        return new, tails

    def _weights(self, q_unit: np.ndarray, latents: torch.Tensor) -> np.ndarray:
        """(Q, K) network weights at unit-frame queries (Q, 3), each averaged with the mirror image's."""
        qs = torch.as_tensor(np.stack([q_unit, q_unit @ MIRROR]), dtype=torch.float32)
        w = self.model.weights(qs, latents).float().softmax(-1).numpy()           # (2, Q, K)
        return (0.5 * (w[0] + w[1][:, self.mirror])).astype(np.float32)


class TurnReader:
    """A trained TurnClassifier, loaded once: how surely a character faces +Z rather than away."""

    def __init__(self, model: TurnClassifier):
        self.model = model
        self.as_is, self.half = (int(np.flatnonzero(np.all(np.isclose(QUARTER_TURNS, M), axis=(1, 2)))[0])
                                 for M in (np.eye(3), HALF_TURN))                  # their rows among the 24 turns

    @torch.no_grad()
    def facing_odds(self, points: np.ndarray, normals: np.ndarray) -> float:
        """Log-odds that the samples (N, 3) with normals (N, 3) (zeros when unknown) face +Z rather than -Z: the
        classifier's log p(as it stands) - log p(turned half round), read on the samples as they are less the same
        read on them turned half round about the up axis (one batch of two). Positive: faces +Z."""
        centre = unit_frame(points)[0]
        both = np.stack([points, (points - centre) @ HALF_TURN.T + centre]), np.stack([normals, normals @ HALF_TURN.T])
        with autocast():
            logits = self.model(*framed_batch(*both, self.model.cfg))
        logp = logits.float().log_softmax(-1)                                      # (2, 24)
        odds = logp[:, self.as_is] - logp[:, self.half]                            # (2,)
        return float(odds[0] - odds[1])


class Predictors:
    """Shipped networks by skeleton, each loaded on first use and kept: hold one where many characters are rigged."""

    def __init__(self):
        self.loaded: dict[str, Predictor] = {}

    def __call__(self, skeleton: str | Path = "standard") -> Predictor:
        from .io import InputError

        key = str(skeleton)
        if key not in self.loaded:
            weights = SHIPPED.get(key, WEIGHTS)
            if not weights.exists():
                raise InputError(f"{key}: no shipped weights for this skeleton ({weights.name}); use --skeleton standard "
                                 f"(or `animatable skin --skeleton {key}` for heat weights on a template)")
            try:
                self.loaded[key] = shipped(skeleton, weights)
            except ValueError as err:
                raise InputError(f"{skeleton}: {err}") from None
        return self.loaded[key]


def shipped(skeleton: str | Path = "standard", weights: str | Path | None = None) -> Predictor:
    """The networks `animatable rig` reads for a skeleton (SHIPPED, ORIENTERS, ARMS_DOWN, FACING), with ``weights``
    in place of its fine stage where given: what the eval scores is the rig as it ships."""
    key = str(skeleton)
    predictor = Predictor.load(weights or SHIPPED.get(key, WEIGHTS), load_skeleton(skeleton), ORIENTERS.get(key),
                               ARMS_DOWN.get(key), FACING)
    predictor.undoes_pose = key not in SWINGS_ONLY
    return predictor


def framed(points: np.ndarray, frame: float, n_latents: int) -> tuple:
    """The unit frame of samples (N, 3) shrunk by ``frame`` (`ModelConfig.frame`): its centre (3,) and scale, the
    samples in it (N, 3), and the latent indices (M,) into them."""
    centre, scale = unit_frame(points, frame)
    unit = (points - centre) / scale
    return centre, scale, unit, latent_indices(unit, n_latents)


def framed_batch(points: np.ndarray, normals: np.ndarray, cfg) -> tuple[torch.Tensor, ...]:
    """Encoder inputs of a batch of samples (B, N, 3) with normals (B, N, 3), each in its own unit frame (`framed`,
    the model's ``cfg.frame``): unit-frame points, normals (B, N, 3) and latent indices (B, M)."""
    units, idx = zip(*((f[2], f[3]) for f in (framed(p, cfg.frame, cfg.n_latents) for p in points)))
    as_t = lambda a: torch.as_tensor(np.asarray(a), dtype=torch.float32)
    return as_t(np.stack(units)), as_t(normals), torch.as_tensor(np.stack(idx))


def read_off_shares(skeleton: Skeleton) -> np.ndarray:
    """(K,) how far each joint moves from the network's to the one read off the weights: 0 for NETWORK_JOINTS,
    READ_OFF_SHARE by bone, else 1."""
    plain = sideless_names(skeleton)
    return np.array([0.0 if n in NETWORK_JOINTS else READ_OFF_SHARE.get(b, 1.0)
                     for n, b in zip(skeleton.bare_names, plain)])


def joint_shares(shares: np.ndarray, network: np.ndarray, read: np.ndarray, size) -> np.ndarray:
    """(..., K) how far each joint goes from the ``network``'s (..., K, 3) to the one ``read`` off the weights
    (..., K, 3): its ``shares`` (K,) where the two lie within READ_OFF_AGREE · ``size`` (the samples' longest side,
    a float or (...,)), else all the way (a share of 0, the network's joint, stays 0)."""
    near = np.linalg.norm(read - network, axis=-1) <= READ_OFF_AGREE * np.asarray(size)[..., None]
    return np.where(near, shares, np.sign(shares))


def on_spine_line(heads: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """(K, 3) heads with the joints between the hips and the neck (SPINE_LINE) on the straight line from the hips'
    head to the neck's, each at its share of the way; a skeleton without those bones comes back as it is."""
    short = skeleton.bare_names
    if not {"Hips", "Neck", *SPINE_LINE} <= set(short):
        return heads
    hips, neck = heads[short.index("Hips")], heads[short.index("Neck")]
    out = heads.copy()
    out[[short.index(n) for n in SPINE_LINE]] = hips + np.array(list(SPINE_LINE.values())).reshape(-1, 1) * (neck - hips)
    return out


def decoded_rows(n: int) -> np.ndarray:
    """(A,) sorted indices of the n queries whose weights the network decodes unless told otherwise (the rest are
    blended from them): a spread DECODED_QUERIES of them, all when fewer."""
    return spread_subset(n, DECODED_QUERIES)


def mean_entropy(weights: np.ndarray) -> np.ndarray | float:
    """Mean entropy (nats) over the queries of blend weights (..., Q, K) -> (...): low where the network is sure."""
    return -(weights * np.log(np.maximum(weights, 1e-9))).sum(-1).mean(-1)


def mean_rotation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(K, 3, 3) rotation halfway between rotations a and b (K, 3, 3) (normalised quaternion mean)."""
    qa, qb = matrix_to_quat(a), matrix_to_quat(b)
    qb = np.where((qa * qb).sum(-1, keepdims=True) < 0, -qb, qb)
    q = qa + qb
    return quat_to_matrix(q / np.linalg.norm(q, axis=-1, keepdims=True))
