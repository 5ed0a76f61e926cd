"""Inside tests against a triangle mesh by the generalised winding number (libigl): ~1 inside, ~0 outside, and
unlike ray parity it holds inside parts that overlap or are left open, which is what real assets are (of the joints
the network reads in the dev set's cyberpunk character, whose parts overlap, ray parity put 55 % inside, the
winding number 82 %; a development script, thirty-first session)."""

from __future__ import annotations

import numpy as np


def winding_numbers(points: np.ndarray, faces: np.ndarray, probes: np.ndarray) -> np.ndarray:
    """(P,) generalised winding number of each probe (P, 3) about the mesh: ~1 inside (-1 where faces point in), ~0
    outside, between near holes; libigl's fast (Barnes-Hut) approximation, ~0.1 s per 100k faces on 2 CPU cores."""
    import igl

    if not len(faces) or not len(probes):                                    # (libigl crashes on empty input)
        return np.zeros(len(probes))
    return igl.fast_winding_number(np.asarray(points, np.float64), np.asarray(faces, np.int64),
                                   np.asarray(probes, np.float64))


def inside_mesh(points: np.ndarray, faces: np.ndarray, probes: np.ndarray) -> np.ndarray:
    """(P,) bool, probes inside the mesh: winding number at least ½ either way round."""
    return np.abs(winding_numbers(points, faces, probes)) >= 0.5


def centred_inside(points: np.ndarray, faces: np.ndarray, probes: np.ndarray, depth: float,
                   steps: int = 32) -> tuple[np.ndarray, np.ndarray]:
    """(P, 3) probes, each outside the mesh moved to the middle of the chord the mesh cuts on the line from it
    through its nearest surface point (at most ``depth`` long: the chord ends at the first of ``steps`` points along
    it that lies outside again), so that it sits in the middle of a thin part rather than on its skin; and (P,) bool,
    which moved (none on a mesh without faces)."""
    import igl

    points, probes = np.asarray(points, np.float64), np.asarray(probes, np.float64)
    out = ~inside_mesh(points, faces, probes) & (len(faces) > 0)             # no faces: no skin to go to
    moved = probes.copy()
    if not out.any():
        return moved, out
    _, _, skin = igl.point_mesh_squared_distance(probes[out], points, np.asarray(faces, np.int64))  # (n, 3)
    way = skin - probes[out]
    way /= np.maximum(np.linalg.norm(way, axis=1, keepdims=True), 1e-12)
    t = np.linspace(0.0, depth, steps + 1)[1:]                                # (S,) depths past the skin
    along = skin[:, None] + t[None, :, None] * way[:, None]                   # (n, S, 3)
    outside = ~inside_mesh(points, faces, along.reshape(-1, 3)).reshape(len(skin), steps)
    chord = np.where(outside.any(1), t[outside.argmax(1)], depth)             # (n,) where it leaves the mesh
    moved[out] = skin + 0.5 * chord[:, None] * way
    return moved, out


def faces_about(vertices: np.ndarray, faces: np.ndarray, points: np.ndarray, reach: float) -> np.ndarray:
    """(F,) bool, the faces with a corner in the box about ``points`` (P, 3) grown by ``reach``: the part of the mesh
    whose inside a test there needs (what is cut off beyond subtends a small angle: a winding number moves by its
    share of the sphere), so a 1M-face mesh costs what that part does."""
    lo, hi = points.min(0) - reach, points.max(0) + reach
    return np.all((vertices >= lo) & (vertices <= hi), axis=1)[faces].any(1)
