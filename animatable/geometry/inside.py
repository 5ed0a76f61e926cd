"""Inside tests against a triangle mesh by ray parity, vectorised over probes and triangles (no spatial index)."""

from __future__ import annotations

import numpy as np

_DIRECTIONS = np.array([[0.5773, 0.5774, 0.5775], [-0.6, 0.64, -0.48], [0.28, -0.96, 0.0]])  # generic, not axis-aligned


def ray_hits(origins: np.ndarray, direction: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(P,) how many triangles (F, 3, 3) the ray from each origin (P, 3) along ``direction`` (3,) crosses
    (Moller-Trumbore, all pairs at once; fine for a few hundred probes)."""
    e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]                  # (F, 3)
    p = np.cross(direction, e2)                                             # (F, 3)
    det = (e1 * p).sum(1)                                                   # (F,)
    ok = np.abs(det) > 1e-14
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = origins[:, None, :] - tri[None, :, 0]                               # (P, F, 3)
    u = (s * p[None]).sum(-1) * inv                                         # (P, F)
    q = np.cross(s, e1[None])                                               # (P, F, 3)
    v = (q @ direction) * inv
    t = (q * e2[None]).sum(-1) * inv
    return (ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)).sum(1)


def inside_mesh(points: np.ndarray, faces: np.ndarray, probes: np.ndarray) -> np.ndarray:
    """(P,) bool, probes inside the mesh: odd crossings along a majority of three generic directions.
    Approximate for open or self-intersecting meshes, which is what real assets are."""
    tri = points[faces]
    chunk = max(1, int(2e7 // max(len(faces), 1)))                         # keeps (chunk, F, 3) arrays near 500 MB
    votes = np.zeros(len(probes), int)
    for d in _DIRECTIONS / np.linalg.norm(_DIRECTIONS, axis=1, keepdims=True):
        for start in range(0, len(probes), chunk):
            votes[start: start + chunk] += ray_hits(probes[start: start + chunk], d, tri) % 2
    return votes >= 2
