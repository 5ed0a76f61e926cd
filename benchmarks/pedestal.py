"""Characters standing on a base (a disc, a plinth, a ground quad; meshes, one fused surface, point captures):
body-joint error rigged as `animatable rig` rigs them, with the base found and bound to the root
(`rigging.base_of`) and without that step, and how much of each base was found; then how often a base is found
where there is none (the dev set's 7 non-humanoids and held-out synthetic characters in the data engine's poses).

    .venv/bin/python benchmarks/pedestal.py --synthetic 100      # writes results/pedestal.md (needs ../shared)
    .venv/bin/python benchmarks/pedestal.py --timing             # writes results/pedestal_timing.md
"""

import argparse
import platform
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
import trimesh

from animatable import rigging
from animatable.eval.evaluate import character_rng, eval_inputs
from animatable.geometry.sampling import sample_surface
from animatable.io import Mesh, Splats, read_character
from animatable.predict import WEIGHTS, Predictor, shipped
from tables import DEV_SET, dev_bodies, synthetic_meshes, write_results

SAMPLE = Path(__file__).resolve().parent.parent / "samples" / "mannequin.glb"

BASES = ("disc", "plinth", "sunk disc", "ground quad")
FUSED = ("one surface, no base", "one surface, disc")   # remeshed as one surface, as generated meshes come
PITCH = 0.01        # their voxels, share of the height
POINTS = ("points, no base", "points, disc", "points, ground quad")   # point captures
SPLATS = 20_000     # their points
GROUND_NOISE = 0.004  # a captured ground's scatter, share of the height


def base_mesh(kind: str, vertices: np.ndarray) -> trimesh.Trimesh:
    """A base of ``kind`` under the character ``vertices`` (V, 3), centred under them, its top at their floor (the
    sunk disc's 1.5 % of the height above it, so the feet sink in)."""
    h, floor, (x, _, z) = np.ptp(vertices[:, 1]), vertices[:, 1].min(), vertices.mean(0)
    if kind == "ground quad":
        quad = trimesh.Trimesh([[-1.5, 0, -1.5], [1.5, 0, -1.5], [1.5, 0, 1.5], [-1.5, 0, 1.5]], [[0, 2, 1], [0, 3, 2]])
        return quad.apply_scale(h).apply_translation([x, floor, z])
    if kind == "plinth":
        thick, top = 0.15 * h, floor
        base = trimesh.creation.box([0.9 * h, thick, 0.5 * h])
    else:
        thick, top = 0.05 * h, floor + (0.015 * h if kind == "sunk disc" else 0.0)
        base = trimesh.creation.cylinder(radius=0.35 * h, height=thick, sections=48)
        base.apply_transform(trimesh.transformations.rotation_matrix(np.pi / 2, [1, 0, 0]))
    return base.apply_translation([x, top - thick / 2, z])


def with_base(mesh: Mesh, kind: str) -> tuple[Mesh, np.ndarray]:
    """The mesh with a base of ``kind`` added as one more piece, and (V',) bool, the base's vertices."""
    base = base_mesh(kind, mesh.vertices)
    v = np.vstack([mesh.vertices, base.vertices])
    f = np.vstack([mesh.faces, base.faces + mesh.n_verts])
    truth = np.r_[np.zeros(mesh.n_verts, bool), np.ones(len(base.vertices), bool)]
    return Mesh.one_part(v, f, mesh.frame), truth


def one_surface(mesh: Mesh, truth: np.ndarray) -> tuple[Mesh, np.ndarray]:
    """The mesh remeshed as one closed surface (marching cubes on the signed distance, voxels PITCH of the height,
    grown by half a voxel so pieces that touch fuse): the feet grow into the base as in a generated mesh. And
    (V',) bool, the base's vertices there: those whose nearest face was the base's."""
    import igl

    v, f = mesh.vertices, mesh.faces
    pitch = PITCH * np.ptp(v[:, 1])
    lo = v.min(0) - 3 * pitch
    n = np.ceil((v.max(0) + 3 * pitch - lo) / pitch).astype(int) + 1
    axes = [lo[i] + pitch * np.arange(n[i]) for i in range(3)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).transpose(2, 1, 0, 3).reshape(-1, 3)  # x fastest
    d2, closest, _ = igl.point_mesh_squared_distance(grid, v, f)
    inside = igl.fast_winding_number(v, f, grid) > 0.5
    V, F, _ = igl.marching_cubes(np.where(inside, -1.0, 1.0) * np.sqrt(d2) - pitch / 2, grid, *n, 0.0)
    if not truth.any():
        return Mesh.one_part(V, F, mesh.frame), np.zeros(len(V), bool)
    _, face, _ = igl.point_mesh_squared_distance(V, v, f)
    return Mesh.one_part(V, F, mesh.frame), truth[f[face, 0]]


def as_points(mesh: Mesh, truth: np.ndarray, rng: np.random.Generator, scatter: bool) -> tuple[Splats, np.ndarray]:
    """A point capture of the mesh: SPLATS area-uniform samples of the character and half as many of its base (the
    character as densely sampled with a base as without), the base's scattered up and down by GROUND_NOISE of the
    height where ``scatter`` (a captured floor); and (N,) bool, those of the base."""
    on = truth[mesh.faces].all(1)                                           # (F,) the base's faces
    parts = [sample_surface(mesh.vertices, mesh.faces[keep], n, rng)[0]
             for keep, n in ((~on, SPLATS), (on, SPLATS // 2)) if keep.any()]
    points = np.vstack(parts)
    base = np.arange(len(points)) >= SPLATS
    if scatter:
        points[base, 1] += rng.normal(0, GROUND_NOISE * np.ptp(points[:, 1]), base.sum())
    return Splats(points, replace(mesh.frame, format="points-ply")), base


def body_error(character, predictor: Predictor, heads: np.ndarray, mask: np.ndarray, height: float) -> float:
    ph, _ = rigging.surest_rig(character, predictor)[1].posed_bones()
    ph = ph[:len(heads)]                                                    # without the base's own joint
    return float(100 * np.linalg.norm(ph - heads, axis=1)[mask].mean() / height)


def no_base(character):
    return np.zeros(len(character.points), bool)


def inputs_on_bases(plain: Mesh, rng: np.random.Generator):
    """(row name, character, (V,) bool its base) of one input: the mesh as it is, on each base, remeshed as one
    surface alone and on the disc, and as point captures alone and on the disc and the ground quad."""
    none = np.zeros(plain.n_verts, bool)
    meshes = {"none": (plain, none), **{kind: with_base(plain, kind) for kind in BASES}}
    yield from ((kind, *meshes[kind]) for kind in ("none",) + BASES)
    yield FUSED[0], *one_surface(plain, none)
    yield FUSED[1], *one_surface(*meshes["disc"])
    for kind, base in zip(POINTS, ("none", "disc", "ground quad")):
        yield kind, *as_points(*meshes[base], rng, scatter=base == "ground quad")


def timings(faces: int = 1_000_000) -> list[str]:
    """Lines on what finding a base costs on the bundled sample subdivided to at least ``faces`` faces: alone, and on
    a box (each the second of two runs)."""
    import time

    sample = read_character(SAMPLE)
    big = trimesh.Trimesh(sample.vertices, sample.faces, process=False)
    while len(big.faces) < faces:
        big = big.subdivide()
    plain = Mesh.one_part(np.asarray(big.vertices), np.asarray(big.faces), sample.frame)
    boxed = with_base(plain, "plinth")[0]
    lines = []
    for name, mesh in (("alone", plain), ("on a plinth", boxed)):
        for _ in range(2):
            start = time.perf_counter()
            found = rigging.base_of(mesh)
            seconds = time.perf_counter() - start
        lines.append(f"- {name}: {mesh.n_verts:,} vertices, {len(mesh.faces):,} faces, {found.sum():,} found as the base, "
                     f"{seconds:.2f} s")
    return lines


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--synthetic", type=int, default=100)
    parser.add_argument("--seed", type=int, default=30_000)
    parser.add_argument("--timing", action="store_true", help="only time finding a base on a big mesh (no ../shared)")
    args = parser.parse_args()
    torch.set_num_threads(2)
    if args.timing:
        write_results("pedestal_timing", ["# What finding a base costs", "",
                                          f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: "
                                          "`.venv/bin/python benchmarks/pedestal.py --timing`. `rigging.base_of` on "
                                          "the bundled sample subdivided past a million faces, the second of two runs:",
                                          "", *timings()])
        return
    predictor = shipped()                                               # the networks `animatable rig` reads
    found = rigging.base_of
    rows = {}
    for path, mesh, body, mask in dev_bodies(DEV_SET, predictor.skeleton):
        inputs, _ = eval_inputs(replace(mesh, rig=None), body, character_rng(path.stem))
        height, mask = float(np.ptp(body.vertices[:, 1])), mask & ~predictor.skeleton.fingers
        for kind_in in ("rest", "posed"):
            character, heads, _ = inputs[kind_in]
            plain = Mesh.one_part(character.vertices, character.faces, character.frame)
            for kind, m, truth in inputs_on_bases(plain, np.random.default_rng(0)):
                hit = found(m)
                r = rows.setdefault(kind, {"off": [], "on": [], "found": [], "wrong": [], "of": 0, "base": False})
                r["base"] |= bool(truth.any())
                r["found"].append((hit & truth).sum() / max(truth.sum(), 1))
                r["wrong"].append(int((hit & ~truth).sum()))
                r["of"] += int((~truth).sum())
                r["on"].append(body_error(m, predictor, heads, mask, height))
                rigging.base_of = no_base
                r["off"].append(body_error(m, predictor, heads, mask, height) if truth.any() else r["on"][-1])
                rigging.base_of = found
            print(path.stem, kind_in, {k: round(v["on"][-1], 2) for k, v in rows.items()}, flush=True)
    others = sorted((DEV_SET.parent / "other").glob("*.glb")) if DEV_SET.exists() else []
    false_dev = sum(found(m).any() for m in map(read_character, others))
    false_syn = sum(found(m).any() for _, m, _ in synthetic_meshes(args.seed, args.synthetic, predictor))
    n = len(rows["none"]["on"])
    lines = ["# Characters on a base", "",
             f"Machine: {platform.machine()}, 2 CPU cores, no GPU. Command: `.venv/bin/python benchmarks/pedestal.py "
             f"--synthetic {args.synthetic}` (weights `{WEIGHTS.name}`). The dev set's humanoids, rest and posed as "
             f"`animatable eval` makes them ({n} inputs), each as it is and on four bases added as one more piece: a "
             "disc (radius 0.35 of the height, 0.05 thick), a plinth (0.9 × 0.5 of the height, 0.15 thick), the disc "
             "with its top 0.015 of the height above the feet's floor (feet sunk in), a ground quad (3 × 3 heights); "
             f"then the character alone and on the disc remeshed as one closed surface (marching cubes, voxels {PITCH:g} "
             "of the height, grown half a voxel: the feet fuse into the base, as in a generated mesh; the base's "
             f"vertices there are those nearest the disc); then as point captures ({SPLATS:,} surface samples of the "
             f"character and {SPLATS // 2:,} of the base, no normals, rigged as a point cloud; the ground's scattered "
             f"by {GROUND_NOISE:g} of the height). "
             "Body-joint error, % of the character's height, rigged as `animatable rig` rigs them with the base found "
             "(`rigging.base_of`: `geometry.pedestal` on meshes, `geometry.point_pedestal` on points) and with that "
             "step turned off; the share of the base's vertices found; the character's vertices taken for the base "
             "(all inputs together).", "",
             "| input | body joints, base found: mean % | median % | without finding it: mean % | median % | base found | character taken |",
             "|---|---|---|---|---|---|---|"]
    for kind, r in rows.items():
        share = f"{100 * np.mean(r['found']):.0f} %" if r["base"] else ""
        lines.append(f"| {kind} | {np.mean(r['on']):.2f} | {np.median(r['on']):.2f} | {np.mean(r['off']):.2f} | "
                     f"{np.median(r['off']):.2f} | {share} | {sum(r['wrong'])} of {r['of']:,} |")
    lines += ["", f"Found a base where there is none: {false_dev} of the {len(others)} non-humanoids of the dev set, "
              f"{false_syn} of {args.synthetic} held-out synthetic characters (data seed {args.seed}, the data engine's "
              "poses, chibi, short-legged and animal-part shares)."]
    write_results("pedestal", lines)


if __name__ == "__main__":
    main()
