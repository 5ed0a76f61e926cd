"""Writes the weighted average of shipped-format weight files of one model (a model soup: fine-tunes of one parent
average into one model; a fine-tune averaged with its parent trades what it gained against what it lost).

    .venv/bin/python tools/soup.py A.pt B.pt [C.pt ...] [--mix 0.5] -o OUT.pt

``--mix`` (0..1) is the share of the files after A, split equally among them (with two files, B's share; five
files at 0.8 average uniformly). The model config is A's (all must hold the same model); the real characters it
was trained on are all files' (so held-out scores leave out any's); the meta records the parents and the shares.
"""

import argparse
import io
from pathlib import Path

import torch

from animatable.io.files import write_atomic


def soup(files: list[dict], shares: list[float], names: list[str]) -> dict:
    """The exported-weights file holding the ``shares``-weighted sum (fp16) of such files' contents."""
    a = files[0]
    if any(f["model_config"] != a["model_config"] or f["model"].keys() != a["model"].keys() for f in files[1:]):
        raise ValueError("the files hold different models")
    state = {k: sum(s * f["model"][k].float() for s, f in zip(shares, files)).half() if v.is_floating_point() else v
             for k, v in a["model"].items()}
    trained = {n for f in files for n in f["meta"].get("real_trained_on", ())}
    meta = {**a["meta"], "real_trained_on": sorted(trained), "soup": [[n, s] for n, s in zip(names, shares)]}
    return {**a, "model": state, "meta": meta}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", type=Path, nargs="+", help="A.pt, then the files mixed into it")
    parser.add_argument("--mix", type=float, default=0.5, help="the share of the files after A, 0..1 (default 0.5)")
    parser.add_argument("-o", "--out", type=Path, required=True)
    args = parser.parse_args()
    if len(args.files) < 2:
        parser.error("give at least two weight files")
    if not 0 <= args.mix <= 1:
        parser.error(f"--mix {args.mix}: must lie in 0..1")
    if args.out.resolve() in {p.resolve() for p in args.files}:
        parser.error(f"{args.out}: is an input; write the soup to a new file")
    rest = len(args.files) - 1
    shares = [1 - args.mix] + [args.mix / rest] * rest
    try:
        files = [torch.load(p, map_location="cpu", weights_only=False) for p in args.files]
        out = soup(files, shares, [str(p) for p in args.files])
    except (OSError, ValueError, KeyError) as error:
        raise SystemExit(f"{', '.join(map(str, args.files))}: {error}")
    buffer = io.BytesIO()
    torch.save(out, buffer)
    write_atomic(args.out, buffer.getvalue())


if __name__ == "__main__":
    main()
