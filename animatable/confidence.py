"""How sure the rig is and whether the input is one humanoid standing up: per-bone confidence from the mirror
passes' disagreement, per region and for the whole body, and the stance checks behind the report's warnings."""

from __future__ import annotations

import numpy as np

from .io import Mesh
from .skeleton import Skeleton

SPREAD_SCALE = 0.03     # bone confidence = exp(-spread / (SPREAD_SCALE * height))
# Thresholds on region / whole-body confidence, set on the dev set (12 humanoids, 7 animals; docs/rigging.md):
REGION_UNSURE = 0.25    # a body region below this gets "uncertain"
BODY_UNSURE = 0.4       # the whole body below this: "check the result"
NOT_BIPED = 0.12        # below this (or below NOT_BIPED_INSIDE with most joints outside the mesh): not a biped. Was
                        # 0.15 until the tenth weights read the dev set's cyberpunk character (rigged at 4.3 %) at 0.146;
                        # the dev set's seven animals are all told apart by their depth as read (1.19-2.99 of the height)
NOT_BIPED_INSIDE = 0.3
LEGS_APART = 0.5        # knees or feet at least this share of the hips' side-to-side spread apart: two legs
MAX_DEPTH = 0.9         # a standing biped facing +Z is less deep (front to back) than this share of its height

REGIONS = {"left arm": ("LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand"),
           "right arm": ("RightShoulder", "RightArm", "RightForeArm", "RightHand"),
           "left leg": ("LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"),
           "right leg": ("RightUpLeg", "RightLeg", "RightFoot", "RightToeBase"),
           "spine and head": ("Hips", "Spine", "Spine1", "Spine2", "Neck", "Head")}


def stance_warnings(character, skeleton: Skeleton, heads: np.ndarray, spread: np.ndarray,
                    samples: np.ndarray) -> tuple[list[str], float, bool]:
    """(warnings that the input is not one humanoid standing up and facing +Z, the whole body's confidence, whether
    it reads as a biped at all) for predicted heads (K, 3) with the mirror passes' spread (K,)."""
    body = body_confidence(spread, samples, skeleton)
    warnings = shape_warnings(samples, heads, list(skeleton.bare_names))
    extent = np.ptp(samples, axis=0)
    biped = not (extent[2] > MAX_DEPTH * extent[1] or body < NOT_BIPED
                 or (body < NOT_BIPED_INSIDE and inside_share(character, heads, skeleton) < 0.3))
    if not biped:
        warnings.append(f"input does not look like a humanoid biped standing up and facing +Z (confidence {body:.2f}, "
                        f"depth {extent[2] / max(extent[1], 1e-12):.2f} of its height); the rig is likely wrong")
    return warnings, body, biped


def legs_apart(heads: np.ndarray, skeleton: Skeleton) -> bool:
    """Whether the knees or the feet of the heads (K, 3) stand at least LEGS_APART as far apart from side to side (X)
    as the hip joints: two legs. A shark stood on its tail reads its one tail as both legs (knees 0.36, feet 0.11 of
    the hips' spread; the dev set's humanoids at rest: 1.0-1.9 and 0.85-2.0)."""
    x = lambda side, bone: heads[skeleton.index(f"mixamorig:{side}{bone}"), 0]
    spread = lambda bone: abs(x("Left", bone) - x("Right", bone))
    hips = spread("UpLeg")
    return max(spread("Leg"), spread("Foot")) >= LEGS_APART * hips


def bone_confidence(spread: np.ndarray, samples: np.ndarray) -> np.ndarray:
    """(K,) per-bone confidence from the mirror passes' disagreement, relative to the samples' height."""
    return np.exp(-spread / (SPREAD_SCALE * (float(np.ptp(samples[:, 1])) or 1.0)))


def region_confidence(confidence: np.ndarray, skeleton: Skeleton) -> dict[str, float]:
    """Mean confidence of each body region (`REGIONS`) and of each hand's fingers."""
    short = skeleton.bare_names
    regions = {r: float(np.mean([confidence[short.index(b)] for b in members if b in short])) for r, members in REGIONS.items()}
    for side in ("Left", "Right"):
        fingers = [k for k, n in enumerate(short) if skeleton.fingers[k] and n.startswith(side)]
        if fingers:
            regions[f"{side.lower()} fingers"] = float(confidence[fingers].mean())
    return regions


def whole_body(regions: dict[str, float]) -> float:
    """The whole body's confidence: the mean of the non-finger regions'."""
    return float(np.mean([c for r, c in regions.items() if "fingers" not in r]))


def weakest_region(spread: np.ndarray, samples: np.ndarray, skeleton: Skeleton) -> float:
    """The least sure body region's confidence (fingers apart) from the mirror passes' disagreement (K,)."""
    regions = region_confidence(bone_confidence(spread, samples), skeleton)
    return min(c for r, c in regions.items() if "fingers" not in r)


def body_confidence(spread: np.ndarray, samples: np.ndarray, skeleton: Skeleton) -> float:
    """The whole body's confidence from the mirror passes' disagreement (K,)."""
    return whole_body(region_confidence(bone_confidence(spread, samples), skeleton))


def inside_share(character, heads: np.ndarray, skeleton: Skeleton) -> float:
    """Share of the body (non-finger) joints inside a mesh (winding number); 1 for splats and point clouds."""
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
