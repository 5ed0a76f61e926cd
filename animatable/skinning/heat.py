"""Bone-heat skinning (Baran & Popovic 2007) made robust for messy meshes, multi-part assets, point clouds and splats.

For every bone b we solve ``(L + M H) w_b = M H p_b``: L a robust Laplacian (cotangent on meshes, tufted for
non-manifold input, point-cloud Laplacian without faces), M the lumped mass, H = 1/d^2 with d the distance to the
nearest *visible* bone, p_b = 1 where b is that bone. One sparse factorisation serves all bones. Parts that do not
share vertices (clothes, eyes, hair cards, UV seams) are coupled by edges to their nearest neighbours on other parts,
so weights flow between touching parts.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components
from scipy.sparse.linalg import splu
from scipy.spatial import cKDTree

from ..geometry.segments import closest_on_segments
from ..geometry.normals import point_normals, vertex_normals


@dataclass(frozen=True)
class HeatOptions:
    influences: int = 4                 # top-k joints kept per vertex (4 or 8)
    smooth: int = 0                     # extra Laplacian smoothing iterations on the weights
    symmetric: bool = False             # average each vertex with its mirror image (x about the skeleton's midline)
    max_points: int = 150_000           # above this many vertices, solve on surface samples and transfer back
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
    if len(points) > options.max_points:
        solve_pts, solve_faces, solve_normals = _surface_samples(points, faces, options.max_points, options.seed), None, None
    else:
        solve_pts, solve_faces = points, faces
        solve_normals = vertex_normals(points, faces) if faces is not None else None
    W, more = _solve(solve_pts, solve_faces, solve_normals, heads, tails, active, options)
    warnings += more
    if solve_pts is not points:
        W = _transfer(solve_pts, W, points)
    if options.symmetric:
        if mirror is None:
            raise ValueError("symmetric weights need the bones' mirror partners")
        W = _symmetrised(points, W, heads, np.asarray(mirror))
    return HeatResult(weights=pruned(W, options.influences), warnings=tuple(warnings))


def _solve(points, faces, normals, heads, tails, active, options):
    """Weights (N, K) on the solve points and warnings."""
    import robust_laplacian

    V, K = len(points), len(heads)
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
    visible_bone, seen = _nearest_visible(points, normals, closest, dist, options.candidates)
    warnings = []
    middles = 0.5 * (heads[active] + tails[active])
    outside = _outside_fraction(points, normals, middles)
    if outside > 0.3:
        warnings.append(f"{100 * outside:.0f}% of the bones lie outside the surface: is the skeleton placed in this mesh?")
    if (~seen).any():
        warnings.append(f"{(~seen).sum()} of {V} vertices ({100 * (~seen).mean():.1f}%) see no bone; they take their nearest bone")
    bone = np.where(seen, visible_bone, nearest)
    d = dist[np.arange(V), bone]
    scale = np.ptp(points, axis=0).max()
    H = 1.0 / np.maximum(d, 1e-4 * scale) ** 2                            # (V,)
    mass = np.asarray(M.diagonal()).copy()
    mass = np.maximum(mass, 1e-8 * max(mass.mean(), 1e-30))
    P = np.zeros((V, K))
    P[np.arange(V), bone] = 1.0
    A = (L + sp.diags(mass * H)).tocsc()
    W = splu(A, permc_spec="MMD_AT_PLUS_A").solve(np.ascontiguousarray((mass * H)[:, None] * P))  # (V, K), all bones at once
    W = np.clip(W, 0.0, None)
    W[:, ~active] = 0.0
    for _ in range(options.smooth):
        W = _smoothed(L, W)
    total = W.sum(1, keepdims=True)
    W = np.where(total > 1e-12, W / np.where(total > 1e-12, total, 1.0), P)
    return W, warnings


def closest_on_segments_chunked(points, heads, tails, chunk: int = 32768):
    """`closest_on_segments` in chunks: closest points (N, K, 3) and distances (N, K)."""
    parts = [closest_on_segments(points[s: s + chunk], heads, tails) for s in range(0, len(points), chunk)]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _nearest_visible(points, normals, closest, dist, candidates):
    """Index (N,) of the nearest bone whose closest point is visible from each point, and whether one was found.

    The straight path from a surface point to its bone must stay inside the shape: at a few points along it, the
    nearest surface point's outward normal must face away from the path point (a vectorised inside test).
    """
    N = len(points)
    order = np.argsort(dist, axis=1)[:, :candidates]                        # (N, C) nearest bones first
    tree = cKDTree(points)
    spacing = np.median(tree.query(points[: min(N, 4096)], k=2)[0][:, 1])
    ts = np.array([0.3, 0.55, 0.8])
    visible = np.zeros(order.shape, bool)
    for c in range(order.shape[1]):
        target = closest[np.arange(N), order[:, c]]                        # (N, 3)
        path = points[:, None] + ts[None, :, None] * (target - points)[:, None]  # (N, T, 3)
        _, q = tree.query(path.reshape(-1, 3))
        side = ((path.reshape(-1, 3) - points[q]) * normals[q]).sum(1).reshape(N, len(ts))
        visible[:, c] = (side < spacing).all(1) & np.isfinite(dist[np.arange(N), order[:, c]])
    first = visible.argmax(1)
    return order[np.arange(N), first], visible.any(1)


def _coupling(points, faces, k: int = 6) -> sp.csr_matrix:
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


def _surface_samples(points, faces, n, seed):
    """(n, 3) samples standing in for a huge mesh (area-weighted on faces) or point cloud (random subset)."""
    rng = np.random.default_rng(seed)
    if faces is None:
        return points[np.sort(rng.choice(len(points), n, replace=False))]
    import trimesh

    samples, _ = trimesh.sample.sample_surface(trimesh.Trimesh(points, faces, process=False), n, seed=seed)
    return np.asarray(samples)


def _transfer(source, W, target, k: int = 4):
    """Weights at target points (M, K) by inverse-distance blending of the k nearest source points."""
    dist, idx = cKDTree(source).query(target, k=k)
    inv = 1.0 / np.maximum(dist, 1e-12)
    inv /= inv.sum(1, keepdims=True)
    return np.einsum("mk,mkj->mj", inv, W[idx])                            # (M, K)


def _symmetrised(points, W, heads, mirror):
    """Average each point's weights with its mirror image's (bones swapped), where the mirror point exists."""
    mid = np.median(heads[:, 0][mirror == np.arange(len(mirror))]) if (mirror == np.arange(len(mirror))).any() else 0.0
    flipped = points * [-1, 1, 1] + [2 * mid, 0, 0]
    tree = cKDTree(points)
    dist, idx = tree.query(flipped)
    spacing = np.median(tree.query(points[: min(len(points), 4096)], k=2)[0][:, 1])
    ok = dist < 2 * spacing
    out = W.copy()
    out[ok] = 0.5 * (W[ok] + W[idx[ok]][:, mirror])
    return out


def pruned(W: np.ndarray, k: int) -> np.ndarray:
    """(V, K) float32 weights keeping each row's k largest, renormalised to sum to 1."""
    W = np.asarray(W, np.float64)
    if W.shape[1] > k:
        cut = np.partition(W, -k, axis=1)[:, -k][:, None]
        keep = W >= cut
        # ties at the cut could keep more than k: keep the first k by index among them
        keep &= np.cumsum(keep, axis=1) <= k
        W = np.where(keep, W, 0.0)
    total = W.sum(1, keepdims=True)
    return (W / np.where(total > 0, total, 1)).astype(np.float32)


def _skeleton_warnings(heads, tails, active) -> list[str]:
    zero = (np.linalg.norm(tails - heads, axis=1) < 1e-9) & active
    return [f"{zero.sum()} bones have zero length; they act as points"] if zero.any() else []


def _outside_fraction(points: np.ndarray, normals: np.ndarray, probes: np.ndarray) -> float:
    """Fraction of probe points (P, 3) lying outside the surface given by points (N, 3) with outward normals."""
    tree = cKDTree(points)
    _, q = tree.query(probes)
    spacing = np.median(tree.query(points[: min(len(points), 4096)], k=2)[0][:, 1])
    return float((((probes - points[q]) * normals[q]).sum(1) > spacing).mean())
