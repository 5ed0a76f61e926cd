"""New real characters from the rigged ones: a body with another character's head, arms or legs grafted on at the
joint where the part starts (neck, shoulders, hips), each part keeping its own rig's joints and weights. Six real
characters give dozens of combinations, so a network that learns real rigs' conventions from them cannot learn the
six characters whole."""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ..geometry.clusters import kept_faces
from .bodies import Body

# Each part: the bones it starts at (one per side); a part is the bones below them with the vertices they move most.
PARTS = {"head": ("mixamorig:Neck",), "arms": ("mixamorig:LeftArm", "mixamorig:RightArm"),
         "legs": ("mixamorig:LeftUpLeg", "mixamorig:RightUpLeg")}

SEAM = 0.1  # the body keeps its vertices the part moves less than 1 - SEAM, the donor gives those it moves more than
            # SEAM: the two overlap at the seam (as a game character's pieces do) rather than leave a gap


def part_length(body: Body, bones: np.ndarray) -> float:
    """How far the part reaches from its root's head: the farthest of its bones' heads and tails."""
    root = body.heads[np.flatnonzero(bones)[0]]
    ends = np.concatenate([body.heads[bones], body.tails[bones]])
    return float(np.linalg.norm(ends - root, axis=1).max())


def height(body: Body) -> float:
    return float(np.ptp(body.vertices[:, 1]))


def grafted(body: Body, mask: np.ndarray, donor: Body, donor_mask: np.ndarray, part: str,
            rng: np.random.Generator) -> tuple[Body, np.ndarray]:
    """``body`` with ``donor``'s ``part`` (a key of PARTS) in place of its own, and the bone mask that goes with it:
    the donor's part is scaled somewhere between matching the part's length and matching the characters' heights
    (drawn), then moved so each side's root joint lands on the body's."""
    s = body.skeleton
    roots = [s.index(name) for name in PARTS[part]]
    sides = [s.subtree(r) for r in roots]                                  # (K,) bool per side
    bones = np.logical_or.reduce(sides)
    by_length = np.mean([part_length(body, b) / part_length(donor, b) for b in sides])
    by_height = height(body) / height(donor)
    scale = float(np.exp(np.log(by_length) + rng.random() * np.log(by_height / by_length)))

    own = body.weights[:, bones].sum(1) > 1 - SEAM                          # (V,) the body's part, dropped
    theirs = donor.weights[:, bones].sum(1) > SEAM                          # (V',) the donor's, grafted on
    side = np.argmax(np.stack([donor.weights[:, b].sum(1) for b in sides], 1), 1)  # (V',) which root moves each
    offset = np.stack([body.heads[r] - scale * donor.heads[r] for r in roots])     # (S, 3) per side

    vertices = np.concatenate([body.vertices[~own], scale * donor.vertices[theirs] + offset[side[theirs]]])
    weights = np.concatenate([body.weights[~own], donor.weights[theirs]])
    faces = np.concatenate([kept_faces(body.faces, ~own), kept_faces(donor.faces, theirs) + int((~own).sum())])
    heads, tails, new_mask = body.heads.copy(), body.tails.copy(), mask.copy()
    for b, t in zip(sides, offset):
        heads[b], tails[b] = scale * donor.heads[b] + t, scale * donor.tails[b] + t
        new_mask[b] = donor_mask[b]
    info = {**body.info, "grafted": [*body.info.get("grafted", []), (part, donor.info.get("source"), round(scale, 3))]}
    return replace(body, vertices=vertices, faces=faces, weights=weights, heads=heads, tails=tails, info=info), new_mask


def kitbashed(items: list[tuple[Body, np.ndarray]], rng: np.random.Generator) -> tuple[Body, np.ndarray]:
    """One of ``items`` (Body, bone mask) with one to three of its parts taken from the others, each part from a
    character drawn for it."""
    i = rng.integers(len(items))
    body, mask = items[i]
    others = [k for k in range(len(items)) if k != i]
    parts = [p for p in PARTS if rng.random() < 0.5] or [list(PARTS)[rng.integers(len(PARTS))]]
    for part in parts:
        donor, donor_mask = items[others[rng.integers(len(others))]]
        body, mask = grafted(body, mask, donor, donor_mask, part, rng)
    return body, mask
