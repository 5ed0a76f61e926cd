"""Which way is up and which way the character faces: the network reads a character standing on +Y and facing +Z,
so files that come otherwise (VRM 0.x by its spec, Z-up exports, characters lying down, upside down or facing away)
are turned that way before rigging and the rig is turned back (`rigging.rig_character`)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from .confidence import BODY_UNSURE, REGION_UNSURE, legs_apart, stance_warnings, weakest_region
from .data.batches import unit_frame
from .geometry import transforms
from .geometry.pedestal import span
from .geometry.rotations import HALF_TURN, QUARTER_TURNS, matrix_to_quat, quat_multiply, rotation_angle, rotation_between
from .geometry.sampling import spread_subset
from .io import Mesh, Splats
from .io.mesh import axis_to_y_up
from .predict import Prediction, Predictor, decoded_rows, mean_entropy
from .skeleton import Skeleton

TURN_MARGIN = 0.15      # a turn must lower the mean weight entropy by this much (nats) to be taken
QUIET_MARGIN = 0.3      # ... by this much where the reading as it stands raises no stance warning: most files come
                        # upright. The dev set's upright posed inputs over pose seeds 0-3 were stood the wrong way 4
                        # times in 48 with TURN_MARGIN, 2 with this (benchmarks/posed_orientation.py; the wrong turns
                        # gained 0.17-0.75, the right turns of inputs read without a warning 0.41-1.07, a development
                        # script), turned ones 15 either way; held-out synthetic turned inputs stood right 27 -> 26 of
                        # 32 and 37 -> 37 of 48 (benchmarks/standing_turn.py, seeds 30,000 and 40,000)
TURN_TRIES = 2          # turns read again at most: the surest, then the surest about the up axis (`stood_up`)
STANDING_ENTROPY = 1.0  # weights surer than this (mean entropy, nats) of a reading that raises no stance warning: it
                        # stands up already, so only the turns about the up axis are searched (standing_turn.md, 0b19827: 43
                        # inputs each way, upright read at 0.35-1.95, tipped at 1.04-2.43 with the seventh weights;
                        # 0.35-1.73 and 0.76-2.47 with the fifth, the one tipped below 1 unhelped)
# The 22 quarter turns the search tries: all but the identity and the half turn about the up axis, whose
# weights' entropy barely tells a character facing away from one facing +Z (25 upright characters: 0.02-0.5 nats,
# once the wrong way); the toes do (`turned_around`). A quarter turn about the up axis stands a sideways character
# facing +Z or -Z; `turned_around` then settles which.
SEARCHED_TURNS = QUARTER_TURNS[~np.isclose(np.trace(QUARTER_TURNS, axis1=1, axis2=2), 3)
                               & ~np.all(np.isclose(QUARTER_TURNS, HALF_TURN), axis=(1, 2))]
SURE_FACING = 0.12      # toes reaching this far forward (share of the height) beyond the ankles: facing +Z, no check
TOE_FORWARD, FOOT_FORWARD = 0.025, 0.005  # toes (the surface below the ankles) reaching less far forward than this
                        # (share of the height) turned round say nothing for the turn (`facing_vote`); on the cue tables
                        # (benchmarks/results/facing_cues_*.md) they cost no right turn with the fourth or fifth weights.
                        # Toes 0.01 until the forty-fourth session: the cyberpunk character, its toes level with its
                        # ankles, reads them 0.013-0.020 forward turned round with sample draws 3-5, and all three
                        # cues sent its rest input to face away (22.6 %; benchmarks/results/rest_seeds.md); of the
                        # characters facing away on the orientation network's cue tables the least toe reach is 0.029
FACING_ENTROPY = 1.0    # weights less sure than this (mean entropy, nats) say nothing of the facing: no check,
                        # unless the quick look reads the character surer turned round and sure there (below
                        # QUICK_UNSURE): posed characters facing away read above it (the dev set's at 1.15-1.5 nats)
                        # and were turned round 31 times in 72 (two poses, three sample seeds); with the quick look 40,
                        # none facing +Z turned either way (benchmarks/results/facing_seeds.md, facing_seeds_before.md)
QUICK_STEP, QUICK_QUERIES, QUICK_LATENTS = 8, 256, 128  # the quick check: every 8th sample, weights at 256 of them,
                        # 128 latents: on 152 inputs it lets through 75 of 76 facing away and 23 of 76 facing +Z to
                        # the second reading (every 4th, 512 queries: 74 and 27) at 0.063 s instead of 0.082
                        # (benchmarks/results/quick_facing.md, twelfth session)
CHECK_POINTS = 100_000   # the facing check reads the character turned round with weights at this many of its
                        # points (spread); only a turn it takes is read again at all of them (a 3.4M-vertex mesh:
                        # 6.4 s for a look it then threw away; benchmarks/rig_speed.py --one 7000000)
QUICK_UNSURE = 1.0      # the quick look's entropy (nats) at or above which a character is in question: on held-out
                        # synthetic characters it puts 21 of 23 tipped ones and 6 of 41 upright ones in question
                        # (benchmarks/results/quick_stance_20000.md; fresh seed: quick_stance_30000.md)
QUICK_MARGIN = 0.05     # the quick entropy may be this much higher (nats) turned round and still be read again: it only
                        # filters; the eval's zombie, stood up from lying, read 0.02 higher (a development script) and
                        # was rightly turned round by the full reading (docs/evaluation.md's turned row)
FACING_SURE = 5.0       # log-odds (`predict.TurnReader.facing_odds`) from which the turn classifier settles the facing
                        # (`faced`): on held-out synthetic characters read facing +Z and turned round (data seeds
                        # 30,000 and 50,000, 100 each, `tools/turns_classifier.py facing --synthetic 100`) the second
                        # version was wrong by 4.9 at the most and right by 5 or more on 132 of 200; on the dev set's
                        # rest and posed inputs wrong by 2 on none, right by 5 or more on 49 of 108 (from 4, the two
                        # it read wrong by 4.1 and 4.9 were turned round: benchmarks/posed_orientation.py, seed 30,000)
FACING_LEAN = 3.0       # log-odds from which the classifier settles a facing the cues split on (`facing_doubt`): two
                        # signs that agree. The dev set's standing stances facing away that the cues split on read
                        # -2.3 to -3.6 (benchmarks/stance.py --turned, a development probe); no reading of the dev set's
                        # rest and posed inputs is wrong by 2 (`tools/turns_classifier.py facing`). From 2, two held-out
                        # synthetic characters facing +Z were turned round (benchmarks/facing.py, posed_orientation.py)
LEVEL_FROM = 8.0        # degrees: a body axis (`body_axis`) leaning less than this is left as it stands. Levelling is
                        # taken only where the weights read surer levelled (`levelled`). The dev set's rest and posed
                        # inputs tilted 0 / 10 / 20 / 30°, body joints (% of height): 3.10 / 3.73, 3.41 / 3.73,
                        # 5.40 / 4.99, 7.75 / 7.51 read once; 3.10 / 3.73, 3.38 / 3.67, 5.02 / 4.70, 6.04 / 7.01
                        # levelled; 32 held-out synthetic samples 2.36, 2.78, 3.75, 6.02 once; 2.38, 2.57, 2.69, 3.08
                        # levelled (benchmarks/results/tilt_fine_cpu.md, twelfth weights). The cost: the upright posed
                        # chibi platformer is levelled by its huge head's tilt, 4.3 -> 5.6 % (a development script)
LEVEL_UP_TO = 35.0      # degrees: a body axis leaning further is not levelled: beyond a file's tilt or a quarter turn's
                        # rest, it is a quadruped's (the dev set's read at 35-45°) or a misreading (the eagle, stood on
                        # its side by the turn search, 71°)
FLAT_SLAB, FLOOR_SLAB = 0.005, 0.03  # shares of the height: a floor's flatness (`flatness`) is the share of the
                        # samples in the lowest FLOOR_SLAB that lie in the lowest FLAT_SLAB
LOWEST = 0.0005         # the quantile of the heights `flatness` measures from (one stray sample is not the bottom);
                        # lower than `rigging.FLOOR` (0.002, where the rig sets the feet) because the slab it measures,
                        # FLAT_SLAB, is thin; chosen with the check in the forty-fourth session, not shared
FLAT_FLOOR = 0.35       # a character standing on a bottom this flat is on its feet: soles and shoes are flat (the dev
                        # set's rest and A-pose inputs 0.27-0.67 over sample draws 0-3, their tops 0.07-0.44; a ball's
                        # is 1/6), so a turn that would stand it on a bottom FLATTER times rounder is not tried
                        # (`lifts_floor`): the chibi platformer, its huge head read surer upside down
FLATTER = 2.0           # ... and that many times flatter than the top a turn over would stand it on
FOOTPRINT = 0.1         # share of the height a floor spans across at the least: the dev set's standing rest inputs
                        # 0.14-0.45 (both soles); an upside-down synthetic character on its fingertips 0.01, which read
                        # flat (0.37) and was left on its head by the first version of this check (posed_orientation.py)
HEAD_END = ("Head", "Neck")     # the body axis (`body_axis`) runs to these bones' weighted points from the legs' (FEET_END)
FEET_END = tuple(f"{side}{b}" for side in ("Left", "Right") for b in ("UpLeg", "Leg", "Foot", "ToeBase"))

@dataclass(frozen=True, eq=False)
class Reading:
    """A character as the network read it, in the frame it was read in."""
    character: Mesh | Splats
    samples: np.ndarray                 # (N, 3) surface samples the network saw
    normals: np.ndarray                 # (N, 3)
    pred: Prediction
    turn: np.ndarray = field(default_factory=lambda: np.eye(4))  # (4, 4) rigid turn: input frame -> this one
    angle: float = 0.0                  # degrees the turn search turned it by
    level: float = 0.0                  # degrees `levelled` then turned it by
    sideways: bool = False              # that turn was about the up axis: it stood sideways
    around: bool = False                # turned half round: it faced away
    facing_doubt: bool = False          # read both ways round, the facing cues split (`turned_around`)
    facing_odds: float | None = None    # the turn classifier's log-odds that it faces +Z as read (`faced`; None: not asked)
    cues_split: bool = False            # the facing cues had split when the classifier was asked (`faced`)
    pool: tuple[np.ndarray, np.ndarray] | None = None  # more surface samples and normals the hand samples come from
    anchors: tuple[np.ndarray, np.ndarray] | None = None  # where the samples lie on the character: corner indices and
                                        # barycentric weights, each (N, c) (`rigging.surface_anchors`)
    arms_down: bool = False             # read by the arms-down network (`rigging.arms_down_reading`)
    raised: bool = False                # read again with its arms raised (`rigging.raised_reading`)
    quick: tuple[float, float] | None = None  # the orientation network's quick look at these samples, once taken
                                        # (`quick_look`; `settled` takes it once for `in_question` and the facing check)

    def read_turned(self, M: np.ndarray, predictor: Predictor, at: np.ndarray | None = None, **changes) -> "Reading":
        """This reading's character turned by the rigid M (4, 4) about its own frame, and read again: weights at
        every point, or only at the points indexed by ``at`` (sorted, holding the decoded ones: a look before
        deciding, not a reading to keep)."""
        R = M[:3, :3]
        character, samples, normals = turned(self.character, M), transforms.apply(M, self.samples), self.normals @ R.T
        pool = None if self.pool is None else (transforms.apply(M, self.pool[0]), self.pool[1] @ R.T)
        points = character.points
        pred = (predictor(samples, normals, points, pool=pool) if at is None else    # the same decoded points either way
                predictor(samples, normals, points[at], np.searchsorted(at, decoded_rows(len(points))), pool=pool))
        return replace(self, character=character, samples=samples, normals=normals, turn=M @ self.turn, pred=pred,
                       pool=pool, quick=None, **changes)


def settled(reading: Reading, predictor: Predictor, search: bool = True) -> Reading:
    """The reading after the turn search (`stood_up`) and the facing check (`turned_around`), each where it applies
    (`oriented`), then the turn classifier's last word on its facing (`faced`); without ``search`` (the user says the
    file stands upright, `RigOptions.upright`) the facing check and the classifier alone."""
    return faced(oriented(reading, predictor, search), predictor)


def oriented(reading: Reading, predictor: Predictor, search: bool = True) -> Reading:
    """The reading after the turn search (`stood_up`) and the facing check (`turned_around`), each where it applies
    (not both half turns: the search may have turned it round already); without ``search`` the facing check alone.

    Where the predictor has its own orientation network (`Predictor.orienter`, `predict.ORIENTERS`), that network
    decides, and only where orientation is in question (`in_question`): it reads the character itself, settles
    it, and the predictor reads it again only if it turned. Else ``reading`` stays as it is: an upright character
    costs no second reading."""
    orienter = predictor.orienter
    if orienter is not predictor:
        reading = replace(reading, quick=quick_look(reading, orienter))     # the same samples, looked at once
        if not in_question(reading, predictor, search):
            return reading
        own = replace(reading, pred=orienter(reading.samples, reading.normals, reading.character.points, pool=reading.pool))
        done = oriented(own, orienter, search)
        if np.array_equal(done.turn, reading.turn):                         # left as it stands
            return replace(reading, facing_doubt=done.facing_doubt)
        return replace(done, pred=predictor(done.samples, done.normals, done.character.points, pool=done.pool))
    reading = (stood_up(reading, predictor) if search else None) or reading
    return reading if reading.around else turned_around(reading, predictor) or reading


def faced(reading: Reading, predictor: Predictor) -> Reading:
    """The reading turned half round (and read again) where the turn classifier (`Predictor.facing`) is sure, by
    FACING_SURE log-odds or more, that it faces away, whatever the rigging network's cues said (`turned_around`); sure
    that it faces +Z, their doubt is cleared; else as it is. Where the cues split (``facing_doubt``) it decides from
    FACING_LEAN, either way. The cues read a posed character facing away wrongly as
    often as not, and often never look (`in_question`): the rigging network reads a character facing away calmly, as
    its mirror image. The classifier was trained to tell the turns apart, on the shape alone (one batch of two
    encodings, ~0.1 s, for every character). It does not overrule toes that reach SURE_FACING forward (`toes_sure`):
    the first version, which learned poses whose arms seldom hang, read the dev set's cyberpunk character facing +Z
    with its arms hung 60-85° facing away by 5.5-9.3 log-odds, where the toes reach 0.19-0.24 forward (the facing
    readings it turns round on the dev set: -0.25 to 0.10; a development script); the second, trained on with
    stances, still reads it so by 5.0-5.6 at 85° (`tools/turns_classifier.py facing --stances`). The reading keeps the
    odds for the facing it leaves with (``facing_odds``, the report's) and whether the cues had split (``cues_split``)."""
    if predictor.facing is None:
        return reading
    odds = predictor.facing.facing_odds(reading.samples, reading.normals)
    reading = replace(reading, facing_odds=odds, cues_split=reading.facing_doubt)
    unsure = abs(odds) < (FACING_LEAN if reading.facing_doubt else FACING_SURE)
    if unsure or (odds > 0 and not reading.facing_doubt) or (odds < 0 and toes_sure(reading, predictor.skeleton)):
        return reading
    if odds > 0:
        return replace(reading, facing_doubt=False)
    M = transforms.about(HALF_TURN, unit_frame(reading.samples)[0])
    return reading.read_turned(M, predictor, around=not reading.around, facing_doubt=False, facing_odds=-odds)


def toes_sure(reading: Reading, skeleton: Skeleton) -> bool:
    """Whether the reading's toes reach SURE_FACING or more forward (`toe_reach`): the rigging network's surest sign
    of a character facing +Z, which the facing check takes without a second look (`facing_cues_as_is`)."""
    reach = reading_toe_reach(reading, skeleton)
    return reach is not None and reach >= SURE_FACING


def reading_toe_reach(reading: Reading, skeleton: Skeleton) -> float | None:
    """The reading's `toe_reach`, or None where it has no weights or the skeleton no toes."""
    if reading.pred.weights is None or not {"mixamorig:LeftToeBase", "mixamorig:RightToeBase"} <= set(skeleton.names):
        return None
    return toe_reach(reading.pred, reading.character.points, skeleton)


def levelled(reading: Reading, predictor: Predictor, warned: bool = False) -> Reading | None:
    """The reading turned so that its body axis (`body_axis`) stands on +Y, and read again, for a character that
    leans (a file tilted, a character modelled leaning), else None.

    The network reads every input as if it stood upright, so a tilted one is read badly (benchmarks/tilt.py): its
    pelvis stays upright whatever the tilt. The weights do follow a tilt: the axis from the legs' weighted points to
    the head's lies within a few degrees of the true up axis. But a pose leans that axis too (a step, a bow), and
    levelling a pose's own lean costs; what tells them apart is the weights' entropy, as in the turn search: the
    levelled reading is taken where the weights at half the samples read surer levelled than as they stand. Only an
    axis leaning LEVEL_FROM to LEVEL_UP_TO is looked at, and the look costs an encoding of the shape turned (~0.05 s).
    A reading that raises a stance warning is left as it is (unless ``warned``: the turn search levels a turned
    reading and checks it itself, `stood_up`): it is not a biped standing up, and a quadruped's legs-to-head axis
    leans 35-45° (the dev set's dog, horse, shark, spider and t-rex); levelled onto its hind legs, the horse and
    t-rex read as bipeds."""
    s, pred = predictor.skeleton, reading.pred
    if pred.weights is None or not {f"mixamorig:{n}" for n in HEAD_END + FEET_END} <= set(s.names):
        return None
    if not warned and stance_warnings(reading.character, s, pred.heads, pred.spread, reading.samples)[0]:
        return None
    rows = decoded_rows(len(pred.weights))
    axis = body_axis(reading.character.points[rows], pred.weights[rows], s)
    angle = float(np.degrees(np.arccos(np.clip(axis[1], -1.0, 1.0))))
    if not LEVEL_FROM <= angle <= LEVEL_UP_TO:
        return None
    R = rotation_between(axis, np.array([0.0, 1.0, 0.0]))
    as_is, level = predictor.entropy(reading.samples[::2], reading.normals[::2], np.stack([np.eye(3), R]))
    if level >= as_is:
        return None
    return reading.read_turned(transforms.about(R, unit_frame(reading.samples)[0]), predictor, level=angle)


def body_axis(points: np.ndarray, weights: np.ndarray, skeleton: Skeleton) -> np.ndarray:
    """(3,) unit direction from the centroid of the points (Q, 3) weighted by the legs' and feet's weights (Q, K)
    to that weighted by the head's and neck's: the way the body stands, whatever the pose does to the arms."""
    def centroid(names) -> np.ndarray:
        w = weights[:, [skeleton.index(f"mixamorig:{n}") for n in names]].sum(1)    # (Q,)
        return w @ points / max(float(w.sum()), 1e-9)

    axis = centroid(HEAD_END) - centroid(FEET_END)
    return axis / max(float(np.linalg.norm(axis)), 1e-12)


def in_question(reading: Reading, predictor: Predictor, search: bool = True) -> bool:
    """Whether the turn search or the facing check would look further at this reading: the gates of `stood_up`
    (stance warnings, an unsure body, a shape deeper than wide), the orientation network's own quick look unsure of
    the character as it stands (QUICK_UNSURE: the rigging network can read a character calmly that the orientation
    network would not — the fine_cpu_s14 candidate read the dev set's upside-down robot at body 0.42, the orientation
    network at 0.37), and the gates of `turned_around` (`facing_cues_as_is`, and the quick look not clearly surer
    as it is than turned half round); without ``search`` only the last."""
    pred = reading.pred
    if search:
        warnings, body, _ = stance_warnings(reading.character, predictor.skeleton, pred.heads, pred.spread, reading.samples)
        if stance_in_question(warnings, body, reading.samples):
            return True
    quick = quick_look(reading, predictor.orienter)
    as_is, half = quick
    if search and as_is >= QUICK_UNSURE:
        return True
    gate = facing_cues_as_is(reading, predictor.skeleton, lambda: quick)
    return gate is not None and bool(half < as_is + QUICK_MARGIN)


def stance_in_question(warnings: list[str], body: float, samples: np.ndarray) -> bool:
    """The turn search's gate: a reading that warns, is unsure overall or stands deeper than wide."""
    return bool(warnings) or body < BODY_UNSURE or deeper_than_wide(samples)


def facing_cues_as_is(reading: Reading, skeleton: Skeleton, quick: Callable[[], tuple[float, float]]
                      ) -> tuple[float, np.ndarray, float, tuple[float, float]] | None:
    """The facing check's gate: (toe reach, decoded rows, their mean entropy, the quick look) of a reading whose toes
    reach less than SURE_FACING forward and whose weights are surer than FACING_ENTROPY or, less sure, whose quick
    look (``quick()``, `quick_look`: entropy as it is, turned half round; only asked once the toes pass) reads it
    surer turned round and below QUICK_UNSURE there; else None (also for a reading without weights or a skeleton
    without toes)."""
    pred, reach = reading.pred, reading_toe_reach(reading, skeleton)
    if reach is None or reach >= SURE_FACING:
        return None
    rows = decoded_rows(len(pred.weights))                                   # entropy at the decoded vertices
    entropy = mean_entropy(pred.weights[rows])
    as_is, half = looked = quick()
    if entropy >= FACING_ENTROPY and not half < min(as_is, QUICK_UNSURE):
        return None
    return reach, rows, entropy, looked


def quick_look(reading: Reading, predictor: Predictor) -> tuple[float, float]:
    """The weights' entropy at an eighth of the samples as they stand and turned half round (~0.06 s); the
    reading's own (``reading.quick``) where it has been taken (by the orientation network, ``predictor`` here)."""
    if reading.quick is not None:
        return reading.quick
    as_is, half = predictor.entropy(reading.samples[::QUICK_STEP], reading.normals[::QUICK_STEP],
                                    np.stack([np.eye(3), HALF_TURN]), n_queries=QUICK_QUERIES, n_latents=QUICK_LATENTS)
    return float(as_is), float(half)


def stood_up(reading: Reading, predictor: Predictor) -> Reading | None:
    """The reading turned (and read again) when a character the fine stage cannot
    read well as it stands (``pred`` warns — lying, upside down, sideways, not a biped — or is unsure overall, or
    the shape is deeper than wide) reads well turned another way, else None.

    The blend weights are sure (low entropy) of a character standing as the network was trained and unsure of one
    lying down, upside down or sideways: of SEARCHED_TURNS (and the half turn about the up axis where the reading
    warns: a character facing away that reads badly, not only as its mirror image), those whose weights beat the
    input's as it is by TURN_MARGIN (QUIET_MARGIN where it raises no warning) are read again: the surest, then (up
    to TURN_TRIES in all) the surest of those about the up axis (a posed character standing sideways can read as
    surely lying as standing; a second tipping try stood the dev set's horse on its hind legs and its shark on its
    tail, a development check), and the first is kept whose reading raises no stance warning, has two legs (`confidence.legs_apart`: a shark stood on its tail
    reads surely enough, its tail as both) and reads its bones surely enough: after a turn that tips it, surer than
    the input's and than BODY_UNSURE (a quadruped turned onto its hind legs reads as a doubtful biped), every body
    region at REGION_UNSURE or surer (the seventh weights read the dev set's spider stood on its side at 0.41 from
    sure arms and spine, its legs at 0.17-0.24; `confidence.weakest_region`); after a turn
    about the up axis, which cannot do that, as surely as the input's or BODY_UNSURE, whichever is lower (a
    character standing sideways can read its bones as surely as it does turned to face +Z; with no floor an upright
    one read at 0.27 was turned sideways to 0.17). Against the surest turn alone with the tipping floor: sideways
    synthetic characters rigged facing +Z 29 of 32 instead of 27 (fresh seed 40,000: 30 instead of 26), the dev
    set's 9 of 12 instead of 10 (the cyberpunk character, whose facing no cue reads, now turned the wrong one of the
    two ways); turned and upright inputs as before (fifth weights; benchmarks/results/facing.md, standing_turn.md then,
    turn_tries_seed40000.md).
    A reading without warnings whose weights are surer than STANDING_ENTROPY stands up already: only the quarter
    turns about the up axis are tried (it may stand sideways). Half the samples serve the search. A turn that would
    turn over a character standing on flat soles onto a rounder top (`lifts_floor`) is not read, and uses up its
    try: the rigging and orientation networks both read the chibi platformer surer on its huge head."""
    character, samples, normals, pred = reading.character, reading.samples, reading.normals, reading.pred
    warnings, as_is, _ = stance_warnings(character, predictor.skeleton, pred.heads, pred.spread, samples)
    if not stance_in_question(warnings, as_is, samples):
        return None
    turns = np.concatenate([SEARCHED_TURNS, HALF_TURN[None]]) if warnings else SEARCHED_TURNS
    entropy = predictor.entropy(samples[::2], normals[::2], np.concatenate([np.eye(3)[None], turns]))  # (1 + T,)
    about_up = np.isclose(turns[:, 1, 1], 1.0)                              # (T,) turns that keep the up axis
    if not warnings and entropy[0] < STANDING_ENTROPY:                      # upright: it may only stand sideways
        entropy[1:][~about_up] = np.inf
    gain = entropy[0] - entropy[1:]                                         # (T,) how much surer each turn reads
    order = np.argsort(-gain)
    order = order[gain[order] >= (TURN_MARGIN if warnings else QUIET_MARGIN)]  # turns worth reading, surest first
    tries = np.concatenate([order[:1], order[1:][about_up[order[1:]]]])[:TURN_TRIES]  # then only about the up axis
    centre = unit_frame(samples)[0]
    surface = samples if reading.pool is None else np.concatenate([samples, reading.pool[0]])   # (N + P, 3)
    for k in tries:
        R = turns[k]
        if lifts_floor(surface, R):
            continue
        around = bool(np.allclose(R, HALF_TURN))                               # it faced away: no stand-up angle
        up = reading.read_turned(transforms.about(R, centre), predictor, around=around,
                                 angle=0.0 if around else float(rotation_angle(R)),
                                 sideways=bool(about_up[k]) and not around)
        floor = min(BODY_UNSURE, as_is) if about_up[k] else max(BODY_UNSURE, as_is)  # no hind legs about the up axis
        for stood in (up, None if around else levelled(up, predictor, warned=True)):  # then the rest of its tilt undone
            if stood is None:
                continue
            warned, body, _ = stance_warnings(stood.character, predictor.skeleton, stood.pred.heads, stood.pred.spread,
                                              stood.samples)
            limbs = about_up[k] or weakest_region(stood.pred.spread, stood.samples, predictor.skeleton) >= REGION_UNSURE
            if not warned and body >= floor and limbs and legs_apart(stood.pred.heads, predictor.skeleton):
                return stood
    return None


def flatness(points: np.ndarray) -> float:
    """How flat the bottom of the points (N, 3) standing on +Y is: the share of those within FLOOR_SLAB of the
    height above the lowest (a low quantile: one stray point is not a floor) that lie within FLAT_SLAB of it; 0
    where those in FLAT_SLAB span less than FOOTPRINT of the height across (`geometry.pedestal.span`: a fingertip or
    a nose is no floor). A flat sole puts most of its points in the thin slab; a rounded bottom (a head's crown: 1/6
    for a ball) few."""
    y = points[:, 1]
    height = float(np.ptp(y)) or 1.0
    under = y - np.quantile(y, LOWEST)
    thin = under < FLAT_SLAB * height
    if not thin.any() or span(points[thin]) < FOOTPRINT * height:
        return 0.0
    return float(thin.sum() / max(int((under < FLOOR_SLAB * height).sum()), 1))


def lifts_floor(points: np.ndarray, R: np.ndarray) -> bool:
    """Whether the turn R (3, 3) would turn over (its up to within 60° of down) a character whose points (N, 3)
    stand on a flat floor (FLAT_FLOOR: on its feet, as a file comes) and stand it on a top FLATTER times rounder:
    on its head. The weights of a huge-headed chibi read surer that way (the dev set's platformer at 0.8-0.9 nats
    against 1.7-1.9 upright, sample draws 1-3 of its A-pose); its soles say otherwise. A character standing on its
    head stands on a rounded bottom and is stood up as before. Turns that only tip it over are not judged: a
    lying character's bottom can be as flat (the dev set's posed zombie lying on its side, on its arm: 0.44)."""
    if R[1, 1] > -0.5:                                                      # the turned up axis, R.T @ +Y, stays up
        return False
    on = flatness(points)
    return on >= FLAT_FLOOR and on >= FLATTER * flatness(points @ R.T)


def deeper_than_wide(points: np.ndarray) -> bool:
    """Whether the points (N, 3) reach further along Z (front to back) than along X (side to side), between their
    2nd and 98th percentiles: a sign of a character standing sideways (facing ±X), which can read surely enough
    to raise no warning."""
    lo, hi = np.quantile(points, [0.02, 0.98], axis=0)
    return bool(hi[2] - lo[2] > hi[0] - lo[0])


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


def foot_reach(pred: Prediction, samples: np.ndarray, skeleton: Skeleton, radius: float = 0.12) -> float:
    """How far forward (+Z) the surface below each ankle reaches beyond it, as a share of the height: the mean over
    both feet of the centroid of the samples (N, 3) lower than the foot's head and within ``radius`` of the height of
    it across the floor, less the head. Feet reach further forward of the ankle (the toes) than behind it (the heel),
    whatever the blend weights say."""
    height = float(np.ptp(samples[:, 1])) or 1.0
    reach = []
    for side in ("Left", "Right"):
        ankle = pred.heads[skeleton.index(f"mixamorig:{side}Foot")]
        near = (samples[:, 1] < ankle[1]) & (np.hypot(*(samples[:, [0, 2]] - ankle[[0, 2]]).T) < radius * height)
        reach.append((samples[near, 2].mean() - ankle[2]) / height if near.any() else 0.0)
    return float(np.mean(reach))


def turned_around(reading: Reading, predictor: Predictor) -> Reading | None:
    """The reading turned half round (and read again) for a character that faces away (-Z), else None; either
    marked with ``facing_doubt`` where it was read both ways and the cues split.

    A character facing away still reads confidently, as its mirror image. Three cues tell the two ways apart, each
    comparing the reading as it is with the reading turned half round: the weights are surer (the network is surer
    of a character facing the way it was trained), the toe bones' weights reach further forward (`toe_reach`: toes
    follow the feet, which point the way the character faces), and the surface below the ankles reaches further
    forward (`foot_reach`: feet are longer before the ankle than behind it, whatever the weights say). No cue is
    right every time: on 45 characters read both ways (benchmarks/results/facing_cues_*.md) the entropy was wrong for
    4-5, the toes for 6-8, the feet for 3-5; the two foot cues rest on the same predicted ankles and were wrong together
    for 2-4, the entropy with either only for the 2 where all three were. So the turn is taken where all three agree,
    or, for a character the search stood up or turned (no longer as its file has it), where the weights are surer and
    the toes or the feet agree (`facing_vote`); any split marks the reading doubtful (the report warns).

    The second reading costs a network pass. It is made only for a reading whose toes reach less than SURE_FACING
    forward, whose weights at an eighth of the samples (the quick look, `Predictor.entropy`, ~0.06 s) are not
    clearly surer (by QUICK_MARGIN) as it is, and whose weights are sure enough to say anything: mean entropy at
    the decoded vertices below FACING_ENTROPY (with the fourth weights the eval's posed knight, its leg kicked
    sideways, read at 1.26 and every cue pointed the wrong way; the fifth read it at 0.50, the cues still wrong, and
    turn it round), or the quick look surer turned round and sure there (below QUICK_UNSURE: posed characters facing
    away read above FACING_ENTROPY as often as not; `facing_cues_as_is`). On a big mesh it decodes the same
    vertices but blends weights to CHECK_POINTS of the rest only, and a turn it takes is read again in full.
    Skeletons without toes are left as they are."""
    s, pred = predictor.skeleton, reading.pred
    if (cues := facing_cues_as_is(reading, s, lambda: quick_look(reading, predictor))) is None:
        return None
    reach, rows, entropy, (as_is, half) = cues
    if half >= as_is + QUICK_MARGIN:
        return None
    M = transforms.about(HALF_TURN, unit_frame(reading.samples)[0])
    n = len(pred.weights)
    at = np.union1d(spread_subset(n, CHECK_POINTS), rows)                   # (P,) sorted; all points when few
    back = reading.read_turned(M, predictor, around=True, at=None if len(at) == n else at)
    turn, doubt = facing_vote(reach, toe_reach(back.pred, back.character.points[at], s),
                              entropy, mean_entropy(back.pred.weights[np.searchsorted(at, rows)]),
                              foot_reach(pred, reading.samples, s), foot_reach(back.pred, back.samples, s),
                              as_filed=reading.angle == 0)
    if not (turn or doubt):
        return None
    if turn and len(at) < n:
        back = reading.read_turned(M, predictor, around=True)               # kept: weights at every point
    return replace(back if turn else reading, facing_doubt=doubt)


def facing_vote(toes: float, toes_back: float, entropy: float, entropy_back: float, feet: float,
                feet_back: float, as_filed: bool = True) -> tuple[bool, bool]:
    """(turn round, warn) from the three cues, each read as it is and turned half round ("back"): toe reach
    (`toe_reach`), weight entropy, foot reach (`foot_reach`). The toes (feet) vote for the turn where they reach
    further forward turned round and at least TOE_FORWARD (FOOT_FORWARD) forward: the dev set's cyberpunk character
    reads with its toes and feet level with its ankles both ways round (toes -0.013 and 0.009, feet -0.004 and 0.000
    with the sixth weights), which says nothing of the facing. Warn wherever the three split. A character
    ``as_filed`` (standing as its file has it, not turned by the search) turns only where all three vote for it:
    most files face +Z (glTF's, Mixamo's and Blender's exports; VRM 0.x's -Z is the reader's), so a split is read as
    facing +Z (on strongly posed held-out synthetic characters, docs/rigging.md step 4, split turns were wrong 7
    times for every 10 right). One the search stood up or turned has no such prior: it turns where the weights are
    surer and the toes or the feet agree."""
    toes, feet = toes_back > max(toes, TOE_FORWARD), feet_back > max(feet, FOOT_FORWARD)
    surer = entropy_back < entropy
    turn = (toes and feet) if as_filed else (toes or feet)
    return surer and turn, len({toes, feet, surer}) > 1


def facing_turn(character: Mesh | Splats) -> np.ndarray:
    """(4, 4) the turn that makes the character face +Z as the network was trained: a half turn about the up axis
    through its centre for a file whose convention is to face -Z (VRM 0.x), else the identity."""
    if character.frame.facing == "+Z":
        return np.eye(4)
    return transforms.about(HALF_TURN, unit_frame(character.points)[0])


def with_up(character: Mesh | Splats, up: str) -> Mesh | Splats:
    """The character as read from a file whose up axis is ``up`` ("Y" or "Z": the user's word, `rig --up`, over the
    reader's, `io.Frame.up`): turned from the reader's Y-up into that one's, its frame saying so, so that outputs
    that go back to the file's axes (splat PLYs) do."""
    if up == character.frame.up:
        return character
    M = axis_to_y_up(up) @ np.linalg.inv(axis_to_y_up(character.frame.up))
    return replace(turned(character, M), frame=replace(character.frame, up=up))


def turned(character: Mesh | Splats, M: np.ndarray) -> Mesh | Splats:
    """A copy of the character moved by the rigid transform M (4, 4): points, normals and splat orientations."""
    R = M[:3, :3]
    turn = lambda n: None if n is None else n @ R.T
    if isinstance(character, Splats):
        rotations = None if character.rotations is None else quat_multiply(matrix_to_quat(R)[None], character.rotations)
        return replace(character, positions=transforms.apply(M, character.positions), rotations=rotations,
                       normals=turn(character.normals))
    return replace(character, vertices=transforms.apply(M, character.vertices), normals=turn(character.normals))
