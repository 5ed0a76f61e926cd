"""Command line: parse, call `pipeline`, report. User mistakes end in a one-line error and exit code 2."""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from . import pipeline
from .io import InputError
from .skeleton import SpecError


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="animatable", description="Make 3D humanoid characters animation-ready.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    info = sub.add_parser("info", help="what a file holds: meshes, vertices, splats, skins, joints, animations")
    info.add_argument("file", type=Path)
    info.add_argument("--json", action="store_true", help="print JSON instead of a table")

    anim = sub.add_parser("animate", help="play a motion on a rigged character and export it")
    anim.add_argument("rigged", type=Path, help="rigged GLB/VRM/FBX, or a rigged splat PLY with its .skeleton.json")
    anim.add_argument("--motion", "-m", required=True, help="a BVH file or a built-in motion: " + ", ".join(pipeline.MOTIONS))
    anim.add_argument("-o", "--output", required=True, type=Path, help="output .glb (or .fbx with Blender; .ply for splats)")
    anim.add_argument("--in-place", action="store_true", help="keep the character on the spot (no horizontal root motion)")
    anim.add_argument("--frame", type=int, default=None, help="splats: write one posed frame as PLY instead of a clip")

    skin = sub.add_parser("skin", help="blend weights for a given skeleton by bone heat (meshes, multi-part meshes, splats)")
    skin.add_argument("input", type=Path, help="mesh (GLB/glTF/VRM/OBJ/PLY/STL/FBX), 3DGS .ply or point cloud")
    skin.add_argument("--skeleton", "-s", required=True,
                      help="a rigged GLB/VRM/FBX whose joints to use, a skeleton .json, or a shipped spec (standard, ears-tail)")
    skin.add_argument("-o", "--output", required=True, type=Path, help="rigged .glb (or .fbx; .ply for splats)")
    skin.add_argument("--influences", type=int, choices=(4, 8), default=4, help="joints kept per vertex")
    skin.add_argument("--off", nargs="*", default=[], metavar="BONE", help="bones that take no weight (end joints, helpers)")
    skin.add_argument("--symmetric", action="store_true", help="mirror-average the weights of a symmetric character")
    skin.add_argument("--smooth", type=int, default=0, metavar="N", help="extra weight-smoothing iterations")

    data = sub.add_parser("data", help="synthetic training data: generate shards, preview them")
    data_sub = data.add_subparsers(dest="data_command", required=True, metavar="ACTION")
    gen = data_sub.add_parser("generate", help="write N samples with exact ground truth to sharded .npz files")
    gen.add_argument("--n", type=int, required=True, help="number of samples")
    gen.add_argument("--seed", type=int, default=0)
    gen.add_argument("--out", type=Path, required=True, help="output folder")
    gen.add_argument("--shard-size", type=int, default=256)
    gen.add_argument("--global-rotation", action="store_true", help="rotate whole bodies arbitrarily (coarse-stage data)")
    gen.add_argument("--stylise", type=float, default=1.0, help="strength of cartoon proportions, 0 for realistic only")
    gen.add_argument("--accessories", type=float, default=0.5, help="chance scale for clothes, hair, props, mesh variety (0: none)")
    gen.add_argument("--extra-bones", action="store_true", help="grow ears and a tail (ears-tail skeleton, 61 bones)")
    gen.add_argument("--motions", nargs="*", default=[], metavar="BVH",
                     help="BVH files, folders of them or built-in names: half of the posed samples take their frames")
    gen.add_argument("--real", type=Path, default=None, metavar="DIR",
                     help="draw bodies from your own rigged GLB/VRM characters instead of the anny body")
    look = data_sub.add_parser("preview", help="contact sheet of samples (and a few as rigged GLBs with --glb)")
    look.add_argument("folder", type=Path)
    look.add_argument("-o", "--output", type=Path, required=True, help="sheet .png")
    look.add_argument("--n", type=int, default=16)
    look.add_argument("--glb", type=Path, default=None, metavar="DIR", help="also write 4 samples as walking GLBs here")

    train = sub.add_parser("train", help="train the rigger (configs in animatable/configs/); resumes from OUT/ckpt.pt")
    train.add_argument("--config", type=Path, required=True)
    train.add_argument("--steps", type=int, default=None, help="override the config's step count")
    train.add_argument("--out", default=None, help="override the config's run folder")

    demo = sub.add_parser("demo", help="animate the bundled sample character with the built-in walk")
    demo.add_argument("-o", "--output", type=Path, default=Path("out/demo.glb"))

    prev = sub.add_parser("preview", help="PNG of a character and its skeleton (front and side), optionally mid-motion")
    prev.add_argument("file", type=Path)
    prev.add_argument("-o", "--output", required=True, type=Path)
    prev.add_argument("--motion", "-m", default=None, help="show frames of this motion (BVH or built-in name)")
    prev.add_argument("--frames", type=int, default=4, help="how many frames of the motion to show")
    return parser


def _print_info(info: dict) -> None:
    width = max(len(k) for k in info)
    for key, value in info.items():
        if key == "animations":
            value = ", ".join(f"{a['name']} ({a['frames']} frames, {a['seconds']} s)" for a in value) or "none"
        print(f"{key:<{width}}  {value}")


def run(args: argparse.Namespace) -> int:
    if args.command == "info":
        info = pipeline.describe(args.file)
        print(json.dumps(info, indent=1)) if args.json else _print_info(info)
    elif args.command == "animate":
        start = time.perf_counter()
        out = pipeline.animate_file(args.rigged, args.motion, args.output, in_place=args.in_place, frame=args.frame)
        print(f"wrote {out} ({time.perf_counter() - start:.1f} s)")
    elif args.command == "skin":
        start = time.perf_counter()
        out, warnings = pipeline.skin_file(args.input, args.skeleton, args.output, off=tuple(args.off),
                                           influences=args.influences, symmetric=args.symmetric, smooth=args.smooth)
        for line in warnings:
            print(f"animatable: warning: {line}", file=sys.stderr)
        print(f"wrote {out} ({time.perf_counter() - start:.1f} s)")
    elif args.command == "data" and args.data_command == "generate":
        start = time.perf_counter()
        paths = pipeline.generate_data(args.out, args.n, args.seed, args.shard_size, args.global_rotation, args.stylise,
                                       args.real, args.accessories, args.extra_bones, tuple(args.motions))
        seconds = time.perf_counter() - start
        print(f"wrote {args.n} samples in {len(paths)} shards to {args.out} ({seconds:.1f} s, {args.n / seconds:.1f} samples/s)")
    elif args.command == "data":
        for path in pipeline.preview_data(args.folder, args.output, args.n, args.glb):
            print(f"wrote {path}")
    elif args.command == "train":
        out = pipeline.train_model(args.config, steps=args.steps, out=args.out)
        print(f"trained: {out}")
    elif args.command == "demo":
        start = time.perf_counter()
        out = pipeline.animate_file(pipeline.SAMPLE, "walk", args.output)
        print(f"wrote {out.resolve()} ({time.perf_counter() - start:.1f} s): the sample character walking; "
              f"open it in Blender or any glTF viewer")
    elif args.command == "preview":
        out = pipeline.preview_file(args.file, args.output, args.motion, args.frames)
        print(f"wrote {out}")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return run(args)
    except (InputError, SpecError) as err:
        print(f"animatable: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("animatable: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
