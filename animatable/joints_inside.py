"""Joints the network read outside the mesh, put back inside it, where a rig's joints lie (generalised winding
number below ½, which holds for open and overlapping parts; benchmarks/joints_inside.py measures both rules).

The pelvis: on characters built of separate parts (robots, armour, toys) the network can read the hips, and with them
the thighs' heads, in the empty gap between the torso and the legs, where no rig puts them: the pelvis it has learnt
lies between the legs' tops, and on such a body that is air (the dev set's robot and cyberpunk character, 6-8 % of
their height low). Where the hips joint lies outside, it rises along the body's axis (hips to neck) to the first
point inside, at most MAX_LIFT of the height; a thigh's head that lies outside rises the same way, but no further
than the hips rose, so the pelvis moves as one and a thigh never climbs into the torso alone.

The fingers: the dev set's artists put 1,208 of its 1,212 finger joints inside the mesh; the network read 31 % of
them outside (rest and posed inputs, three pose seeds), twice as far off the truth as the others (4.0 against 2.1 %
of the height). Each one outside moves to the middle of the finger where it is nearest
(`geometry.inside.centred_inside`, chords up to FINGER_DEPTH of the height). Body joints moved alike came out worse
(3.19 -> 3.24 % at rest, a development script): a limb's or the torso's joint read outside is misread by more than
its nearest skin can mend."""

from __future__ import annotations

import numpy as np

from .geometry.clusters import clustered
from .geometry.inside import centred_inside, faces_about, inside_mesh
from .skeleton import Skeleton

MAX_LIFT = 0.15     # the farthest the hips rise, as a share of the body's length along its axis
STEPS = 61          # probes along each joint's path up (a step of 0.25 % of the height)
HIPS, NECK, THIGHS = "Hips", "Neck", ("LeftUpLeg", "RightUpLeg")
FINGER_DEPTH = 0.03 # a finger's chord is at most this share of the height (0.015 and 0.05 read the same)
PELVIS_REACH = 0.25 # the pelvis's tests take the faces within this share of the height of its probes' box ...
PELVIS_FACES = 100_000  # ... clustered to at most this many faces (`geometry.clusters.clustered`): a torso's gaps
                        # are far wider than the grid's cells, and a 1M-face mesh costs what a 100k-face one does
HAND_REACH = 0.08   # each hand's tests take the faces within this share of the height of its finger joints' box


def joints_inside(heads: np.ndarray, skeleton: Skeleton, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(K, 3) heads with the pelvis lifted (`lifted_pelvis`) and the finger joints centred (`centred_fingers`) where
    they lie outside the mesh (vertices (V, 3), faces (F, 3))."""
    return centred_fingers(lifted_pelvis(heads, skeleton, vertices, faces), skeleton, vertices, faces)


def lifted_pelvis(heads: np.ndarray, skeleton: Skeleton, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(K, 3) heads with the hips and thighs that lie outside the mesh (vertices (V, 3), faces (F, 3)) raised into
    it; the other joints, and skeletons without these bones, unchanged."""
    bare = {n: k for k, n in enumerate(skeleton.bare_names)}
    if not {HIPS, NECK, *THIGHS} <= bare.keys():
        return heads
    rows = [bare[HIPS]] + [bare[t] for t in THIGHS]
    axis = heads[bare[NECK]] - heads[bare[HIPS]]
    axis = axis / max(np.linalg.norm(axis), 1e-12)
    height = np.ptp(vertices @ axis)                                         # the body's length along its axis
    t = np.linspace(0.0, MAX_LIFT * height, STEPS)                           # (S,) distances up the axis
    probes = heads[rows][:, None] + t[None, :, None] * axis                  # (3, S, 3)
    near = faces[faces_about(vertices, faces, probes.reshape(-1, 3), PELVIS_REACH * height)]
    part = clustered(vertices, near, PELVIS_FACES) if len(near) > PELVIS_FACES else (vertices, near)
    inside = inside_mesh(*part, probes.reshape(-1, 3)).reshape(len(rows), STEPS)
    rise = np.where(~inside[:, 0] & inside.any(1), t[inside.argmax(1)], 0.0)  # (3,) to the first probe inside
    rise[1:] = np.where(rise[1:] <= rise[0], rise[1:], 0.0)                  # thighs no further than the hips
    out = heads.copy()
    out[rows] += rise[:, None] * axis
    return out


def centred_fingers(heads: np.ndarray, skeleton: Skeleton, vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(K, 3) heads with each finger joint outside the mesh moved to the middle of the finger nearest it. Each hand
    is tested on the faces in the box about its joints grown by HAND_REACH of the height: the mesh cut off beyond
    subtends too small an angle there to move a winding number across ½ (`faces_about`)."""
    out = heads.copy()
    height = np.ptp(vertices[:, 1])
    for hand in skeleton.hands:
        fingers = hand[skeleton.fingers[hand]]
        if not len(fingers):
            continue
        near = faces_about(vertices, faces, heads[fingers], HAND_REACH * height)
        out[fingers] = centred_inside(vertices, faces[near], heads[fingers], FINGER_DEPTH * height)[0]
    return out
