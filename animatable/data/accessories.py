"""Geometry real assets have and the bare body lacks, added as separate parts with exact weights: clothing shells,
robes and capes draped across the body, hair and hats, props held in a hand, eyeballs and teeth, mittens; ear and tail tubes
for the extra-bone skeleton; rigid pieces with gaps at the joints (robots); and mesh variety (vertex-cluster
decimation, subdivision, remeshing, holes, noise, inner faces). Every change keeps rest mesh, bones and weights consistent."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import trimesh

from ..geometry.clusters import cluster_means, grid_clusters, nondegenerate, surface_cell
from ..geometry.normals import vertex_normals
from ..skeleton import Skeleton
from .bodies import Body

CLOTHES = {  # garment -> bare bone names whose skin it covers
    "shirt": ("Spine", "Spine1", "Spine2", "Shoulder", "Arm"),
    "coat": ("Hips", "Spine", "Spine1", "Spine2", "Shoulder", "Arm", "ForeArm", "UpLeg"),
    "trousers": ("Hips", "UpLeg", "Leg"),
    "skirt": ("Hips", "UpLeg"),
    "gloves": ("Hand",),
    "boots": ("Foot", "ToeBase", "Leg"),
}


def with_part(body: Body, vertices: np.ndarray, faces: np.ndarray, weights: np.ndarray) -> Body:
    """The body plus a separate part (its own vertices (P, 3), faces and weights (P, K))."""
    return replace(body, vertices=np.vstack([body.vertices, vertices]), faces=np.vstack([body.faces, faces + len(body.vertices)]),
                   weights=np.vstack([body.weights, weights.astype(np.float32)]))


def _bare(name: str) -> str:
    bare = name.split(":")[-1].removeprefix("Left").removeprefix("Right")
    return "Hand" if bare.startswith("Hand") else bare


def clothing_shell(body: Body, garment: str, offset: float) -> Body:
    """A garment: the faces over the garment's bones copied outward by ``offset`` (metres) along the normals, as a
    separate part whose vertices keep the weights of the skin beneath (so the shell follows exactly)."""
    bones = CLOTHES[garment]
    covered = np.array([_bare(n) in bones for n in body.skeleton.names])
    on = covered[body.weights.argmax(1)]
    keep = on[body.faces].all(1)
    if not keep.any():
        return body
    faces = body.faces[keep]
    used = np.unique(faces)
    remap = np.full(len(body.vertices), -1)
    remap[used] = np.arange(len(used))
    normals = vertex_normals(body.vertices, body.faces)[used]
    return with_part(body, body.vertices[used] + offset * normals, remap[faces], body.weights[used])


def draped(body: Body, kind: str, rng: np.random.Generator) -> Body:
    """A robe (an open cone from the hips to the ankles, around both legs) or a cape (a sheet behind the back from
    the shoulders to the knees or lower): cloth that bridges body parts, unlike a shell. Each cloth vertex takes the
    inverse-distance mean of the weights of its 8 nearest body vertices, as an artist's transfer would."""
    from scipy.spatial import cKDTree

    y = {n: body.heads[body.skeleton.index(f"mixamorig:{n}")][1] for n in ("Hips", "Spine2", "LeftLeg", "LeftFoot")}
    if kind == "robe":
        top, bottom = y["Hips"] + 0.05 * (y["Spine2"] - y["Hips"]), y["LeftFoot"] + rng.uniform(0.0, 0.3) * (y["LeftLeg"] - y["LeftFoot"])
        angles, flare = np.linspace(0, 2 * np.pi, 33)[:-1], rng.uniform(1.1, 1.7)
    elif kind == "cape":
        top, bottom = y["Spine2"], y["LeftLeg"] - rng.uniform(0.0, 0.9) * (y["LeftLeg"] - y["LeftFoot"])
        spread = rng.uniform(0.25, 0.45) * np.pi                               # half the angle the cape wraps
        angles, flare = np.linspace(1.5 * np.pi - spread, 1.5 * np.pi + spread, 17), rng.uniform(1.0, 1.4)
    else:
        raise ValueError(f"unknown drape {kind!r}")
    torso = body.vertices[np.abs(body.vertices[:, 1] - top) < 0.03]
    torso = torso[np.abs(torso[:, 0]) < 0.6 * np.abs(torso[:, 0]).max()]        # not the arms of a T-pose
    centre, half = (torso.max(0) + torso.min(0)) / 2, (torso.max(0) - torso.min(0)) / 2 * 1.15 + 0.01
    rows = 12
    t = np.linspace(0, 1, rows)[:, None]                                        # (R, 1) top to bottom
    scale = 1 + (flare - 1) * t
    verts = np.stack([centre[0] + half[0] * scale * np.cos(angles), np.broadcast_to(top + (bottom - top) * t, (rows, len(angles))),
                      centre[2] + half[2] * scale * np.sin(angles)], -1).reshape(-1, 3)  # (R * A, 3)
    A = len(angles)
    cols = np.arange(A if kind == "robe" else A - 1)
    r = np.arange(rows - 1)[:, None]
    a, b = r * A + cols, r * A + (cols + 1) % A                                 # quad corners on row r
    faces = np.concatenate([np.stack([a, a + A, b], -1), np.stack([b, a + A, b + A], -1)], 0).reshape(-1, 3)
    d, near = cKDTree(body.vertices).query(verts, k=8)
    w = 1 / np.maximum(d, 1e-6)
    weights = (body.weights[near] * w[..., None]).sum(1) / w.sum(1, keepdims=True)
    return with_part(body, verts, faces.astype(np.int64), weights)


def rigid_part(body: Body, mesh: trimesh.Trimesh, bone: str) -> Body:
    """A rigid part (hat, hair volume, prop, eyeball) bound entirely to one bone."""
    w = np.zeros((len(mesh.vertices), body.skeleton.n_bones), np.float32)
    w[:, body.skeleton.index(bone)] = 1.0
    return with_part(body, np.asarray(mesh.vertices, np.float64), np.asarray(mesh.faces, np.int64), w)


def _head_frame(body: Body):
    s = body.skeleton
    k = s.index("mixamorig:Head")
    return body.heads[k], body.tails[k], np.linalg.norm(body.tails[k] - body.heads[k])


def hat(body: Body, rng: np.random.Generator) -> Body:
    """A cylinder or cone sitting on the top of the head."""
    head, top, size = _head_frame(body)
    radius = size * rng.uniform(0.45, 0.8)
    height = size * rng.uniform(0.2, 0.9)
    shape = trimesh.creation.cone(radius, height, sections=16) if rng.random() < 0.5 else \
        trimesh.creation.cylinder(radius, height, sections=16)
    shape.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))  # its z axis -> +Y
    shape.apply_translation(top - [0, 0.25 * size, 0])
    return rigid_part(body, shape, "mixamorig:Head")


def hair(body: Body, rng: np.random.Generator) -> Body:
    """A hair volume: an ellipsoid around the upper and back of the head."""
    head, top, size = _head_frame(body)
    blob = trimesh.creation.icosphere(subdivisions=2, radius=1.0)
    blob.apply_scale([size * rng.uniform(0.5, 0.7), size * rng.uniform(0.5, 0.8), size * rng.uniform(0.55, 0.8)])
    blob.apply_translation(0.5 * (head + top) + [0, 0.1 * size, -0.1 * size])
    return rigid_part(body, blob, "mixamorig:Head")


def eyeballs(body: Body, rng: np.random.Generator) -> Body:
    """Two small spheres set into the front of the face."""
    head, top, size = _head_frame(body)
    for side in (-1, 1):
        eye = trimesh.creation.icosphere(subdivisions=1, radius=size * 0.09)
        eye.apply_translation(head + (top - head) * 0.45 + [side * size * 0.2, 0, size * 0.32])
        body = rigid_part(body, eye, "mixamorig:Head")
    return body


def teeth(body: Body, rng: np.random.Generator) -> Body:
    """Upper and lower rows of teeth: two thin curved bars inside the front of the mouth, separate parts bound to
    the head (real heads keep them as their own meshes, often with no jaw bone)."""
    head, top, size = _head_frame(body)
    angles = np.linspace(-0.9, 0.9, 9)                                      # an arc across the front of the mouth
    radius, depth = size * rng.uniform(0.2, 0.28), size * 0.04
    for drop in (0.0, 0.06):
        centre = head + (top - head) * (0.12 - drop) + [0, 0, size * 0.1]
        bar = [trimesh.creation.box([depth, size * 0.05, depth], trimesh.transformations.translation_matrix(
            centre + [radius * np.sin(a), 0, radius * np.cos(a)])) for a in angles]
        body = rigid_part(body, trimesh.util.concatenate(bar), "mixamorig:Head")
    return body


def prop(body: Body, rng: np.random.Generator) -> Body:
    """A sword, staff or shield held in one hand."""
    side = "Left" if rng.random() < 0.5 else "Right"
    s = body.skeleton
    k = s.index(f"mixamorig:{side}Hand")
    grip = 0.5 * (body.heads[k] + body.tails[k])
    size = np.linalg.norm(body.tails[s.index("mixamorig:Head")] - body.heads[s.index("mixamorig:Hips")])
    kind = rng.integers(3)
    if kind == 0:    # sword, pointing forward
        item = trimesh.creation.box([0.02 * size, 0.05 * size, 0.9 * size])
        item.apply_translation(grip + [0, 0, 0.45 * size])
    elif kind == 1:  # staff, vertical
        item = trimesh.creation.cylinder(0.015 * size, 1.6 * size, sections=8)
        item.apply_transform(trimesh.transformations.rotation_matrix(-np.pi / 2, [1, 0, 0]))
        item.apply_translation(grip)
    else:            # shield, a disc in front of the forearm
        item = trimesh.creation.cylinder(0.3 * size, 0.02 * size, sections=20)
        item.apply_translation(grip + [0, 0, 0.06 * size])
    return rigid_part(body, item, f"mixamorig:{side}Hand")


def chain_tubes(body: Body, skeleton: Skeleton, radius: float, rng: np.random.Generator | None = None) -> Body:
    """Ears and tails: a tapered tube around every extra bone of ``skeleton`` (which extends the body's skeleton),
    weighted along the chain; the body's weights gain zero columns for the new bones. With ``rng`` every chain gets
    a random length, lean and curl (left and right ears mirror each other)."""
    K0, K = body.skeleton.n_bones, skeleton.n_bones
    heads = np.vstack([body.heads, skeleton.heads[K0:] + _extra_offset(body, skeleton)])
    tails = np.vstack([body.tails, skeleton.tails[K0:] + _extra_offset(body, skeleton)])
    if rng is not None:
        heads, tails = _reshaped_chains(heads, tails, skeleton, K0, rng, _root_growth(body, skeleton))
    grown = replace(body, weights=np.hstack([body.weights, np.zeros((len(body.weights), K - K0), np.float32)]),
                    heads=heads, tails=tails, skeleton=skeleton)
    for k in range(K0, K):
        taper = radius * (1.0 - 0.6 * (k - K0 + 1) / (K - K0 + 1))
        tube = trimesh.creation.cylinder(taper, segment=[heads[k], tails[k]], sections=8)
        w = np.zeros((len(tube.vertices), K), np.float32)
        w[:, k] = 1.0
        grown = with_part(grown, np.asarray(tube.vertices), np.asarray(tube.faces), w)
    return grown


def animal_parts(body: Body, rng: np.random.Generator) -> Body:
    """Ears and a tail on the body's own skeleton: tubes grown along the ears-tail skeleton's extra chains
    (`chain_tubes`), up to twice as thick, each weighted to the bone its chain hangs from (head, hips), as a rig
    without ear or tail bones has them; so a model on the standard skeleton learns that long ears are not arms."""
    from ..skeleton import load_skeleton

    grown = chain_tubes(body, load_skeleton("ears-tail"), radius=rng.uniform(0.02, 0.09), rng=rng)
    s, K0 = grown.skeleton, body.skeleton.n_bones
    W = grown.weights[:, :K0].copy()
    for k in range(K0, s.n_bones):                                          # a handful of bones
        W[:, _chain_root(s, k, K0)] += grown.weights[:, k]
    return replace(grown, weights=W, heads=grown.heads[:K0], tails=grown.tails[:K0], skeleton=body.skeleton)


def _root_growth(body: Body, skeleton: Skeleton) -> np.ndarray:
    """(K - K0,) for each extra bone of ``skeleton``, the square root of how much longer the body bone its chain
    hangs from (head, hips) is on ``body`` than on the template: ears grow with a big cartoon head, if not as fast
    (a 4x chibi head: 2x; the dev set's platformer has ears 0.7 as long as its head, which is half its height)."""
    K0 = body.skeleton.n_bones
    length = lambda h, t: np.linalg.norm(t - h, axis=-1)
    ratio = length(body.heads, body.tails) / np.maximum(length(skeleton.heads[:K0], skeleton.tails[:K0]), 1e-9)
    roots = np.array([_chain_root(skeleton, k, K0) for k in range(K0, skeleton.n_bones)], int)
    return np.sqrt(ratio[roots])


def _chain_root(skeleton: Skeleton, k: int, K0: int) -> int:
    """The body bone (index < K0) the extra bone k's chain hangs from."""
    while k >= K0:
        k = skeleton.parents[k]
    return k


def _reshaped_chains(heads: np.ndarray, tails: np.ndarray, skeleton: Skeleton, K0: int, rng: np.random.Generator,
                     growth: np.ndarray):
    """Bones K0.. (chains rooted on the body) scaled by 0.5-3x times their ``growth`` ((K - K0,), `_root_growth`),
    leant up to 40 degrees at the root and curled up to 25 degrees per further bone; a Right chain mirrors its Left
    partner. Loops over bones (a handful), not vertices."""
    from ..geometry.rotations import axis_angle_to_matrix

    heads, tails = heads.copy(), tails.copy()
    flip = np.diag([-1.0, 1.0, 1.0])
    shapes: dict[str, tuple] = {}
    turn: dict[int, np.ndarray] = {}
    for k in range(K0, skeleton.n_bones):
        p = skeleton.parents[k]
        name = skeleton.names[k].split(":")[-1]
        key = name.removeprefix("Left").removeprefix("Right").rstrip("0123456789")
        if key not in shapes:
            axis = lambda: (lambda a: a / np.linalg.norm(a))(rng.normal(size=3))
            shapes[key] = (rng.uniform(0.5, 3.0), axis() * rng.uniform(0, np.radians(40)), axis() * rng.uniform(0, np.radians(25)))
        scale, lean, curl = shapes[key]
        turn[k] = axis_angle_to_matrix(lean) if p < K0 else turn[p] @ axis_angle_to_matrix(curl)  # as for a left chain
        R = flip @ turn[k] @ flip if name.startswith("Right") else turn[k]
        start = heads[k] if p < K0 else tails[p]
        bone = R @ (tails[k] - heads[k]) * scale * growth[k - K0]
        heads[k], tails[k] = start, start + bone
    return heads, tails


def _extra_offset(body: Body, skeleton: Skeleton) -> np.ndarray:
    """Moves the template's extra bones onto this body: each chain keeps its template shape, rooted at its parent
    bone's place on this body."""
    K0 = body.skeleton.n_bones
    out = np.zeros((skeleton.n_bones - K0, 3))
    for k in range(K0, skeleton.n_bones):
        p = _chain_root(skeleton, k, K0)
        anchor = body.tails[p] if skeleton.names[p].endswith("Head") else body.heads[p]
        template = skeleton.tails[p] if skeleton.names[p].endswith("Head") else skeleton.heads[p]
        out[k - K0] = anchor - template
    return out


def decimated(body: Body, keep: float) -> Body:
    """Mesh variety: vertices clustered on a grid so about ``keep`` of them remain, weights averaged per cluster."""
    cell = surface_cell(body.vertices, body.faces, max(keep * len(body.vertices), 16)) * 0.7
    cluster, counts = grid_clusters(body.vertices, cell)
    weights = cluster_means(body.weights.astype(np.float64), cluster, counts)
    return replace(body, vertices=cluster_means(body.vertices, cluster, counts), faces=nondegenerate(cluster[body.faces]),
                   weights=(weights / weights.sum(1, keepdims=True)).astype(np.float32))


def remeshed(body: Body, rng: np.random.Generator) -> Body:
    """Mesh variety: a new triangulation at about the same resolution, as a voxel remesher makes: every triangle
    split in four, then the vertices clustered on a grid back to 60-120 % of the original count."""
    n = len(body.vertices)
    fine = subdivided(body)
    return decimated(fine, rng.uniform(0.6, 1.2) * n / len(fine.vertices))


def with_holes(body: Body, rng: np.random.Generator, fraction: float) -> Body:
    """Mesh variety: about ``fraction`` of the faces removed in patches around random seed faces."""
    centres = body.vertices[body.faces].mean(1)
    n_seeds = max(1, int(fraction * 200))
    seeds = centres[rng.choice(len(centres), n_seeds, replace=False)]
    radius = np.sqrt(fraction / n_seeds) * np.ptp(body.vertices, axis=0).max() * 0.8
    near = (np.linalg.norm(centres[:, None] - seeds[None], axis=-1) < radius).any(1)
    return replace(body, faces=body.faces[~near]) if (~near).sum() > len(body.faces) // 2 else body


def subdivided(body: Body) -> Body:
    """Mesh variety: every triangle split in four; new vertices at edge midpoints with the mean of their ends' weights."""
    edges = np.sort(np.concatenate([body.faces[:, [0, 1]], body.faces[:, [1, 2]], body.faces[:, [2, 0]]]), axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    mid = len(body.vertices) + inverse.ravel().reshape(3, -1).T                # (F, 3) midpoint ids of edges 01, 12, 20
    a, b, c = body.faces.T
    m01, m12, m20 = mid.T
    faces = np.concatenate([np.stack(f, 1) for f in ((a, m01, m20), (m01, b, m12), (m20, m12, c), (m01, m12, m20))])
    verts = np.vstack([body.vertices, body.vertices[unique].mean(1)])
    weights = np.vstack([body.weights, body.weights[unique].mean(1)])
    return replace(body, vertices=verts, faces=faces, weights=weights.astype(np.float32))


def with_noise(body: Body, rng: np.random.Generator, amount: float) -> Body:
    """Mesh variety: vertices jittered by up to ``amount`` of the character's height (scan-like noise)."""
    jitter = rng.normal(scale=amount * np.ptp(body.vertices[:, 1]), size=body.vertices.shape)
    return replace(body, vertices=body.vertices + jitter)


def with_inner_faces(body: Body, rng: np.random.Generator, fraction: float) -> Body:
    """Mesh variety: a share of the faces copied 1 % of the height inward as a separate inner layer."""
    pick = body.faces[rng.random(len(body.faces)) < fraction]
    if len(pick) == 0:
        return body
    used = np.unique(pick)
    remap = np.full(len(body.vertices), -1)
    remap[used] = np.arange(len(used))
    inward = -0.01 * np.ptp(body.vertices[:, 1]) * vertex_normals(body.vertices, body.faces)[used]
    return with_part(body, body.vertices[used] + inward, remap[pick][:, ::-1], body.weights[used])


def segmented(body: Body, rng: np.random.Generator) -> Body:
    """Rigid pieces, as robots and modular game characters are built: every vertex bound wholly to its dominant
    bone, the faces spanning two bones removed, and each bone's piece shrunk 0-25 % towards its own centre, so gaps
    open at the joints (the dev set's robot has floating hands and thighs hidden between pelvis and knees)."""
    own = body.weights.argmax(1)                                               # (V,) the bone each vertex follows
    counts = np.bincount(own, minlength=body.skeleton.n_bones)
    centres = cluster_means(body.vertices, own, np.maximum(counts, 1))         # (K, 3) each piece's centre
    shrink = rng.uniform(0.75, 1.0)
    return replace(body, vertices=centres[own] + shrink * (body.vertices - centres[own]),
                   faces=body.faces[(own[body.faces] == own[body.faces[:, :1]]).all(1)],
                   weights=np.eye(body.skeleton.n_bones, dtype=np.float32)[own])


def mittens(body: Body) -> tuple[Body, np.ndarray]:
    """Fused fingers: every finger's weight moves to its hand, and the (K,) mask drops the finger bones."""
    s = body.skeleton
    W = body.weights.copy()
    for k in np.flatnonzero(s.fingers):
        hand = k
        while s.fingers[hand]:
            hand = s.parents[hand]
        W[:, hand] += W[:, k]
        W[:, k] = 0.0
    return replace(body, weights=W), ~s.fingers


def dressed(body: Body, rng: np.random.Generator, chance: float = 0.5) -> Body:
    """A random outfit: each kind of accessory and variation with probability ``chance`` (holes and decimation
    at a quarter of it)."""
    for garment in CLOTHES:
        if rng.random() < chance / 2:
            body = clothing_shell(body, garment, offset=rng.uniform(0.005, 0.04))
    for kind in ("robe", "cape"):
        if rng.random() < chance / 4:
            body = draped(body, kind, rng)
    for add in (hat, hair, eyeballs, teeth, prop):
        if rng.random() < chance / 2:
            body = add(body, rng)
    if rng.random() < chance / 4:
        body = decimated(body, rng.uniform(0.2, 0.7))
    if rng.random() < chance / 4:
        body = with_holes(body, rng, rng.uniform(0.01, 0.05))
    if rng.random() < chance / 8 and len(body.faces) < 40_000:
        body = subdivided(body)
    elif rng.random() < chance / 8 and len(body.faces) < 40_000:
        body = remeshed(body, rng)
    if rng.random() < chance / 4:
        body = with_noise(body, rng, rng.uniform(0.0005, 0.003))
    if rng.random() < chance / 4:
        body = with_inner_faces(body, rng, rng.uniform(0.02, 0.1))
    return body
