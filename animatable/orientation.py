"""Which way is up and which way the character faces: the network reads a character standing on +Y and facing +Z,
so files that come otherwise (VRM 0.x by its spec, Z-up exports, characters lying down, upside down or facing away)
are turned that way before rigging and the rig is turned back (`rigging.rig_character`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from .confidence import BODY_UNSURE, body_confidence, stance_warnings
from .data.batches import unit_frame
from .geometry import transforms
from .geometry.rotations import QUARTER_TURNS, matrix_to_quat, quat_multiply, rotation_angle
from .io import Mesh, Splats
from .predict import Prediction, Predictor, mean_entropy
from .skeleton import Skeleton

TURN_MARGIN = 0.15      # a turn must lower the mean weight entropy by this much (nats) to be taken
UP_TURNS = QUARTER_TURNS[QUARTER_TURNS[:, 1, 1] < 0.5]  # (20, 3, 3) the quarter turns that move the up axis; the
                        # four about it are not searched: the weights' entropy barely tells a character facing away
                        # from one facing +Z (25 upright characters: 0.02-0.5 nats, once the wrong way); the toes do
                        # (`turned_around`)
SURE_FACING = 0.075     # toes reaching this far forward (share of the height) beyond the ankles: facing +Z, no check
FACING_MARGIN = 0.04    # the half-turned reading's toes must reach this much further forward to be taken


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
    up_pred = predictor(up_samples, up_normals, up.points)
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
    reach = toe_reach(pred, character.points, s)
    if reach >= SURE_FACING or body_confidence(pred.spread, samples, s) < BODY_UNSURE:
        return None
    R = np.diag([-1.0, 1.0, -1.0])
    M = transforms.about(R, unit_frame(samples)[0])
    back, back_samples, back_normals = turned(character, M), transforms.apply(M, samples), normals @ R.T
    back_pred = predictor(back_samples, back_normals, back.points)
    further = toe_reach(back_pred, back.points, s) >= reach + FACING_MARGIN
    if not further or mean_entropy(back_pred.weights) >= mean_entropy(pred.weights):
        return None
    return M, back, back_samples, back_normals, back_pred


def facing_turn(character: Mesh | Splats) -> np.ndarray:
    """(4, 4) the turn that makes the character face +Z as the network was trained: a half turn about the up axis
    through its centre for a file whose convention is to face -Z (VRM 0.x), else the identity."""
    if character.frame.facing == "+Z":
        return np.eye(4)
    return transforms.about(np.diag([-1.0, 1.0, -1.0]), unit_frame(character.points)[0])


def turned(character: Mesh | Splats, M: np.ndarray) -> Mesh | Splats:
    """A copy of the character moved by the rigid transform M (4, 4): points, normals and splat orientations."""
    R = M[:3, :3]
    turn = lambda n: None if n is None else n @ R.T
    if isinstance(character, Splats):
        rotations = None if character.rotations is None else quat_multiply(matrix_to_quat(R)[None], character.rotations)
        return replace(character, positions=transforms.apply(M, character.positions), rotations=rotations,
                       normals=turn(character.normals))
    return replace(character, vertices=transforms.apply(M, character.vertices), normals=turn(character.normals))
