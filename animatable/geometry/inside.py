"""Inside tests against a triangle mesh: by ray parity, vectorised over probes and triangles (no spatial index:
triangles out of a ray's way are culled by their extent across it), and by the generalised winding number
(libigl), which also holds inside parts that overlap or are left open."""

from __future__ import annotations

import numpy as np

_DIRECTIONS = np.array([[0.5773, 0.5774, 0.5775], [-0.6, 0.64, -0.48], [0.28, -0.96, 0.0]])  # generic, not axis-aligned


def ray_hits(origins: np.ndarray, direction: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """(P,) how many triangles (F, 3, 3) the ray from each origin (P, 3) along the unit ``direction`` (3,) crosses:
    triangles whose extent across the ray misses the origin are culled, Moller-Trumbore runs on the rest."""
    a = np.cross(direction, [1.0, 0.0, 0.0] if abs(direction[0]) < 0.9 else [0.0, 1.0, 0.0])
    a /= np.linalg.norm(a)
    across = np.stack([a, np.cross(direction, a)], 1)                       # (3, 2) plane normal to the ray
    t2, o2 = tri @ across, origins @ across                                 # (F, 3, 2), (P, 2)
    lo, hi = t2.min(1), t2.max(1)                                           # (F, 2)
    near = ((lo[None] <= o2[:, None]) & (hi[None] >= o2[:, None])).all(-1)  # (P, F) candidate pairs
    pi, fi = np.nonzero(near)
    e1, e2 = tri[fi, 1] - tri[fi, 0], tri[fi, 2] - tri[fi, 0]              # (n, 3)
    p = np.cross(direction, e2)
    det = np.einsum("nc,nc->n", e1, p)
    ok = np.abs(det) > 1e-14
    inv = np.where(ok, 1.0 / np.where(ok, det, 1.0), 0.0)
    s = origins[pi] - tri[fi, 0]
    u = np.einsum("nc,nc->n", s, p) * inv
    q = np.cross(s, e1)
    v = (q @ direction) * inv
    t = np.einsum("nc,nc->n", q, e2) * inv
    hit = ok & (u >= 0) & (v >= 0) & (u + v <= 1) & (t > 0)
    return np.bincount(pi[hit], minlength=len(origins))


def winding_numbers(points: np.ndarray, faces: np.ndarray, probes: np.ndarray) -> np.ndarray:
    """(P,) generalised winding number of each probe (P, 3) about the mesh: ~1 inside (-1 where faces point in), ~0
    outside, between near holes; libigl's fast (Barnes-Hut) approximation, ~0.1 s per 100k faces on 2 CPU cores."""
    import igl

    return igl.fast_winding_number(np.asarray(points, np.float64), np.asarray(faces, np.int64),
                                   np.asarray(probes, np.float64))


def inside_mesh(points: np.ndarray, faces: np.ndarray, probes: np.ndarray) -> np.ndarray:
    """(P,) bool, probes inside the mesh: odd crossings along a majority of three generic directions (the third
    cast only where the first two disagree). Approximate for open or self-intersecting meshes, which is what real
    assets are."""
    tri = points[faces]
    chunk = max(1, int(2e7 // max(len(faces), 1)))                         # keeps (chunk, F) masks near 20 MB
    directions = _DIRECTIONS / np.linalg.norm(_DIRECTIONS, axis=1, keepdims=True)

    def odd(d, at):
        return np.concatenate([ray_hits(at[s: s + chunk], d, tri) % 2 for s in range(0, len(at), chunk)] or [np.zeros(0, int)])

    votes = odd(directions[0], probes) + odd(directions[1], probes)
    split = np.flatnonzero(votes == 1)
    votes[split] += odd(directions[2], probes[split])
    return votes >= 2
