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
from .skinning import WEIGHT_SOURCES


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="animatable", description="Make 3D humanoid characters animation-ready.")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    info = sub.add_parser("info", help="what a file holds: meshes, vertices, splats, skins, joints, animations")
    info.add_argument("file", type=Path)
    info.add_argument("--json", action="store_true", help="print JSON instead of a table")

    rig = sub.add_parser("rig", help="rig a humanoid mesh or splats in any pose: skeleton, weights, T-pose, motion")
    rig.add_argument("input", help="mesh (GLB/glTF/VRM/OBJ/PLY/STL/FBX), 3DGS .ply or point cloud; or a folder or glob to rig many")
    rig.add_argument("-o", "--output", required=True, type=Path,
                     help="rigged .glb (or .fbx with Blender; .ply for splats); a folder when rigging many")
    rig.add_argument("--skeleton", "-s", default="standard", help="standard (52 Mixamo bones), ears-tail, or a skeleton .json")
    rig.add_argument("--no-fingers", action="store_true", help="merge finger weights into the hands (Mixamo's 22+ bones)")
    rig.add_argument("--keep-pose", action="store_true", help="bind in the input pose instead of the T-pose")
    rig.add_argument("--upright", action="store_true",
                     help="the character stands upright in the file: do not search which way is up (use it when an "
                          "upright character comes out stood on its side or head); which way it faces is still checked")
    rig.add_argument("--up", choices=("Y", "Z"), default=None,
                     help="the file's up axis, where its reader guesses wrong (a Z-up OBJ): read so, and stand it that way up")
    rig.add_argument("--pose", choices=("input", "rest"), default="input",
                     help="the pose the file opens in: the input's (default) or the T-pose")
    rig.add_argument("--weights", choices=WEIGHT_SOURCES, default="learned",
                     help="blend weights from the network, by bone heat on the predicted skeleton, or their mean "
                          "(blend: the closest to artists' weights, but slower on big meshes, as heat is)")
    rig.add_argument("--influences", type=int, choices=(4, 8), default=4, help="joints kept per vertex")
    rig.add_argument("--motion", "-m", default=None, help="also carry this motion: a BVH file or a built-in name (animatable motions)")
    rig.add_argument("--report", nargs="?", const="", default=None, metavar="JSON",
                     help="write a JSON report (bones, confidence, warnings, timings); without a path, next to each output")
    rig.add_argument("--quiet", "-q", action="store_true", help="no progress bar (stages of one file, files of a batch)")

    sub.add_parser("motions", help="list the built-in motions")

    srv = sub.add_parser("serve", help="the local web app: drop a character, see its bones and weights, play motions")
    srv.add_argument("--host", default="127.0.0.1", help="interface to listen on (default: this machine only)")
    srv.add_argument("--port", type=int, default=7860)
    srv.add_argument("--workdir", type=Path, default=None, help="job folder (default: a new temporary folder)")
    srv.add_argument("--max-upload-mb", type=float, default=200.0)
    srv.add_argument("--ttl", type=float, default=3600.0, metavar="SECONDS", help="delete finished jobs after this long")
    srv.add_argument("--queue", type=int, default=8, help="uploads that may wait; more are refused until one finishes")

    ev = sub.add_parser("eval", help="score the rigger on rigged characters against their own rigs and the baselines")
    ev.add_argument("--data", required=True, type=Path, help="folder of rigged GLB/VRM characters")
    ev.add_argument("-o", "--output", type=Path, default=Path("docs/evaluation.md"),
                    help="Markdown page (a .json of every row and PNG figures in images/ beside it)")
    ev.add_argument("--synthetic", type=int, default=0, metavar="N", help="also N held-out synthetic samples (needs anny)")
    ev.add_argument("--blender", action="store_true", help="add Blender's automatic weights as a baseline (needs Blender)")
    ev.add_argument("--weights", type=Path, default=None, help="rigging network weights to score (default: the shipped ones); "
                    "orientation stays with the shipped orient_cpu.pt")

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

    demo = sub.add_parser("demo", help="rig the bundled sample character (a static mesh) and make it walk")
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
    elif args.command == "rig":
        return _rig(args)
    elif args.command == "serve":
        import uvicorn

        from .app.assets import have_assets
        from .app.server import create_app

        if not have_assets():
            raise InputError("the viewer's three.js is missing: run `make serve` once (it copies it from npm)")
        if args.host not in ("127.0.0.1", "localhost", "::1"):
            print(f"animatable: warning: listening on {args.host}: anyone who can reach it can upload files", file=sys.stderr)
        app = create_app(args.workdir, args.max_upload_mb, args.ttl, args.queue)
        print(f"animatable: open http://{args.host}:{args.port}/ (Ctrl-C to stop)")
        uvicorn.run(app, host=args.host, port=args.port, log_level="warning")
    elif args.command == "eval":
        command = "animatable " + " ".join(args.argv)                     # as typed, however it was started
        result = pipeline.evaluate(args.data, args.output, args.synthetic, args.blender, args.weights, command)
        print(f"wrote {result['page']} ({len(result['rows'])} rows)")
    elif args.command == "motions":
        from .data.motions import DESCRIPTIONS

        for name, text in DESCRIPTIONS.items():
            print(f"{name:<12} {text}")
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
        result = pipeline.rig_file(pipeline.SAMPLE, args.output, motion="walk")
        print(f"wrote {args.output.resolve()} ({time.perf_counter() - start:.1f} s): the sample character rigged "
              f"({len(result.rig.names)} bones) and walking; open it in Blender or any glTF viewer")
    elif args.command == "preview":
        out = pipeline.preview_file(args.file, args.output, args.motion, args.frames)
        print(f"wrote {out}")
    return 0


def stance_note(report: dict) -> str:
    """What the rig did to read the character the way it stands ("" when nothing): stood up, turned to face
    forward (it stood sideways), turned round, levelled (it leant), read again at another size (its first rig tore
    the T-pose), read again with its arms down (by the arms-down network), read again with its arms raised (they hung
    in a stance), its base bound to a joint of its own (it stood on one)."""
    stood = "turned to face forward" if report.get("turned_sideways") else "stood up"
    way_back = "--upright keeps it as the file stands"                    # where the search was wrong
    done = ([f"{stood} ({report['turned_deg']:.0f}°; {way_back})"] if report.get("turned_deg") else []) + \
           (["turned round (it faced away)"] if report.get("turned_around") else []) + \
           ([f"levelled ({report['levelled_deg']:.0f}°)"] if report.get("levelled_deg") else []) + \
           ([f"read again at another size (frame {report['reframed']})"] if report.get("reframed") else []) + \
           (["read again with its arms down (arms_down_cpu.pt)"] if report.get("arms_down") else []) + \
           (["read again with its arms raised (it stood in an A-pose)"] if report.get("arms_raised") else []) + \
           ([f"its base ({report['pedestal']} vertices) bound to a joint of its own, \"base\", that no motion moves"]
            if report.get("pedestal") else [])
    return "".join(f"; {d}" for d in done)


def _rig(args: argparse.Namespace) -> int:
    from .rigging import RigOptions

    options = RigOptions(fingers=not args.no_fingers, keep_pose=args.keep_pose, weights=args.weights, influences=args.influences,
                         upright=args.upright, up=args.up)
    many = Path(args.input).is_dir() or any(c in args.input for c in "*?[")
    if many:
        inputs = pipeline.rig_inputs(args.input)
        written, failed = pipeline.rig_batch(inputs, args.output, args.skeleton, options, args.motion, args.pose,
                                             reports=args.report is not None, progress=not args.quiet)
        for path, err in failed:
            print(f"animatable: failed: {err}", file=sys.stderr)
        print(f"rigged {len(written)} of {len(inputs)} files into {args.output}" + (f"; {len(failed)} failed" if failed else ""))
        return 1 if failed else 0
    from tqdm import tqdm

    from .rigging import REFRAME, STAGES

    report = None if args.report is None else Path(args.report or args.output.with_suffix(".report.json"))
    stages = ["read", *STAGES, "write"]
    with tqdm(total=len(stages), desc=Path(args.input).name, unit="stage", postfix=stages[0], disable=args.quiet,
              leave=False, mininterval=0) as bar:
        def step(done):                                                     # show the stage now running
            if done == REFRAME:                                             # a doubted rig, read again: no step
                return bar.set_postfix_str("reading again at other sizes")
            later = stages[stages.index(done) + 1:]
            bar.set_postfix_str(later[0] if later else "done", refresh=False)
            bar.update()

        result = pipeline.rig_file(args.input, args.output, args.skeleton, options, args.motion, args.pose, report,
                                   progress=step)
    for line in result.report["warnings"]:
        print(f"animatable: warning: {line}", file=sys.stderr)
    seconds = sum(result.report["timings"].values())
    print(f"wrote {args.output} ({len(result.rig.names)} bones, {result.report['vertices']} vertices, {seconds:.2f} s"
          f"{stance_note(result.report)})")
    return 0


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    args.argv = sys.argv[1:] if argv is None else list(argv)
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
