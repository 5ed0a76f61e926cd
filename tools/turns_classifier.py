"""The turn classifier's training (`model.turns`, shipped as animatable/weights/facing_cpu.pt, the facing check's
last word, `orientation.faced`): the fine stage's shape encoder fine-tuned, whole, with a pooled head that names
which of the 24 quarter turns a character was turned by from standing up facing +Z. Unlike
`tools/orientation_head.py` (a head on frozen latents, thirty-third session) the encoder learns too.

    .venv/bin/python tools/turns_classifier.py data OUT.npz --seed 7000 --n 1500        # surface samples (needs anny)
    .venv/bin/python tools/turns_classifier.py data OUT.npz --real ../shared/data/characters/humanoid   # or the dev
                                                # set's characters the fine stage was trained on, kitbashed
    .venv/bin/python tools/turns_classifier.py train OUT.pt DATA.npz [DATA.npz ...] --minutes 55 [--init CKPT.pt]
    .venv/bin/python tools/turns_classifier.py facing CHECKPOINT.pt [--synthetic 100 [--stance 1] [--data-seeds 30000,50000]]
                                                [--stances 0,45,75]
    .venv/bin/python tools/turns_classifier.py export CHECKPOINT.pt [--out FILE]        # fp16, as shipped

``data`` stores upright synthetic characters in the data engine's poses and builds (`benchmarks/tables.py`'s
`synthetic_meshes`: chibi, short-legged and animal-part shares) as 4,096 surface samples with normals. ``train``
turns each by a random quarter turn and up to 20° more, mirrors half of them, drops the normals of a fifth, and
holds out every 20th character. ``facing`` reads the dev set's rest input and posed inputs (pose seeds 0-1), each as
it stands and turned half round, with sample seeds 0-2, and scores the classifier as a facing cue: the log-odds of
"as it stands" against "turned half round", read both ways.

Result (forty-fifth session, 2 CPU cores, no GPU; ``data`` and ``train`` from development versions of this code:
the same data, head and schedule, other random streams for the turns; ``facing`` as here): data seeds 7,000 and 7,001, 1,500 each; 55 minutes, 2,509 steps of 16. Held-out synthetic characters turned
at random 59-65 % top-1 (still rising), upright 93 %. The dev set's turned inputs (the eval's, pose seeds 0-3): the
right turn first 23 of 48 (the orientation network's weight entropy: 32), among the first four 45 (41); as the
search's only candidates, through the whole search, no gain (docs/rigging.md, step 4). As a facing cue (``facing``):
101 of 108 pairs told apart, none wrong by 2 log-odds or more, 73 right by more than that — the platformer's and the
frog's posed inputs among them, which the present facing cues turn the wrong way. Held out (``--synthetic 100``):
188 of 200 told apart, wrong by 2, 3, 4 or more on 4, 2 and 0, right by 4 or more on 124: a cue to trust from
about 4 log-odds (`orientation.FACING_SURE`). That checkpoint shipped (``export``, forty-sixth session).

Second version (forty-seventh session, 2 CPU cores, no GPU; this code): ``data`` seeds 7,000 and 7,001 as before and
7,002 with ``--stance 1`` (1,500 characters, four in five standing in a stance, A-pose to arms down: the first
version misread the dev set's characters with their arms hung), then ``train --minutes 45 --init
animatable/weights/facing_cpu.pt``: 1,185 steps of 16, held-out top-1 0.70 (its own held-out rows, stances among
them). ``facing --stances 0,45,60,75,85`` (the dev set facing +Z with its arms hung, 180 readings): right 123 → 146,
wrong by 4 or more 9 → 3 (the cyberpunk character at 85°), right by 4 or more 31 → 63. ``facing``: 101 → 105 of 108
told apart, wrong by 2 or more on none, right by 4 or more 49 → 58. ``--synthetic 100``: 188 → 191 of 200, wrong by 4 or
more 0 → 2 (-4.1 and -4.9), right by 4 or more 124 → 149. Shipped as animatable/weights/facing_cpu.pt (``export``).
"""

import argparse
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch
from torch import nn

from animatable.data.poses import tilt
from animatable.geometry.rotations import QUARTER_TURNS
from animatable.model.network import load_rigger
from animatable.model.precision import autocast
from animatable.model.turns import TurnClassifier, TurnHead, load_turns
from animatable.predict import FACING, WEIGHTS, TurnReader, framed_batch
from animatable.rigging import surface_samples
from animatable.skeleton import load_skeleton
from animatable.train import export_weights, init_trained_on

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))   # tables: the dev set, synthetic meshes

MIRROR = np.diag([-1.0, 1.0, 1.0])


def encoder_and_head(checkpoint: Path | None = None):
    """The shipped fine stage's encoder (fp32) with a fresh head, or both from a ``train`` checkpoint or from shipped
    classifier weights (`predict.FACING`)."""
    rig = load_rigger(WEIGHTS, load_skeleton("standard")).float()
    head = TurnHead(rig.cfg.dim)
    if checkpoint is not None:
        state = torch.load(checkpoint, weights_only=False)
        if "model" in state:                                                # shipped: one TurnClassifier, fp16
            shipped = load_turns(checkpoint)
            state = {"encoder": shipped.encoder.state_dict(), "head": shipped.head.state_dict()}
        rig.encoder.load_state_dict(state["encoder"])
        head.load_state_dict(state["head"])
    return rig.encoder, head, rig.cfg


def turned_batch(points: np.ndarray, normals: np.ndarray, cfg, rng: np.random.Generator):
    """Samples (B, N, 3) and normals turned by random quarter turns (jittered, half mirrored, a fifth without normals),
    as network inputs, and the turns' indices (B,)."""
    k = rng.integers(len(QUARTER_TURNS), size=len(points))
    R = np.stack([QUARTER_TURNS[i] @ tilt(rng, 20.0) @ (MIRROR if rng.random() < 0.5 else np.eye(3)) for i in k])
    p, n = np.einsum("bij,bnj->bni", R, points), np.einsum("bij,bnj->bni", R, normals)
    n[rng.random(len(n)) < 0.2] = 0.0
    return (*framed_batch(p, n, cfg), torch.as_tensor(k))


def make_data(args):
    from tables import real_meshes, synthetic_meshes

    n_points = torch.load(WEIGHTS, weights_only=False)["model_config"]["n_points"]
    points, normals = [], []
    reader = type("Reader", (), {"n_points": n_points})()
    if args.real:                   # only those the fine stage was trained on: the others stay held out here too
        meshes = real_meshes(args.real, init_trained_on(WEIGHTS), args.seed, args.n, reader, args.kitbash,
                             stance=args.stance)
    else:
        meshes = synthetic_meshes(args.seed, args.n, reader, stance=args.stance)
    for i, (_, mesh, _) in enumerate(meshes):
        p, n = surface_samples(mesh, n_points, np.random.default_rng((args.seed, i)))
        points.append(p.astype(np.float32))
        normals.append(n.astype(np.float32))
    np.savez(args.out, points=np.stack(points), normals=np.stack(normals))


def train(args):
    torch.manual_seed(0)
    data = [np.load(f) for f in args.data]
    points = np.concatenate([d["points"] for d in data]).astype(np.float64)         # (S, N, 3)
    normals = np.concatenate([d["normals"] for d in data]).astype(np.float64)
    held = np.arange(len(points)) % 20 == 0
    train_rows, held_rows = np.flatnonzero(~held), np.flatnonzero(held)
    encoder, head, cfg = encoder_and_head(args.init)
    opt = torch.optim.AdamW([{"params": encoder.parameters(), "lr": 5e-5}, {"params": head.parameters(), "lr": 1e-3}],
                            weight_decay=0.01)
    rng, held_rng = np.random.default_rng(0), np.random.default_rng(1)
    held_batches = [turned_batch(points[r], normals[r], cfg, held_rng) for r in np.array_split(held_rows, -(-len(held_rows) // 16))]

    def held_accuracy() -> float:
        encoder.eval()
        head.eval()
        with torch.no_grad(), autocast():
            right = sum(int((head(encoder(x, n, i)).argmax(-1) == k).sum()) for x, n, i, k in held_batches)
        encoder.train()
        head.train()
        return right / len(held_rows)

    start, step = time.time(), 0
    while time.time() - start < args.minutes * 60:
        rows = rng.choice(train_rows, args.batch, replace=False)
        x, n, i, k = turned_batch(points[rows], normals[rows], cfg, rng)
        with autocast():
            logits = head(encoder(x, n, i))
        loss = nn.functional.cross_entropy(logits.float(), k)
        opt.zero_grad()
        loss.backward()
        opt.step()
        step += 1
        if step % 200 == 0:
            print(f"step {step} {time.time() - start:.0f} s loss {loss.item():.3f} held-out top-1 {held_accuracy():.3f}", flush=True)
            torch.save({"encoder": encoder.state_dict(), "head": head.state_dict(), "step": step}, args.out)
    torch.save({"encoder": encoder.state_dict(), "head": head.state_dict(), "step": step}, args.out)
    print(f"done: step {step}, held-out top-1 {held_accuracy():.3f}")


def classifier(checkpoint: Path) -> TurnClassifier:
    """The TurnClassifier of a ``train`` checkpoint (fp32, eval mode)."""
    encoder, head, cfg = encoder_and_head(checkpoint)
    model = TurnClassifier(cfg)
    model.encoder.load_state_dict(encoder.state_dict())
    model.head.load_state_dict(head.state_dict())
    return model.eval()


def facing(args):
    from animatable.eval.evaluate import character_rng, eval_inputs, stance_of
    from tables import DEV_SET, dev_bodies, synthetic_meshes

    reader = TurnReader(classifier(args.checkpoint))
    n_points = reader.model.cfg.n_points

    def pair(label: str, character) -> None:
        for seed in seeds:
            margins.append(reader.facing_odds(*surface_samples(character, n_points, np.random.default_rng(seed))))
            labels.append(label)
            print(f"{label} seed {seed}: {margins[-1]:+.2f}", flush=True)

    margins, labels, seeds = [], [], range(1) if args.synthetic else range(3)
    if args.synthetic:                                                      # held out: --data-seeds
        reader_like = type("Reader", (), {"n_points": n_points})()
        for data_seed in (int(x) for x in args.data_seeds.split(",")):
            for name, mesh, _ in synthetic_meshes(data_seed, args.synthetic, reader_like, stance=args.stance):
                pair(name, mesh)
    elif args.stances:                                                      # arms hung, facing +Z: odds should be > 0
        sk = load_skeleton("standard")
        for path, mesh, body, _ in dev_bodies(DEV_SET, sk):
            for angle in (float(a) for a in args.stances.split(",")):
                character, _ = stance_of(mesh, body, sk, angle)
                pair(f"{path.stem} arms {angle:.0f}°", character)
    else:
        for path, mesh, body, _ in dev_bodies(DEV_SET, load_skeleton("standard")):
            for pose in (0, 1):
                made, _ = eval_inputs(replace(mesh, rig=None), body, character_rng(path.stem, pose))
                for kind in ("rest", "posed") if pose == 0 else ("posed",):
                    pair(f"{path.stem} {kind} pose {pose}", made[kind][0])
    trained = tuple(init_trained_on(WEIGHTS))          # `data --real` trains on these: the others are held out
    for group, keep in (("all", np.ones(len(labels), bool)),
                        ("never trained on", np.array([not label.startswith(trained) for label in labels]))):
        m = np.array(margins)[keep]
        print(f"{group}: {len(m)} pairs: told apart {(m > 0).sum()}, wrong {(m < 0).sum()}; wrong by 2, 3, 4, 5 or more "
              f"{[int((m <= -t).sum()) for t in (2, 3, 4, 5)]}, right by 2, 3, 4, 5 or more "
              f"{[int((m >= t).sum()) for t in (2, 3, 4, 5)]}")


def export(args):
    """The checkpoint as shipped weights (fp16; `model.turns.load_turns` reads them, `predict.FACING`)."""
    step = torch.load(args.checkpoint)["step"]
    export_weights(classifier(args.checkpoint), args.out, {"from": str(args.checkpoint), "step": step, "init": WEIGHTS.name})
    print(f"wrote {args.out}")


def main():
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("data")
    p.add_argument("out", type=Path)
    p.add_argument("--seed", type=int, default=7000)
    p.add_argument("--n", type=int, default=1500)
    p.add_argument("--stance", type=float, default=0.0,
                   help="share of the posed characters standing in a stance, A-pose to arms down (data.poses.stance_pose)")
    p.add_argument("--real", type=Path, default=None,
                   help="a folder of rigged characters to pose instead of anny bodies: those the fine stage was trained on")
    p.add_argument("--kitbash", type=float, default=0.5, help="with --real: share with parts of the others grafted on")
    p = sub.add_parser("train")
    p.add_argument("out", type=Path)
    p.add_argument("data", type=Path, nargs="+")
    p.add_argument("--minutes", type=float, default=55)
    p.add_argument("--batch", type=int, default=16)
    p.add_argument("--init", type=Path, default=None,
                   help="a train checkpoint or shipped classifier weights to go on from (fresh optimiser)")
    p = sub.add_parser("facing")
    p.add_argument("checkpoint", type=Path)
    p.add_argument("--synthetic", type=int, default=0,
                   help="held-out synthetic characters per data seed (--data-seeds; sample seed 0) instead of the dev set")
    p.add_argument("--stance", type=float, default=0.0, help="with --synthetic: the share of posed ones in a stance")
    p.add_argument("--data-seeds", default="30000,50000", help="with --synthetic: the data seeds they are drawn from")
    p.add_argument("--stances", default="",
                   help="arm angles below horizontal (e.g. 0,45,60,75,85): the dev set facing +Z with its arms hung so")
    p = sub.add_parser("export")
    p.add_argument("checkpoint", type=Path)
    p.add_argument("--out", type=Path, default=FACING)
    args = parser.parse_args()
    torch.set_num_threads(2)
    {"data": make_data, "train": train, "facing": facing, "export": export}[args.command](args)


if __name__ == "__main__":
    main()
