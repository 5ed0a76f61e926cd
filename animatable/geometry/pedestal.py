"""The base a character stands on — a plinth, a disc, a ground quad, a capture's floor — found by its top: on a
mesh a wide, flat, upward-facing surface near the bottom that runs under the character's middle (`pedestal`), on
splats and point clouds a wide thin layer there (`point_pedestal`); in both, what stands on it must stand (a figure
lying down has no base). The rig reads the character without it and binds it to a joint of its own, which no motion
moves (`rigging.surest_rig`)."""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from .clusters import grid_clusters
from .sampling import face_areas, face_normals

TOP_AREA = 0.05     # the top covers at least this many squared heights (two soles: ~0.02, an r = 0.13 disc: 0.05)
MAX_HEIGHT = 0.25   # and lies in the bottom quarter of the height
FLAT = 0.95         # faces whose normal's y is above this face straight up
LEVEL = 0.005       # the top's height is read in bins of this share of the height; within it of the top is on it
TOP_PIECE = 0.1     # a piece holding less of the top's area than this is not part of it
UNDER = 0.03        # the top reaches within this share of the height of the point under the character's middle
STANDS = 0.4        # what stands on a base is at least this many times as tall as it is wide (a T-pose: ~1); a
                    # figure lying down is not (its back would read as a floor under it)
WELD = 1e-6         # vertices this close (share of the height) are one for finding connected pieces (flat shading
                    # and UV seams split a surface into faces that share no vertex)


def pedestal(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(V,) bool, the vertices of the base a Y-up mesh stands on (none found: all False). The base's own pieces go
    whole; where the base and the character are one surface, what lies below the top and the top itself."""
    none = np.zeros(len(vertices), bool)
    y = vertices[:, 1]
    height = float(np.ptp(y)) if len(y) else 0.0
    if not len(faces) or height <= 0:
        return none
    top, on_top = top_level(vertices, faces, height)
    if top is None:
        return none
    piece = welded_pieces(vertices, faces, height)
    highest, lowest = np.full(piece.max() + 1, -np.inf), np.full(piece.max() + 1, np.inf)
    np.maximum.at(highest, piece, y)
    np.minimum.at(lowest, piece, y)
    tol = LEVEL * height
    # the top is the pieces that hold a tenth of its area or more, not a small flipped face of a sole resting there
    share = np.bincount(piece[faces[on_top, 0]], face_areas(vertices, faces[on_top]), minlength=len(highest))
    on_top[on_top] = share[piece[faces[on_top, 0]]] >= TOP_PIECE * share.sum()
    touching = np.zeros(len(vertices), bool)
    touching[faces[on_top].ravel()] = True
    holds_top = np.isin(piece, np.unique(piece[touching]))
    # pieces wholly at or under the top that reach below it or hold it (not a flat sole resting on it)
    whole = (highest[piece] <= top + tol) & ((lowest[piece] < top - tol) | holds_top)
    fused = holds_top & ~whole                                              # the top's piece reaches above it
    return whole | (fused & ((y < top - tol / 10) | (touching & (y <= top + tol))))   # a remeshed rim sits just under it


def top_level(vertices: np.ndarray, faces: np.ndarray, height: float) -> tuple[float | None, np.ndarray]:
    """The height of a base's top (None: no base) and (F,) bool, the faces of that top: the level in the bottom
    MAX_HEIGHT where upward faces cover TOP_AREA · height², reaching under the middle of what stands above it."""
    on_top = np.zeros(len(faces), bool)
    floor = vertices[:, 1].min()
    rise = vertices[:, 1][faces].mean(1) - floor                           # (F,) face centres above the floor
    low = np.flatnonzero(rise <= MAX_HEIGHT * height)                       # only these can be a base's top
    normals, areas = face_normals(vertices, faces[low])
    up = (normals[:, 1] > FLAT) & (areas > 0)
    low, areas = low[up], areas[up]
    if not len(low):
        return None, on_top
    level = np.maximum(np.floor(rise[low] / (LEVEL * height)), 0).astype(np.int64)  # 3 corners' mean can round under 0
    area = np.bincount(level, areas)
    pair = area + np.r_[area[1:], 0.0]                                      # a flat top straddling two bins
    j = int(np.argmax(pair))
    if pair[j] < TOP_AREA * height ** 2:
        return None, on_top
    at = (level == j) | (level == j + 1)
    top = floor + float(np.average(rise[low[at]], weights=areas[at]))
    above = vertices[vertices[:, 1] > top + LEVEL * height]
    if not standing(above, top):
        return None, on_top
    middle = np.median(above[:, [0, 2]], axis=0)                            # (2,) under the body's middle
    tri = vertices[faces[low[at]]][:, :, [0, 2]]                            # (T, 3, 2) the top seen from above
    if not (covers(tri, middle).any() or np.linalg.norm(tri - middle, axis=2).min() <= UNDER * height):
        return None, on_top                                                 # flat tops of two feet, not a base
    on_top[low[at]] = True
    return top, on_top


def covers(triangles: np.ndarray, point: np.ndarray) -> np.ndarray:
    """(T,) bool, the 2-D triangles (T, 3, 2) that hold ``point`` (2,): on the same side of all three edges."""
    edge = np.roll(triangles, -1, axis=1) - triangles                       # (T, 3, 2)
    to = point - triangles
    side = edge[..., 0] * to[..., 1] - edge[..., 1] * to[..., 0]            # (T, 3) cross products
    return (side >= 0).all(1) | (side <= 0).all(1)


def welded_pieces(vertices: np.ndarray, faces: np.ndarray, height: float) -> np.ndarray:
    """(V,) the connected piece of every vertex, vertices at one place counted as one."""
    weld = grid_clusters(vertices, WELD * height)[0]
    a, b = weld[faces].T[[0, 1, 2]], weld[faces].T[[1, 2, 0]]
    n = weld.max() + 1
    graph = coo_matrix((np.ones(a.size), (a.ravel(), b.ravel())), shape=(n, n))
    return connected_components(graph, directed=False)[1][weld]


CELL = 0.02         # splats and point clouds: the ground seen from above on a grid of this share of the height
NOISE = 0.015       # a capture's ground scatters up to this share of the height above its top, away from the feet
FEET = 0.06         # what stands on the ground up to this share of the height above it (and above NOISE) is its feet
WIDER = 1.2         # and the ground's top reaches this many times as wide (a head's flat top is as wide as the head)
FEET_MARGIN = 1     # the ground under the feet is kept this many squares beyond their footprint (soles jut out)


def point_pedestal(points: np.ndarray) -> np.ndarray:
    """(N,) bool, the ground or base under a Y-up splat capture or point cloud (none found: all False). Its top is
    the highest thin layer in the bottom MAX_HEIGHT whose footprint covers TOP_AREA · height² and comes within UNDER
    of the point under the body's middle (a wall's ring or two soles do not), where what is above it is `standing`
    and the layer reaches WIDER than the feet (what stands between NOISE and FEET above the top). The base is what
    lies under that top or scatters up to NOISE above it, less the soles: what lies within 2 · NOISE under the top
    over the feet's footprint grown by FEET_MARGIN squares."""
    y = points[:, 1]
    height = float(np.ptp(y)) if len(y) else 0.0
    none = np.zeros(len(points), bool)
    if height <= 0:
        return none
    level = np.maximum(np.floor((y - y.min()) / (LEVEL * height)), 0).astype(np.int64)
    n = int(MAX_HEIGHT / LEVEL)
    low = level < n
    cell = footprint_cells(points, CELL * height)
    levels = np.unique(np.stack([level[low], cell[low]]), axis=1)[0]       # each (level, square) once
    area = np.bincount(levels, minlength=n) * CELL ** 2                     # (n,) footprint per level, height²
    middle = np.median(points[~low][:, [0, 2]], axis=0)                     # (2,) under the body's middle
    near = np.full(n, np.inf)
    np.minimum.at(near, level[low], np.linalg.norm(points[low][:, [0, 2]] - middle, axis=1))
    pair = lambda a, f: f(a, np.r_[a[1:], a[-1]])                           # a layer straddling two levels
    flat = (pair(area, np.maximum) >= TOP_AREA) & (pair(near, np.minimum) <= UNDER * height)
    if not flat.any():
        return none
    top = y.min() + (np.flatnonzero(flat)[-1] + 2) * LEVEL * height
    if not standing(points[y > top + NOISE * height], top):
        return none
    feet = (y > top + NOISE * height) & (y <= top + FEET * height)         # above the ground's scatter
    at_top = (y >= top - 2 * NOISE * height) & (y <= top + NOISE * height)
    if not feet.any() or span(points[at_top]) < WIDER * span(points[feet]):
        return none                                                         # the flat top of a head stood on
    soles = at_top & np.isin(cell, grown(cell[feet], FEET_MARGIN))
    return (y <= top + NOISE * height) & ~soles


def span(points: np.ndarray) -> float:
    """The wider of the points' (N, 3) X and Z spans, from the 2nd to the 98th percentile (strays left out)."""
    lo, hi = np.percentile(points[:, [0, 2]], [2, 98], axis=0)
    return float((hi - lo).max())


def standing(points: np.ndarray, top: float) -> bool:
    """Whether the points (N, 3) above a base's top, at height ``top``, stand up on it: reaching at least STANDS
    times as high above it as they reach wide along X or Z (`span`)."""
    return len(points) > 0 and points[:, 1].max() - top >= STANDS * span(points)


def footprint_cells(points: np.ndarray, size: float) -> np.ndarray:
    """(N,) int64, the square of side ``size`` on the ground (XZ) each point lies over, one integer per square."""
    g = np.floor(points[:, [0, 2]] / size).astype(np.int64) + 2 ** 31
    return g[:, 0] << 32 | g[:, 1]


def grown(cells: np.ndarray, r: int) -> np.ndarray:
    """The `footprint_cells` ``cells`` and their neighbours up to ``r`` squares away, each once."""
    step = np.array([(dx << 32) + dz for dx in range(-r, r + 1) for dz in range(-r, r + 1)], np.int64)
    return np.unique(np.unique(cells)[:, None] + step)
