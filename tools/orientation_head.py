"""Experiment, not shipped: can a small head on the orientation network's frozen shape latents say which axis of a
file is up (and which forward), better than the turn search's weight entropy (`orientation.stood_up`)?

The head (one transformer layer over the 256 latents and their positions, attention pooling, 6 + 6 logits) is
trained on surface samples (N = 4096) turned the way files come (`data.poses.whole_body_turn`: one of the 24
quarter turns jittered by up to 20°), a quarter of them without normals; it is scored on held-out synthetic samples
and on the dev set's humanoids (rest and posed, pose seeds 0-3 as `animatable eval` makes them) in all 24 quarter
turns, each jittered by up to 10°.

    .venv/bin/python tools/orientation_head.py samples OUT.npz --seed 60000 --n 3000              # default generator
    .venv/bin/python tools/orientation_head.py samples OUT.npz --seed 7000 --n 1500 --train-mix [--worker 0 --workers 2]
    .venv/bin/python tools/orientation_head.py real OUT.npz                                         # the dev set
    .venv/bin/python tools/orientation_head.py encode IN.npz OUT.pt --views 2 --seed 5 [--every-turn]
    .venv/bin/python tools/orientation_head.py train TRAIN.pt TEST.pt HEAD.pt --steps 3000
    .venv/bin/python tools/orientation_head.py score HEAD.pt LATENTS.pt [--names REAL.npz]

``--train-mix`` draws as `animatable train` does with animatable/configs/fine_cpu_s36.json (chibi, short-legged,
animal-part, shifted-joint and long-armed builds; a quarter the six real characters it trains on). ``--every-turn``
encodes each input in all 24 quarter turns (for scoring).

Result (thirty-third session; not shipped, so MODEL_CARD.md has no entry), 2 CPU cores, no GPU, from this code's
development version (the same data, head and steps; other random streams for turns and dropped normals): trained on 4,500 samples (3,000 by ``--train-mix``, 1,500 default) × 2 turns, 3,000
steps, the held-out synthetic samples (seed 30,000, 300 × 2 turns) had their up axis named right 93 %; the dev set's
84 inputs × 24 turns 82 % (the realistic humans 100 %, the chibi platformer 12 %, and upright inputs only 83 %).
Trained on the default generator alone (3,000 × 2, 1,500 steps): 94 % synthetic, 73 % real. Not reliable enough to
decide or veto a turn: the entropy search leaves 46 of 48 upright posed inputs as they stand
(benchmarks/results/posed_orientation.md).
"""

import argparse
import itertools

import numpy as np
import torch
from torch import nn

AXES = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)  # the labels


class Head(nn.Module):
    """Shape latents (B, M, C) and their unit-frame positions (B, M, 3) -> (B, 12) logits: which of AXES is up, then
    which is forward."""

    def __init__(self, dim: int = 192):
        super().__init__()
        self.pos = nn.Linear(3, dim)
        self.block = nn.TransformerEncoderLayer(dim, 4, 2 * dim, dropout=0.0, batch_first=True, norm_first=True)
        self.query = nn.Parameter(torch.randn(1, 1, dim) * 0.02)
        self.pool = nn.MultiheadAttention(dim, 4, batch_first=True)
        self.out = nn.Sequential(nn.LayerNorm(dim), nn.Linear(dim, 12))

    def forward(self, latents: torch.Tensor, positions: torch.Tensor) -> torch.Tensor:
        x = self.block(latents.float() + self.pos(positions))                   # (B, M, C)
        pooled, _ = self.pool(self.query.expand(len(x), -1, -1), x, x)          # (B, 1, C)
        return self.out(pooled[:, 0])


def labels(T: np.ndarray) -> tuple[int, int]:
    """(up, forward) indices into AXES of the turn T (3, 3) applied to an upright character facing +Z."""
    return int(np.argmax(AXES @ T[:, 1])), int(np.argmax(AXES @ T[:, 2]))


def samples(args):
    from animatable.data.shards import AnnySource, OnTheFlyDataset, sample_at
    from animatable.data.synthetic import SampleConfig
    from animatable.train import TrainConfig

    if args.train_mix:
        cfg = TrainConfig.load("animatable/configs/fine_cpu_s36.json")
        config = SampleConfig(n_points=4096, n_queries=16, chibi=cfg.chibi, short_legged=cfg.short_legged,
                              animal_parts=cfg.animal_parts, joint_shift=cfg.joint_shift, long_arms=cfg.long_arms)
        stream = iter(OnTheFlyDataset(args.seed, config, args.worker, args.workers, cfg.real_train, cfg.real_share,
                                      cfg.holdout))
    else:
        source, config = AnnySource(), SampleConfig(n_points=4096, n_queries=16)
        stream = (sample_at(source, args.seed, i, config) for i in itertools.count())
    drawn = list(itertools.islice(stream, args.n))
    np.savez(args.out, points=np.stack([s["points"] for s in drawn]).astype(np.float32),
             normals=np.stack([s["normals"] for s in drawn]).astype(np.float32))


def real(args):
    from dataclasses import replace
    from pathlib import Path

    from animatable.data.real import standard_body
    from animatable.eval.evaluate import character_rng, eval_inputs
    from animatable.io import read_character
    from animatable.rigging import surface_samples
    from animatable.skeleton import load_skeleton

    skeleton, points, normals, names = load_skeleton("standard"), [], [], []
    for path in sorted(Path(args.data).glob("*.glb")):
        mesh = read_character(path)
        body, _ = standard_body(mesh, skeleton)
        for seed in range(4):                                               # rest once (it is the same), posed 4 times
            inputs, _ = eval_inputs(replace(mesh, rig=None), body, character_rng(path.stem, seed))
            for kind in (["rest"] if seed else []) + ["posed"]:
                p, n = surface_samples(inputs[kind][0], 4096, np.random.default_rng(0))
                points.append(p); normals.append(n); names.append(f"{path.stem}/{kind}{seed}")
    np.savez(args.out, points=np.stack(points).astype(np.float32), normals=np.stack(normals).astype(np.float32),
             names=np.array(names))


def encode(args):
    from animatable.data.batches import latent_indices, unit_frame
    from animatable.data.poses import tilt, whole_body_turn
    from animatable.geometry.rotations import QUARTER_TURNS
    from animatable.model.network import load_rigger
    from animatable.model.precision import autocast
    from animatable.skeleton import load_skeleton

    rigger = load_rigger("animatable/weights/orient_cpu.pt", load_skeleton("standard"))
    encoder, frame, m = rigger.encoder.eval(), rigger.cfg.frame, rigger.cfg.n_latents
    data, rng = np.load(args.input), np.random.default_rng(args.seed)
    turns = ([[Q @ tilt(rng, 10.0) for Q in QUARTER_TURNS] for _ in data["points"]] if args.every_turn else
             [[whole_body_turn(rng) for _ in range(args.views)] for _ in data["points"]])
    jobs = [(i, T) for i in range(len(data["points"])) for T in turns[i]]
    latents, positions, ys = [], [], []
    for start in range(0, len(jobs), 8):
        units, idx, normals = [], [], []
        for i, T in jobs[start:start + 8]:
            p = data["points"][i] @ T.T
            centre, scale = unit_frame(p, frame)
            units.append(((p - centre) / scale).astype(np.float32))
            idx.append(latent_indices(units[-1], m))
            normals.append(data["normals"][i] @ T.T * (rng.random() >= 0.25 or args.every_turn))  # a quarter without
            ys.append(labels(T))
        units, idx = np.stack(units), np.stack(idx)
        with torch.no_grad(), autocast():
            latents.append(encoder(torch.as_tensor(units), torch.as_tensor(np.stack(normals), dtype=torch.float32),
                                   torch.as_tensor(idx)).float().half())
        positions.append(torch.as_tensor(np.take_along_axis(units, idx[..., None], 1)))
    torch.save((torch.cat(latents), torch.cat(positions), torch.as_tensor(ys)), args.out)


def logits(head: Head, latents: torch.Tensor, positions: torch.Tensor) -> torch.Tensor:
    with torch.no_grad():
        return torch.cat([head(latents[j:j + 256], positions[j:j + 256]) for j in range(0, len(latents), 256)])


def train(args):
    latents, positions, ys = torch.load(args.train)
    test = torch.load(args.test)
    torch.manual_seed(0)
    head = Head()
    opt = torch.optim.AdamW(head.parameters(), 1e-3, weight_decay=0.01)
    schedule = torch.optim.lr_scheduler.OneCycleLR(opt, 1e-3, total_steps=args.steps)
    for step in range(args.steps):
        i = torch.randint(len(latents), (64,))
        z = head(latents[i], positions[i])
        loss = nn.functional.cross_entropy(z[:, :6], ys[i, 0]) + nn.functional.cross_entropy(z[:, 6:], ys[i, 1])
        opt.zero_grad()
        loss.backward()
        opt.step()
        schedule.step()
        if step % 500 == 0 or step == args.steps - 1:
            z = logits(head, *test[:2])
            print(step, f"loss {loss.item():.3f}, held-out up {(z[:, :6].argmax(1) == test[2][:, 0]).float().mean():.3f}",
                  flush=True)
    torch.save(head.state_dict(), args.out)


def score(args):
    head = Head()
    head.load_state_dict(torch.load(args.head))
    latents, positions, ys = torch.load(args.latents)
    z = logits(head, latents, positions)
    up, forward = z[:, :6].argmax(1) == ys[:, 0], z[:, 6:].argmax(1) == ys[:, 1]
    print(f"up named right {up.float().mean():.3f}, forward {forward.float().mean():.3f}, both {(up & forward).float().mean():.3f}; "
          f"upright inputs' up {up[ys[:, 0] == 2].float().mean():.3f}")
    if args.names:
        inputs = np.load(args.names)["names"]
        names = np.repeat(inputs, len(ys) // len(inputs))                  # each input's turns in a row
        for character in sorted({n.split("/")[0] for n in names}):
            mine = torch.as_tensor([n.startswith(character + "/") for n in names])
            print(f"  {character}: up {int(up[mine].sum())}/{int(mine.sum())}, forward {int(forward[mine].sum())}/{int(mine.sum())}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("samples")
    p.add_argument("out")
    p.add_argument("--seed", type=int, required=True)
    p.add_argument("--n", type=int, required=True)
    p.add_argument("--train-mix", action="store_true")
    p.add_argument("--worker", type=int, default=0)
    p.add_argument("--workers", type=int, default=1)
    p = sub.add_parser("real")
    p.add_argument("out")
    p.add_argument("--data", default="../shared/data/characters/humanoid")
    p = sub.add_parser("encode")
    p.add_argument("input")
    p.add_argument("out")
    p.add_argument("--views", type=int, default=2)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--every-turn", action="store_true")
    p = sub.add_parser("train")
    p.add_argument("train")
    p.add_argument("test")
    p.add_argument("out")
    p.add_argument("--steps", type=int, default=3000)
    p = sub.add_parser("score")
    p.add_argument("head")
    p.add_argument("latents")
    p.add_argument("--names")
    args = parser.parse_args()
    torch.set_num_threads(2)
    {"samples": samples, "real": real, "encode": encode, "train": train, "score": score}[args.command](args)


if __name__ == "__main__":
    main()
