"""Writes the weighted average of shipped-format weight files of one model (a model soup: fine-tunes of one parent
average into one model; a fine-tune averaged with its parent trades what it gained against what it lost).

    .venv/bin/python tools/soup.py A.pt B.pt [--mix 0.5] -o OUT.pt

``--mix`` is B's share. The model config and real training characters are A's (they must be the same model); the
meta records the parents and the mix.
"""

import argparse
from pathlib import Path

import torch


def soup(a: dict, b: dict, mix: float) -> dict:
    """The fp16 state ``(1 - mix)·a + mix·b`` of two exported weight files' contents."""
    if a["model_config"] != b["model_config"] or a["model"].keys() != b["model"].keys():
        raise ValueError("the two files hold different models")
    state = {k: ((1 - mix) * v.float() + mix * b["model"][k].float()).half() if v.is_floating_point() else v
             for k, v in a["model"].items()}
    return {**a, "model": state}


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("a", type=Path)
    parser.add_argument("b", type=Path)
    parser.add_argument("--mix", type=float, default=0.5)
    parser.add_argument("-o", "--out", type=Path, required=True)
    args = parser.parse_args()
    a, b = (torch.load(p, map_location="cpu", weights_only=False) for p in (args.a, args.b))
    try:
        out = soup(a, b, args.mix)
    except ValueError as error:
        raise SystemExit(f"{args.a}, {args.b}: {error}")
    out["meta"] = {**a["meta"], "soup": {"a": str(args.a), "b": str(args.b), "mix": args.mix}}
    trained = set(a["meta"].get("real_trained_on", [])) | set(b["meta"].get("real_trained_on", []))
    out["meta"]["real_trained_on"] = sorted(trained)
    tmp = args.out.with_suffix(".tmp")
    torch.save(out, tmp)
    tmp.replace(args.out)


if __name__ == "__main__":
    main()
