"""Inside tests against a triangle mesh by the generalised winding number (libigl): ~1 inside, ~0 outside, and
unlike ray parity it holds inside parts that overlap or are left open, which is what real assets are (of the joints
the network reads in the dev set's cyberpunk character, whose parts overlap, ray parity put 55 % inside, the
winding number 82 %)."""

from __future__ import annotations

import numpy as np


def winding_numbers(points: np.ndarray, faces: np.ndarray, probes: np.ndarray) -> np.ndarray:
    """(P,) generalised winding number of each probe (P, 3) about the mesh: ~1 inside (-1 where faces point in), ~0
    outside, between near holes; libigl's fast (Barnes-Hut) approximation, ~0.1 s per 100k faces on 2 CPU cores."""
    import igl

    return igl.fast_winding_number(np.asarray(points, np.float64), np.asarray(faces, np.int64),
                                   np.asarray(probes, np.float64))


def inside_mesh(points: np.ndarray, faces: np.ndarray, probes: np.ndarray) -> np.ndarray:
    """(P,) bool, probes inside the mesh: winding number at least ½ either way round."""
    return np.abs(winding_numbers(points, faces, probes)) >= 0.5
