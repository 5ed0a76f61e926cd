"""The stages chained end to end: read -> (rig) -> animate -> write. The CLI and the app call only this module."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np

from .data.motions import MOTIONS, builtin_motion
from .io import InputError, Mesh, Splats, read_character
from .io.bvh import read_bvh
from .io.gltf_export import write_glb
from .io.mesh import Frame
from .io.splats import posed, write_rigged_splats
from .motion import Motion, retarget
from .rigs import Clip, Rig

OUTPUT_SUFFIXES = (".glb", ".fbx", ".ply")
SAMPLE = Path(__file__).resolve().parent.parent / "samples" / "mannequin.glb"


def load_motion(spec: str | Path) -> Motion:
    """A built-in motion by name (see `MOTIONS`) or a BVH file."""
    if str(spec) in MOTIONS:
        return builtin_motion(str(spec))
    path = Path(spec)
    if path.suffix.lower() != ".bvh":
        raise InputError(f"{path}: not a motion (give a .bvh file or one of: {', '.join(MOTIONS)})")
    return read_bvh(path)


def check_output(output: str | Path, inputs: list[str | Path]) -> Path:
    """The output path, refused when it would overwrite an input or has a suffix we cannot write."""
    output = Path(output)
    if output.suffix.lower() not in OUTPUT_SUFFIXES:
        raise InputError(f"{output}: cannot write {output.suffix or 'files without a suffix'} (choose {', '.join(OUTPUT_SUFFIXES)})")
    for src in inputs:
        if Path(src).exists() and output.resolve() == Path(src).resolve():
            raise InputError(f"{output}: refusing to overwrite the input; choose another output path")
    return output


def animate_file(rigged: str | Path, motion: str | Path, output: str | Path, in_place: bool = False,
                 frame: int | None = None) -> Path:
    """Play a motion on a rigged character and write it: GLB (or FBX via Blender) with the clip, or for rigged
    splats a GLB of skinned points with the clip, or with ``frame`` a splat PLY posed at that frame."""
    output = check_output(output, [rigged, motion])
    character = read_character(rigged)
    if character.rig is None:
        raise InputError(f"{rigged}: has no skin to animate (rig it first: animatable rig)")
    clip = retargeted(load_motion(motion), character.rig, in_place, rigged)
    rig = character.rig.with_clips([clip])
    if isinstance(character, Splats):
        if frame is not None or output.suffix.lower() == ".ply":
            t = min(frame or 0, clip.n_frames - 1)
            moved = replace(posed(character, rig, clip.local_matrices()[t]), rig=character.rig)
            return write_rigged_splats(output.with_suffix(".ply"), moved)[0]
    return write_rigged(output, character, rig)


def retargeted(motion: Motion, rig: Rig, in_place: bool, where) -> "Clip":
    try:
        return retarget(motion, rig, in_place=in_place)
    except ValueError as err:
        raise InputError(f"{where}: {err}") from None


def write_character(output: Path, mesh: Mesh, rig: Rig | None, max_influences: int = 4) -> Path:
    """A GLB, or an FBX converted from it by Blender in a separate process."""
    if output.suffix.lower() == ".fbx":
        import tempfile

        from .io.fbx import glb_to_fbx

        with tempfile.TemporaryDirectory() as tmp:
            glb = write_glb(Path(tmp) / "out.glb", mesh, rig, max_influences=max_influences)
            return glb_to_fbx(glb, output)
    if output.suffix.lower() != ".glb":
        raise InputError(f"{output}: a mesh is written as .glb or .fbx")
    return write_glb(output, mesh, rig, max_influences=max_influences)


def write_rigged(output: Path, character: Mesh | Splats, rig: Rig, max_influences: int = 4) -> Path:
    """A rigged mesh as GLB/FBX; rigged splats as PLY (+ .skeleton.json) or as a GLB of skinned points."""
    if isinstance(character, Splats):
        if output.suffix.lower() == ".ply":
            return write_rigged_splats(output, replace(character, rig=rig))[0]
        if output.suffix.lower() != ".glb":
            raise InputError(f"{output}: splats are written as .ply or .glb")
        return write_glb(output, splats_as_points(character), rig, max_influences=max_influences)
    return write_character(output, character, rig, max_influences)


def load_predictor(skeleton: str | Path = "standard", models=None):
    """The shipped network for a skeleton, from ``models`` (a `predict.Predictors`, which keeps what it loads) or
    from this process's own, so repeated `animatable.rig` calls load each network once."""
    global _MODELS
    if models is None:
        from .predict import Predictors

        _MODELS = models = _MODELS or Predictors()
    return models(skeleton)


_MODELS = None


def rig_file(input: str | Path, output: str | Path, skeleton: str | Path = "standard", options=None,
             motion: str | Path | None = None, pose: str = "input", report: str | Path | None = None, models=None,
             progress=None):
    """Rig one file end to end and write it (see `rigging.rig_character`); returns the RiggedCharacter.
    ``progress`` is told each stage's name as it ends: "read", the rig's `rigging.STAGES`, "write"; and, for a rig
    read again, `rigging.REFRAME` as that starts."""
    import json
    import time

    from .io.files import write_atomic

    output = check_output(output, [input] + ([motion] if motion else []))
    start = time.perf_counter()
    character = read_character(input)
    read_s = time.perf_counter() - start
    if progress is not None:
        progress("read")
    result = rig_source(character, skeleton, options, models, progress)
    if motion is not None:
        try:
            result = result.animate(load_motion(motion))
        except ValueError as err:
            raise InputError(f"{motion}: {err}") from None
    start = time.perf_counter()
    result.save(output, pose)
    if progress is not None:
        progress("write")
    result.report["timings"] = {"read": round(read_s, 4), **result.report["timings"], "write": round(time.perf_counter() - start, 4)}
    result.report["output"] = str(output)
    if report is not None:
        write_atomic(report, json.dumps(result.report, indent=1).encode())
    return result


def rig_source(source, skeleton: str | Path = "standard", options=None, models=None, progress=None):
    """The Python API behind `animatable.rig`: a file path, a Mesh or Splats, (vertices, faces) arrays, or an
    (N, 3) point array (Y-up, facing +Z) -> RiggedCharacter."""
    from .rigging import RigOptions, rig_character

    if isinstance(source, (str, Path)):
        character = read_character(source)
    elif isinstance(source, (Mesh, Splats)):
        character = source
    else:
        character = _arrays_character(source)
    return rig_character(character, load_predictor(skeleton, models), options or RigOptions(), progress)


def _arrays_character(source) -> Mesh | Splats:
    if isinstance(source, tuple) and len(source) == 2:
        vertices, faces = (np.asarray(a) for a in source)
        if vertices.ndim != 2 or vertices.shape[1] != 3 or faces.ndim != 2 or faces.shape[1] != 3 or faces.size == 0:
            raise InputError(f"arrays: expected vertices (V, 3) and faces (F, 3), got {vertices.shape} and {faces.shape}")
        if faces.min() < 0 or faces.max() >= len(vertices):
            raise InputError(f"arrays: face indices must lie in 0..{len(vertices) - 1}")
        return Mesh.one_part(vertices.astype(np.float64), faces.astype(np.int64), Frame("arrays", "glb"), "mesh")
    points = np.asarray(source, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 3 or len(points) < 16:
        raise InputError(f"arrays: expected a file path, (vertices, faces) or points (N, 3), got shape {points.shape}")
    return Splats(positions=points, frame=Frame("arrays", "points-ply"))


def rig_inputs(spec: str | Path) -> list[Path]:
    """The files a batch rigs: a folder's character files, or a glob's matches."""
    import glob

    from .io.read import INPUT_SUFFIXES

    path = Path(spec)
    found = sorted(path.iterdir()) if path.is_dir() else sorted(Path(p) for p in glob.glob(str(spec)))
    files = [p for p in found if p.is_file() and p.suffix.lower() in INPUT_SUFFIXES]
    if not files:
        raise InputError(f"{spec}: no character files ({' '.join(INPUT_SUFFIXES)}) found")
    return files


def rig_batch(inputs: list[Path], outdir: str | Path, skeleton="standard", options=None, motion=None,
              pose: str = "input", reports: bool = False, progress: bool = True) -> tuple[list[Path], list[tuple[Path, str]]]:
    """Rig many files with one loaded model, continuing past failures; returns (written, [(input, error)])."""
    from tqdm import tqdm

    from .io.splats import is_splat_ply
    from .predict import Predictors

    outdir = Path(outdir)
    models = Predictors()
    load_predictor(skeleton, models)                                        # once, before the first file
    written, failed = [], []
    for path in tqdm(inputs, desc="rigging", unit="file", disable=not progress):
        with path.open("rb") as f:
            splat = path.suffix.lower() == ".ply" and is_splat_ply(f.read(65536))
        out = outdir / f"{path.stem}{'.ply' if splat else '.glb'}"
        try:
            rig_file(path, out, skeleton, options, motion, pose, outdir / f"{path.stem}.report.json" if reports else None, models)
            written.append(out)
        except (InputError, ValueError) as err:
            failed.append((path, str(err)))
    return written, failed


def evaluate(data: str | Path, output: str | Path, synthetic: int = 0, blender: bool = False,
             weights: str | Path | None = None, command: str = "animatable eval") -> dict:
    """Score the rigger on a folder of rigged characters (and held-out synthetic samples) against their own rigs and
    the baselines; writes a Markdown page, a JSON of every row and PNG figures beside it (see `eval.evaluate`)."""
    import json
    import platform

    from .eval.blender import have_blender
    from .eval.evaluate import evaluate_folder, evaluate_synthetic
    from .eval.report import bars_png, markdown, sheet_png
    from .io.files import write_atomic
    from .predict import ARMS_DOWN, FACING, ORIENTERS, WEIGHTS, shipped

    data, output = Path(data), Path(output)
    if not data.is_dir():
        raise InputError(f"{data}: not a folder of rigged characters")
    if output.suffix.lower() != ".md":
        raise InputError(f"{output}: the evaluation is written as a .md page")
    if blender and not have_blender():
        raise InputError("--blender: Blender is not installed (apt-get install blender python3-numpy)")
    predictor = shipped(weights=weights)
    rows = evaluate_folder(data, predictor, blender=blender)
    if not rows:
        raise InputError(f"{data}: no rigged GLB/VRM character with a hips joint found")
    synth = evaluate_synthetic(predictor, synthetic) if synthetic else []
    figures_dir = output.parent / "images"
    figures_dir.mkdir(parents=True, exist_ok=True)
    stem = output.stem
    figures = {"Per character: joint and weight errors": bars_png(figures_dir / f"{stem}_bars.png", rows),
               "Predicted vs true skeletons and weights": sheet_png(figures_dir / f"{stem}_sheet.png", rows)}
    meta = {"command": command, "machine": f"{platform.machine()}, 2 CPU cores, no GPU", "data": str(data),
            "weights": str(Path(weights or WEIGHTS).name), "orienter": ORIENTERS["standard"].name,
            "arms_down": ARMS_DOWN["standard"].name, "facing": FACING.name,
            "trained_on": sorted(predictor.model.trained_on)}
    page = markdown(rows, synth, meta, {t: str(p.relative_to(output.parent)) for t, p in figures.items()})
    write_atomic(output, page.encode())
    plain = [{k: v for k, v in r.items() if not k.startswith("_")} for r in rows + synth]
    write_atomic(output.with_suffix(".json"), json.dumps({"meta": meta, "rows": plain}, indent=1).encode())
    return {"rows": plain, "page": output}


def splats_as_points(splats: Splats) -> Mesh:
    """A point-primitive Mesh of splat centres (with colours) for GLB export and viewing."""
    colors = None if splats.colors is None else np.c_[splats.colors, np.ones(splats.n_splats)]
    return Mesh.one_part(splats.positions, np.zeros((0, 3), np.int64), Frame(splats.frame.path, "glb"), "splats",
                         colors=colors)


def describe(path: str | Path) -> dict:
    """What a file holds: meshes, vertices, faces, splats, skins, joints, animations, frame."""
    character = read_character(path)
    info = {"file": str(path), "format": character.frame.format, "up_axis": character.frame.up, "facing": character.frame.facing,
            "unit": character.frame.unit}
    if isinstance(character, Splats):
        info.update(kind="gaussian splats" if character.is_gaussian else "point cloud", splats=character.n_splats)
        points = character.positions
    else:
        info.update(kind="mesh", parts=len(character.parts), vertices=character.n_verts, faces=len(character.faces),
                    materials=len(character.materials),
                    textures=sum(len(m.textures) for m in character.materials))
        points = character.vertices
    info["bounds"] = [points.min(0).round(4).tolist(), points.max(0).round(4).tolist()]
    rig = character.rig
    if rig is not None:
        info.update(joints=rig.n_joints, standard_joints=sum(s is not None for s in rig.standard_names()),
                    skinned_vertices=int((rig.weights.sum(1) > 0).sum()),
                    animations=[{"name": c.name, "frames": c.n_frames, "seconds": round(float(c.times[-1]), 3)} for c in rig.clips])
    return info


def preview_file(path: str | Path, output: str | Path, motion: str | None = None, n_frames: int = 4) -> Path:
    """A PNG of the character (rest pose, or ``n_frames`` frames of ``motion``) with its skeleton."""
    from .eval.preview import preview_png
    from .geometry import kinematics

    output = Path(output)
    if output.suffix.lower() != ".png":
        raise InputError(f"{output}: previews are written as .png")
    character = read_character(path)
    points = character.positions if isinstance(character, Splats) else character.vertices
    faces = np.zeros((0, 3), np.int64) if isinstance(character, Splats) else character.faces
    rig = character.rig
    if rig is None:
        frames, parents, titles = [(points, np.zeros((0, 3)))], np.zeros(0, int), ["no rig"]
    elif motion is None:
        frames, parents, titles = [(points, rig.heads)], rig.parents, ["bind pose"]
    else:
        clip = retargeted(load_motion(motion), rig, True, path)
        local = clip.local_matrices()
        picks = np.linspace(0, clip.n_frames - 1, n_frames).round().astype(int)
        frames = [(rig.deform(points, local[t]), kinematics.global_transforms(local[t], rig.parents)[:, :3, 3]) for t in picks]
        parents, titles = rig.parents, [f"{clip.name} {clip.times[t]:.2f} s" for t in picks]
    output.parent.mkdir(parents=True, exist_ok=True)
    return preview_png(output, frames, faces, parents, titles)


def load_bones(spec: str | Path) -> Rig:
    """A skeleton to skin with: a rigged file's joints (weights dropped; its unweighted joints stay off) or a
    skeleton spec (shipped name or JSON path) at its template positions. The returned rig has one dummy weight row."""
    from .rigs import rig_from_bones
    from .skeleton import SHIPPED, load_skeleton

    if str(spec) in SHIPPED or str(spec).lower().endswith(".json"):
        s = load_skeleton(spec)
        return rig_from_bones(s, s.heads, s.tails, np.ones((1, s.n_bones), np.float32) / s.n_bones)
    source = read_character(spec)
    if source.rig is None:
        raise InputError(f"{spec}: has no skeleton (give a rigged GLB/VRM/FBX or a skeleton .json)")
    rig = source.rig
    used = rig.weights.sum(0) > 0
    return replace(rig, weights=(used / used.sum())[None].astype(np.float32), pose=None, clips=())


def skin_file(input: str | Path, skeleton: str | Path, output: str | Path, off: tuple[str, ...] = (),
              influences: int = 4, symmetric: bool = False, smooth: int = 0) -> tuple[Path, tuple[str, ...]]:
    """Weights for a given skeleton by bone heat, written as a rigged GLB (or rigged splat PLY); returns the path
    and the solver's warnings."""
    from .skeleton import mirror_names
    from .skinning.heat import HeatOptions, heat_weights

    output = check_output(output, [input, skeleton])
    character = read_character(input)
    bones = load_bones(skeleton)
    unknown = [n for n in off if n not in bones.names]
    if unknown:
        raise InputError(f"{skeleton}: no bone named {', '.join(unknown)} (for --off)")
    active = (bones.weights[0] > 0) & ~np.isin(bones.names, off)
    points = character.positions if isinstance(character, Splats) else character.vertices
    faces = None if isinstance(character, Splats) else character.faces
    mirror = np.array([bones.names.index(m) for m in mirror_names(bones.names)])
    try:
        result = heat_weights(points, faces, bones.heads, bones.tails, active=active, mirror=mirror,
                              options=HeatOptions(influences=influences, symmetric=symmetric, smooth=smooth))
    except ValueError as err:
        raise InputError(f"{skeleton}: {err}") from None
    return write_rigged(output, character, replace(bones, weights=result.weights), influences), result.warnings


def generate_data(out: str | Path, n: int, seed: int = 0, shard_size: int = 256, global_rotation: bool = False,
                  stylise: float = 1.0, real: str | Path | None = None, accessories: float = 0.5,
                  extra_bones: bool = False, motions: tuple = ()) -> list[Path]:
    """Synthetic training samples into shard files (see `data.shards`); from real rigged characters with ``real``."""
    from .data.shards import write_shards
    from .data.synthetic import SampleConfig

    if n <= 0 or shard_size <= 0:
        raise InputError(f"--n and --shard-size must be positive (got {n}, {shard_size})")
    if real is not None and not Path(real).is_dir():
        raise InputError(f"{real}: not a folder of rigged characters")
    clips = [load_motion(m) for spec in motions
             for m in (sorted(Path(spec).glob("*.bvh")) if Path(spec).is_dir() else [spec])]
    config = SampleConfig(global_rotation=global_rotation, stylise=stylise, accessories=accessories, extra_bones=extra_bones)
    try:
        return write_shards(out, n, seed, shard_size, config, real=real, motions=clips)
    except ValueError as err:
        raise InputError(str(err)) from None


def preview_data(folder: str | Path, output: str | Path, n: int = 16, glb_dir: str | Path | None = None) -> list[Path]:
    """A contact sheet of the first ``n`` samples of a shard folder; with ``glb_dir``, the first few samples' bodies
    as rigged GLBs playing the built-in walk."""
    from .data.shards import ShardDataset
    from .eval.preview import sample_sheet_png
    from .skeleton import load_skeleton

    try:
        data = ShardDataset(folder)
    except FileNotFoundError as err:
        raise InputError(str(err)) from None
    samples = [data[i] for i in range(min(n, len(data)))]
    written = [sample_sheet_png(output, samples, load_skeleton("standard").parents)]
    if glb_dir is not None:
        from .data.bodies import AnnyBodies, stylised
        from .rigs import rig_from_bones

        bodies = AnnyBodies()
        for i, s in enumerate(s for s in samples[:4] if s["phenotype"][0] >= 0):
            body = stylised(bodies.bodies(s["phenotype"][None].astype(np.float64))[0], s["bone_scales"].astype(np.float64))
            mesh = Mesh.one_part(body.vertices, body.faces, Frame(f"sample{i}", "glb", unit="m"))
            rig = rig_from_bones(body.skeleton, body.heads, body.tails, body.weights)
            rig = rig.with_clips([retarget(load_motion("walk"), rig)])
            written.append(write_glb(Path(glb_dir) / f"sample_{i:02d}.glb", mesh, rig))
    return written


def train_model(config: str | Path, **overrides) -> Path:
    """Run or resume training from a JSON config (see `train.TrainConfig`)."""
    from .train import TrainConfig, main

    try:
        cfg = TrainConfig.load(config, **overrides)
    except (FileNotFoundError, ValueError, TypeError) as err:
        raise InputError(f"{config}: {err}") from None
    return main(cfg)
