"""Writes the weighted average of shipped-format weight files of one model (a model soup: fine-tunes of one parent
average into one model; a fine-tune averaged with its parent trades what it gained against what it lost).

    .venv/bin/python tools/soup.py A.pt B.pt [--mix 0.5] -o OUT.pt

``--mix`` (0..1) is B's share. The model config is A's (both must hold the same model); the real characters it was
trained on are both files' (so held-out scores leave out either's); the meta records the parents and the mix.
"""

import argparse
import io
from pathlib import Path

import torch

from animatable.io.files import write_atomic


def soup(a: dict, b: dict, mix: float, names: tuple[str, str]) -> dict:
    """The exported-weights file holding ``(1 - mix)·a + mix·b`` (fp16) of two such files' contents."""
    if a["model_config"] != b["model_config"] or a["model"].keys() != b["model"].keys():
        raise ValueError("the two files hold different models")
    state = {k: ((1 - mix) * v.float() + mix * b["model"][k].float()).half() if v.is_floating_point() else v
             for k, v in a["model"].items()}
    trained = {*a["meta"].get("real_trained_on", ()), *b["meta"].get("real_trained_on", ())}
    meta = {**a["meta"], "real_trained_on": sorted(trained), "soup": {"a": names[0], "b": names[1], "mix": mix}}
    return {**a, "model": state, "meta": meta}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--mix", type=float, default=0.5, help="B's share, 0..1 (default 0.5)")
    parser.add_argument("-o", "--out", type=Path, required=True)
    args = parser.parse_args()
    if not 0 <= args.mix <= 1:
        parser.error(f"--mix {args.mix}: must lie in 0..1")
    if args.out.resolve() in (args.a.resolve(), args.b.resolve()):
        parser.error(f"{args.out}: is an input; write the soup to a new file")
    try:
        a, b = (torch.load(p, map_location="cpu", weights_only=False) for p in (args.a, args.b))
        out = soup(a, b, args.mix, (str(args.a), str(args.b)))
    except (OSError, ValueError, KeyError) as error:
        raise SystemExit(f"{args.a}, {args.b}: {error}")
    buffer = io.BytesIO()
    torch.save(out, buffer)
    write_atomic(args.out, buffer.getvalue())


if __name__ == "__main__":
    main()
