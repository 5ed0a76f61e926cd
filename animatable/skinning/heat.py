"""Bone-heat skinning (Baran & Popovic 2007) made robust for messy meshes, multi-part assets, point clouds and splats.

For every bone b we solve ``(L + M H) w_b = M H p_b``: L a robust Laplacian (cotangent on meshes, tufted for
non-manifold input, point-cloud Laplacian without faces), M the lumped mass, H = 1/d^2 with d the distance to the
nearest *visible* bone (lengthened where the surface faces away from it), p_b = 1 where b is that bone. One sparse factorisation serves all bones. Parts that do not
share vertices (clothes, eyes, hair cards, UV seams) are coupled by edges to their nearest neighbours on other parts,
so weights flow between touching parts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import torch
from scipy.sparse.csgraph import connected_components
from scipy.spatial import cKDTree

from ..geometry.segments import closest_on_segments
from ..geometry.clusters import cluster_means, grown_clusters, nondegenerate, surface_cell
from ..geometry.inside import inside_mesh
from ..geometry.normals import point_normals, vertex_normals
from ..geometry.sampling import nearest_blend, spacing

SHARPNESS = 2.0  # exponent on the diffused weights; best mean error of 1, 1.5, 2, 3 on the dev set (benchmarks/)


@dataclass(frozen=True)
class HeatOptions:
    influences: int = 4                 # top-k joints kept per vertex (4 or 8)
    smooth: int = 0                     # extra Laplacian smoothing iterations on the weights
    symmetric: bool = False             # average each vertex with its mirror image (x about the skeleton's midline)
    max_points: int = 60_000            # above this many vertices, solve on a proxy and transfer back
    candidates: int = 4                 # nearest bones tested for visibility per vertex
    seed: int = 0


@dataclass(frozen=True)
class HeatResult:
    weights: np.ndarray                 # (V, K) float32, rows sum to 1, at most `influences` non-zeros
    warnings: tuple[str, ...]


def heat_weights(points: np.ndarray, faces: np.ndarray | None, heads: np.ndarray, tails: np.ndarray,
                 active: np.ndarray | None = None, mirror: np.ndarray | None = None,
                 options: HeatOptions = HeatOptions()) -> HeatResult:
    """Blend weights (V, K) for vertices or points (V, 3) (triangles (F, 3) or None) and bones heads/tails (K, 3).

    ``active`` (K,) bool marks bones that may take weight (end joints, helpers off); ``mirror`` (K,) int is the
    left/right partner of every bone, needed for ``options.symmetric``.
    """
    points = np.asarray(points, np.float64)
    K = len(heads)
    active = np.ones(K, bool) if active is None else np.asarray(active, bool)
    if not active.any():
        raise ValueError("no bone may take weight")
    warnings = _skeleton_warnings(heads, tails, active)
    faces = None if faces is None or len(faces) == 0 else np.asarray(faces, np.int64)
    welded, inverse = _welded(points)
    if faces is not None:
        faces = nondegenerate(inverse[faces])
    if options.symmetric and mirror is None:
        raise ValueError("symmetric weights need the bones' mirror partners")
    big = len(welded) > options.max_points
    # Huge inputs are solved on a proxy: a vertex-clustered mesh, or a random subset of a point cloud.
    pts, tri = (_proxy(welded, faces, options) if big else (welded, faces))
    if tri is not None:
        outside = _outside_fraction(pts, tri, 0.5 * (heads[active] + tails[active]))
        if outside > 0.3:
            warnings.append(f"{100 * outside:.0f}% of the bones lie outside the surface: is the skeleton placed in this mesh?")
    normals = vertex_normals(pts, tri) if tri is not None else None
    W, more = _solve(pts, tri, normals, heads, tails, active, options)
    if options.symmetric:
        W = _symmetrised(pts, W, heads, np.asarray(mirror))
    W = pruned(W, options.influences)
    if big:
        W = pruned(nearest_blend(pts, W, welded), options.influences)  # back to every vertex
    return HeatResult(weights=W[inverse], warnings=tuple(warnings + more))  # duplicates share their weights


def _solve(points, faces, normals, heads, tails, active, options):
    """Weights (N, K) on the solve points and warnings."""
    import robust_laplacian

    V = len(points)
    if faces is not None:
        L, M = robust_laplacian.mesh_laplacian(points, faces)
        L = L + _coupling(points, faces)
    else:
        L, M = robust_laplacian.point_cloud_laplacian(points, n_neighbors=min(30, V - 1))
    if normals is None:
        normals = point_normals(points)
    closest, dist = closest_on_segments_chunked(points, heads, tails)
    dist[:, ~active] = np.inf
    nearest = dist.argmin(1)
    # Orient normals away from the nearest bone: robust to flipped or inconsistent winding, and to splats.
    outward = points - closest[np.arange(V), nearest]
    normals = np.where(((outward * normals).sum(1) < 0)[:, None], -normals, normals)
    dist = facing_distances(points, normals, closest, dist)
    nearest = dist.argmin(1)
    nearest_ok, seen = _nearest_visible(points, normals, closest, dist, options.candidates)
    warnings = []
    # No heat where a nearer bone hides behind the surface (as Blender does): those weights come by diffusion.
    # Points that see no bone at all keep their nearest bone's heat (Blender would leave them unweighted).
    heated = ~seen | nearest_ok
    if (~seen).any():
        warnings.append(f"{(~seen).sum()} of {V} vertices ({100 * (~seen).mean():.1f}%) see no bone; they take their nearest bone")
    orphans = _unheated_parts(L, heated)
    if orphans.any():
        warnings.append(f"{orphans.sum()} of {V} vertices lie on parts no bone reaches; they take their nearest bone")
        heated |= orphans
    d = dist[np.arange(V), nearest]
    scale = np.ptp(points, axis=0).max()
    H = np.where(heated, 1.0 / np.maximum(d, 1e-4 * scale) ** 2, 0.0)       # (V,)
    mass = np.asarray(M.diagonal()).copy()
    mass = np.maximum(mass, 1e-8 * max(mass.mean(), 1e-30))
    P = (dist <= d[:, None] * (1 + 1e-4) + 1e-12 * scale).astype(np.float64)  # (V, K) equally near bones share
    P /= P.sum(1, keepdims=True)
    W = _solve_spd(L + sp.diags(mass * H), (mass * H)[:, None] * P)      # (V, K), one factorisation for all bones
    W = np.clip(W, 0.0, None) ** SHARPNESS                                  # heat spreads wider than artists paint
    W[:, ~active] = 0.0
    for _ in range(options.smooth):
        W = _smoothed(L, W)
    total = W.sum(1, keepdims=True)
    return np.where(total > 1e-12, W / np.where(total > 1e-12, total, 1.0), P), warnings


def facing_distances(points, normals, closest, dist) -> np.ndarray:
    """(N, K) distances to the bones, lengthened where the surface does not face away from the bone: divided by
    (1 + cos) / 2 of the angle between the outward normal and the bone-to-point direction (as Blender's bone heat).
    A crotch or armpit point then belongs to the limb it faces, not to a nearer bone behind it. Measured on the dev
    set: weight error 0.275 -> 0.241 (benchmarks/skinning_vs_blender.py)."""
    cos = np.einsum("nkc,nc->nk", points[:, None] - closest, normals) / np.maximum(dist, 1e-12)  # 0 where dist is inf
    return dist / (0.5 * (cos + 1.001))


def _solve_spd(A: sp.spmatrix, B: np.ndarray) -> np.ndarray:
    """X (N, K) with A X = B for a sparse symmetric positive definite A: one LDL^T factorisation (AMD ordering,
    QDLDL), then one cheap solve per non-zero column of B. SuperLU's ordering made this 50x slower at 50k points."""
    import qdldl

    solver = qdldl.Solver(sp.triu(A, format="csc"))
    X = np.zeros_like(B)
    for k in np.flatnonzero(np.abs(B).sum(0) > 0):
        X[:, k] = solver.solve(np.ascontiguousarray(B[:, k]))
    return X


def _welded(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique points (U, 3), merging coincident ones (within 1e-7 of the size: UV seams, flat shading), and the
    index (V,) of each input point among them."""
    tol = 1e-7 * max(np.ptp(points, axis=0).max(), 1e-12)
    _, first, inverse = np.unique(np.round(points / tol).astype(np.int64), axis=0, return_index=True, return_inverse=True)
    return points[first], inverse.ravel()


def closest_on_segments_chunked(points, heads, tails, chunk: int = 32768):
    """`closest_on_segments` in chunks: closest points (N, K, 3) and distances (N, K)."""
    parts = [closest_on_segments(points[s: s + chunk], heads, tails) for s in range(0, len(points), chunk)]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _nearest_visible(points, normals, closest, dist, candidates):
    """Per point (N,): whether its nearest bone is visible, and whether any of its ``candidates`` nearest bones is.

    The straight path from a surface point to a bone must stay inside the shape: at a few points along it, the
    nearest surface point's outward normal must face away from the path point (a vectorised inside test).
    """
    N = len(points)
    tree = cKDTree(points)
    gap = spacing(tree, points)
    ts = np.array([0.3, 0.55, 0.8])

    def visible(rows, bones):
        target = closest[rows, bones]                                       # (n, 3)
        path = points[rows, None] + ts[None, :, None] * (target - points[rows])[:, None]  # (n, T, 3)
        _, q = tree.query(path.reshape(-1, 3))
        side = ((path.reshape(-1, 3) - points[q]) * normals[q]).sum(1).reshape(len(rows), len(ts))
        return (side < gap).all(1) & np.isfinite(dist[rows, bones])

    rows = np.arange(N)
    nearest_ok = visible(rows, dist.argmin(1))
    seen = nearest_ok.copy()
    hidden = np.flatnonzero(~nearest_ok)                                    # usually few: try the next bones
    if len(hidden):
        order = np.argsort(dist[hidden], axis=1)[:, 1:candidates]
        for c in range(order.shape[1]):
            seen[hidden] |= visible(hidden, order[:, c])
    return nearest_ok, seen


def _unheated_parts(L, heated) -> np.ndarray:
    """(N,) bool: points on connected parts of the Laplacian's graph that hold no heated point."""
    n_parts, label = connected_components(L, directed=False)
    hot = np.zeros(n_parts, bool)
    hot[label[heated]] = True
    return ~hot[label]


def _coupling(points, faces, k: int = 3) -> sp.csr_matrix:
    """Graph Laplacian of edges joining each vertex to its nearest vertices on *other* connected parts, within a
    small radius: seams, duplicate vertices and touching parts exchange weight."""
    V = len(points)
    adj = sp.coo_matrix((np.ones(3 * len(faces)), (faces.ravel(), np.roll(faces, 1, axis=1).ravel())), shape=(V, V))
    n_parts, label = connected_components(adj, directed=False)
    if n_parts == 1:
        return sp.csr_matrix((V, V))
    tree = cKDTree(points)
    edge = np.linalg.norm(points[faces[:, 0]] - points[faces[:, 1]], axis=1)
    radius = 2.0 * np.median(edge) + 1e-12
    dist, idx = tree.query(points, k=min(k + 1, V), distance_upper_bound=radius)
    rows = np.repeat(np.arange(V), idx.shape[1])
    cols, d = idx.ravel(), dist.ravel()
    keep = np.isfinite(d) & (cols < V)
    rows, cols = rows[keep], cols[keep]
    keep = label[rows] != label[cols]
    rows, cols = rows[keep], cols[keep]
    W = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(V, V)).tocsr()
    W = ((W + W.T) > 0).astype(np.float64)
    return sp.diags(np.asarray(W.sum(1)).ravel()) - W


def _smoothed(L, W):
    """One step of neighbour averaging over the Laplacian's graph (off-diagonal entries as weights)."""
    A = -L.tocsr().copy()
    A.setdiag(0)
    A.data = np.clip(A.data, 0, None)
    A.eliminate_zeros()
    deg = np.asarray(A.sum(1)).ravel()
    avg = (A @ W) / np.where(deg > 0, deg, 1)[:, None]
    return np.where(deg[:, None] > 0, 0.5 * W + 0.5 * avg, W)


def _proxy(points, faces, options: HeatOptions):
    """A smaller stand-in (points (P, 3), faces (G, 3) or None) with about ``options.max_points`` points: vertices
    clustered on a grid (each cluster at its mean) for meshes, a seeded random subset for point clouds."""
    n = options.max_points
    if faces is None:
        rng = np.random.default_rng(options.seed)
        return points[np.sort(rng.choice(len(points), n, replace=False))], None
    cluster, counts = grown_clusters(points, surface_cell(points, faces, n), lambda _, counts: len(counts) <= n)
    small = np.unique(np.sort(nondegenerate(cluster[faces]), axis=1), axis=0)
    return cluster_means(points, cluster, counts), small


def _symmetrised(points, W, heads, mirror):
    """Average each point's weights with its mirror image's (bones swapped), where the mirror point exists."""
    mid = np.median(heads[:, 0][mirror == np.arange(len(mirror))]) if (mirror == np.arange(len(mirror))).any() else 0.0
    flipped = points * [-1, 1, 1] + [2 * mid, 0, 0]
    tree = cKDTree(points)
    dist, idx = tree.query(flipped)
    gap = spacing(tree, points)
    ok = dist < 2 * gap
    out = W.copy()
    out[ok] = 0.5 * (W[ok] + W[idx[ok]][:, mirror])
    return out


def pruned(W: np.ndarray, k: int, chunk: int = 1 << 20) -> np.ndarray:
    """(V, K) float32 weights keeping each row's k largest (exactly k), renormalised to sum to 1; in row chunks
    (torch's top-k, 4x numpy's argpartition at 0.5M vertices), so several million vertices stay within memory."""
    V, K = W.shape
    out = np.zeros((V, K), np.float32)
    for start in range(0, V, chunk):
        w = torch.as_tensor(np.ascontiguousarray(W[start: start + chunk], np.float32))
        top, keep = torch.topk(w, min(k, K), dim=1)                         # (v, k) the k largest and their columns
        total = top.sum(1, keepdim=True)
        out[start: start + chunk] = torch.zeros_like(w).scatter_(1, keep, top / torch.where(total > 0, total, 1)).numpy()
    return out


def _skeleton_warnings(heads, tails, active) -> list[str]:
    zero = (np.linalg.norm(tails - heads, axis=1) < 1e-9) & active
    return [f"{zero.sum()} bones have zero length; they act as points"] if zero.any() else []


def _outside_fraction(points: np.ndarray, faces: np.ndarray, probes: np.ndarray) -> float:
    """Fraction of probe points (P, 3) outside the mesh (winding number); 16 probes at most, spread evenly, since
    this only decides a warning."""
    probes = probes[np.linspace(0, len(probes) - 1, min(16, len(probes))).round().astype(int)]
    return float(1.0 - inside_mesh(points, faces, probes).mean())
