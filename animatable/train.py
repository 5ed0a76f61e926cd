"""Training the rigger: reads top to bottom. Config from a JSON file (unknown keys rejected), data generated on the fly
in a worker process (or read from shards), AdamW with linear warm-up then cosine decay, bf16 autocast where it is
native (CPUs with AMX, GPUs; fp32 elsewhere, `model.precision`), resumable checkpoints, a JSON-lines log of every loss term and validation metric.

    animatable train --config animatable/configs/fine_cpu.json [--steps N] [--out runs/fine_cpu]
    torchrun --nproc_per_node 8 -m animatable train --config animatable/configs/paper.json   # DDP, one GPU per rank

Under torchrun each rank draws its own samples and DistributedDataParallel averages the gradients (NCCL on GPUs,
gloo on CPUs); ``batch_size`` is per rank; rank 0 validates, logs and writes checkpoints.
"""

from __future__ import annotations

import copy
import json
import math
import os
import time
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path

import numpy as np
import torch

from .data.batches import collate, pool_size
from .data.poses import tilt, whole_body_turn
from .data.real import real_bodies
from .data.shards import AnnySource, OnTheFlyDataset, ShardDataset, sample_at
from .data.synthetic import SampleConfig, rotated_sample
from .model.allocator import keep_freed_memory
from .model.config import PRESETS, ModelConfig
from .model.network import LOSS_WEIGHTS, Rigger
from .model.precision import autocast
from .skeleton import load_skeleton

CONFIG_DIR = Path(__file__).parent / "configs"
VAL_SEED = 10_000                   # the held-out synthetic samples' seed (training seeds stay below it)


@dataclass(frozen=True)
class TrainConfig:
    model: str = "cpu"              # a preset of model.config.PRESETS
    out: str = "runs/fine_cpu"      # checkpoints and logs
    data: str = "onthefly"          # "onthefly", or a folder of shards
    steps: int = 20000
    batch_size: int = 8
    n_queries: int = 1024           # weight queries per sample per step
    lr: float = 3e-4
    min_lr: float = 1e-5
    warmup: float = 0.01            # fraction of the steps
    weight_decay: float = 0.01
    parent_noise: float = 0.01      # jitter on teacher-forced parent attributes (unit frame)
    self_feed: float = 0.3          # share of steps that feed the model's own parent predictions
    joint_weight: float = 1.0       # the joint L1's weight in the total loss (the others: model.network.LOSS_WEIGHTS)
    bf16: bool = True               # bf16 autocast where the device runs it natively (model.precision), else fp32
    val_every: int = 250
    val_samples: int = 32
    ckpt_every: int = 250
    workers: int = 1
    seed: int = 0
    global_rotation: bool = False   # coarse-stage data: the whole character turned at random
    rotations: str = "any"          # with global_rotation: "any" (uniform 3D rotations) or "cube" (the 24 quarter-turn
                                    # orientations files come in, each jittered by up to 20 degrees)
    real_val: str = ""              # a folder of rigged characters also scored at each validation (skipped if absent)
    real_train: str = ""            # a folder of rigged characters posed for ``real_share`` of the training samples
    real_share: float = 0.0         # (their own proportions: `data.shards.real_config`), but those in ``holdout``
    real_stylise: float = 0.0       # strength of the plain build's cartoon proportions on those characters (0: their own)
    real_kitbash: float = 0.0       # share of those samples with another character's head, arms or legs (`data.kitbash`)
    holdout: tuple[str, ...] = ()   # file stems of real characters never trained on; validation scores them apart
    init: str = ""                  # start from these weights (a shipped fp16 file or a checkpoint)
    extra_bones: bool = False       # fine-tune the ears-tail skeleton onto ``init`` (paper §3.5) on characters grown
                                    # ears and a tail; what learns is ``tune``
    tune: str = "last"              # with extra_bones: "last" (the paper's: the extra queries and the final weight
                                    # layer) or "decoders" (all of the weight, bone and structure decoders; the
                                    # shape encoder stays frozen). Without: "decoders" freezes the shape encoder
                                    # likewise; otherwise everything learns
    chibi: float = 0.0              # share of training characters given chibi proportions (data.bodies.CHIBI_LENGTHS);
                                    # the validation samples keep the default generator, so runs compare
    short_legged: float = 0.0       # share given a long torso on short legs (data.bodies.SHORT_LEGGED_LENGTHS)
    animal_parts: float = 0.0       # share of training characters grown ears and a tail weighted to head and hips
    segmented: float = 0.0          # share cut into rigid pieces with gaps at the joints (robots, modular characters)
    joint_shift: float = 0.0        # share whose elbows, knees and spine joints move along them (data.bodies.JOINT_SHIFTS)
    long_arms: float = 0.0          # share given long arms and big hands (data.bodies.long_armed)
    stance: float = 0.0             # share of posed samples in a standing stance, A-pose to arms down (data.poses.stance_pose)
    frame: float = 1.0              # the model's unit-frame shrink at inference (model.config.ModelConfig.frame)
    frame_jitter: float = 0.0       # training draws each sample's shrink from frame ± frame_jitter, so the network
                                    # reads a body's size from its shape rather than from the box it fills
    hand_points: int = 0            # the model's hand samples and latents (model.config.ModelConfig.hand_points)
    hand_latents: int = 0
    hand_noise: float = 0.03        # training centres each hand's samples on its true hand moved by a normal draw of
                                    # this (unit frame, per axis): the first reading's error at inference
    uniform_share: float = 0.25     # share of batches without hand samples, so the first reading stays trained
    tilt: float = 0.0               # degrees: ``tilt_share`` of the training samples are tilted about a random axis by
    tilt_share: float = 0.0         # up to this, so a character that does not stand quite upright reads as well (it
                                    # did not, in 900 steps: MODEL_CARD.md, thirteenth candidate)
    views: int = 1                  # with global_rotation: each generated character enters a batch this many times,
                                    # each under its own rotation (rotating is ~100x cheaper than generating)

    def __post_init__(self):
        if self.rotations not in ("any", "cube") or self.tune not in ("last", "decoders"):
            raise ValueError(f"rotations must be 'any' or 'cube' (got {self.rotations!r}), tune 'last' or 'decoders' "
                             f"(got {self.tune!r})")
        if not 0 <= self.seed < VAL_SEED:
            raise ValueError(f"seed must lie in 0..{VAL_SEED - 1} (the validation samples use {VAL_SEED}), got {self.seed}")
        if not 0 <= self.frame_jitter < self.frame:
            raise ValueError(f"frame_jitter={self.frame_jitter} must lie in [0, frame={self.frame}) (each sample's shrink "
                             "is drawn from frame ± frame_jitter)")
        if not 0 <= self.tilt_share <= 1 or not 0 <= self.tilt <= 180:
            raise ValueError(f"tilt_share={self.tilt_share} must lie in [0, 1] and tilt={self.tilt} in [0, 180] degrees")
        if not 0 <= self.uniform_share <= 1 or self.hand_noise < 0:
            raise ValueError(f"uniform_share={self.uniform_share} must lie in [0, 1] and hand_noise={self.hand_noise} "
                             "be non-negative")
        object.__setattr__(self, "holdout", tuple(self.holdout))                # a JSON list
        if self.batch_size % self.views or (self.views > 1 and not self.global_rotation):
            raise ValueError(f"views={self.views} needs global_rotation and must divide batch_size={self.batch_size}")

    @classmethod
    def load(cls, path: str | Path, **overrides) -> "TrainConfig":
        data = json.loads(Path(path).read_text())
        known = {f.name for f in fields(cls)}
        unknown = set(data) - known
        if unknown:
            raise ValueError(f"{path}: unknown config keys {sorted(unknown)}")
        return replace(cls(**data), **{k: v for k, v in overrides.items() if v is not None})


def learning_rate(step: int, cfg: TrainConfig) -> float:
    """Linear warm-up over the first ``warmup`` of the steps, then cosine decay to ``min_lr``."""
    warm = max(1, int(cfg.warmup * cfg.steps))
    if step < warm:
        return cfg.lr * (step + 1) / warm
    t = min(1.0, (step - warm) / max(1, cfg.steps - warm))
    return cfg.min_lr + 0.5 * (cfg.lr - cfg.min_lr) * (1 + math.cos(math.pi * t))


def distributed() -> tuple[int, int, torch.device]:
    """(rank, world size, device): under torchrun the process group is set up and each rank takes its GPU;
    otherwise (0, 1, cpu)."""
    cuda = torch.cuda.is_available()
    if "WORLD_SIZE" not in os.environ:
        return 0, 1, torch.device("cuda" if cuda else "cpu")
    torch.distributed.init_process_group("nccl" if cuda else "gloo")
    device = torch.device("cpu")
    if cuda:
        device = torch.device("cuda", int(os.environ.get("LOCAL_RANK", 0)))
        torch.cuda.set_device(device)
    return torch.distributed.get_rank(), torch.distributed.get_world_size(), device


def batches(cfg: TrainConfig, model_cfg: ModelConfig, rank: int = 0, world: int = 1):
    """An endless iterator of training batches (torch), generated in ``workers`` background processes; ranks draw
    disjoint samples."""
    sample_cfg = SampleConfig(n_points=model_cfg.n_points, n_queries=cfg.n_queries, extra_bones=cfg.extra_bones,
                              chibi=cfg.chibi, short_legged=cfg.short_legged,
                              animal_parts=cfg.animal_parts, segmented=cfg.segmented, joint_shift=cfg.joint_shift,
                              long_arms=cfg.long_arms, stance=cfg.stance, pool=pool_size(model_cfg))
    hands = load_skeleton("ears-tail" if cfg.extra_bones else "standard").hands
    dataset = (OnTheFlyDataset(cfg.seed, sample_cfg, rank, world, cfg.real_train, cfg.real_share, cfg.holdout,
                               cfg.real_stylise, cfg.real_kitbash)
               if cfg.data == "onthefly" else ShardDataset(cfg.data))
    rng = np.random.default_rng([cfg.seed + 1, rank])

    def collate_fn(samples):
        if cfg.global_rotation:
            samples = [rotated_sample(s, whole_body_turn(rng, cfg.rotations)) for s in samples for _ in range(cfg.views)]
        if cfg.tilt_share:
            samples = [rotated_sample(s, tilt(rng, cfg.tilt)) if rng.random() < cfg.tilt_share else s for s in samples]
        for s in samples:  # shards hold more queries than a step uses
            pick = rng.choice(len(s["query_points"]), cfg.n_queries, replace=False) if len(s["query_points"]) > cfg.n_queries else slice(None)
            s["query_points"], s["query_weights"] = s["query_points"][pick], s["query_weights"][pick]
        return collate(samples, model_cfg, rng, frame_jitter=cfg.frame_jitter, hand_noise=cfg.hand_noise,
                       hands=hands if rng.random() >= cfg.uniform_share else None)

    loader = torch.utils.data.DataLoader(dataset, batch_size=cfg.batch_size // cfg.views, collate_fn=collate_fn, num_workers=cfg.workers,
                                         shuffle=cfg.data != "onthefly", persistent_workers=cfg.workers > 0,
                                         generator=torch.Generator().manual_seed(cfg.seed + rank))
    while True:
        yield from loader


def validation_set(cfg: TrainConfig, model_cfg: ModelConfig) -> list[dict]:
    """Held-out synthetic samples (seed VAL_SEED, which no training run draws), the same for every run whatever its
    ``seed``, so runs compare; turned like the training data for the coarse stage."""
    source = AnnySource()
    sample_cfg = SampleConfig(n_points=model_cfg.n_points, n_queries=2048, extra_bones=cfg.extra_bones, pool=pool_size(model_cfg))
    samples = [sample_at(source, VAL_SEED, i, sample_cfg) for i in range(cfg.val_samples)]
    if cfg.global_rotation:
        samples = [rotated_sample(s, whole_body_turn(np.random.default_rng([VAL_SEED, i]), cfg.rotations)) for i, s in enumerate(samples)]
    return samples


@torch.no_grad()
def validation_readings(model: Rigger, samples: list[dict], cfg: TrainConfig, device=torch.device("cpu")):
    """Per batch of held-out samples, as at inference (hand samples where a first reading put the hands): (batch,
    free-running output decoded level by level, teacher-forced output fed the true parents, (B, 1) factor from the
    unit frame to % of the character's height). The model is in eval mode meanwhile."""
    model.eval()
    rng = np.random.default_rng(0)
    inputs = lambda b, *drop: {k: v for k, v in b.items() if k in {"points", "normals", "latent_idx", "queries"} - set(drop)}
    try:
        for start in range(0, len(samples), cfg.batch_size):
            chunk = samples[start: start + cfg.batch_size]
            read = lambda r, **kw: {k: v.to(device) for k, v in collate(chunk, model.cfg, r, train=False, **kw).items()}
            again = copy.deepcopy(rng)                     # the same draws, for the second reading
            batch = read(rng)
            if model.cfg.hand_points:
                with autocast(device, cfg.bf16):
                    first = model(inputs(batch, "queries"))[0]["joints"].float().cpu().numpy()  # bones alone
                batch = read(again, hands=model.skeleton.hands, hand_joints=first)
            height = torch.tensor([float(s["posed_height"]) for s in chunk], device=device)[:, None]
            with autocast(device, cfg.bf16):
                free, _ = model(inputs(batch))
                teacher, _ = model(batch)
            yield batch, free, teacher, 100 * batch["scale"][:, None] / height
    finally:
        model.train()


def head_distances(pred: dict, batch: dict) -> torch.Tensor:
    """(B, K) distance of predicted to true bone heads, unit frame."""
    return (pred["joints"].float()[..., :3] - batch["heads"]).norm(dim=-1)


@torch.no_grad()
def validate(model: Rigger, samples: list[dict], cfg: TrainConfig, device=torch.device("cpu")) -> dict:
    """Bone, weight and pose errors on held-out samples, decoding level by level as at inference; distances in %
    of the character's height (as the paper's Table 3)."""
    from .geometry.dual_quaternions import dq_apply

    out = {"joint_err_pct": [], "weight_err": [], "pose_err_pct": [], "joint_err_teacher_pct": [], "body_joint_err_pct": []}
    body = torch.as_tensor(~model.skeleton.fingers, device=device)                 # (K,) the bones that are not fingers
    for batch, free, teacher, to_pct in validation_readings(model, samples, cfg, device):
        for name, pred in (("joint_err_pct", free), ("joint_err_teacher_pct", teacher)):
            d = head_distances(pred, batch)                                         # (B, K)
            out[name] += (d.mean(1, keepdim=True) * to_pct).ravel().tolist()
            if pred is free:
                out["body_joint_err_pct"] += (d[:, body].mean(1, keepdim=True) * to_pct).ravel().tolist()
        if "weight_logits" in free:
            w = free["weight_logits"].float().softmax(-1)
            out["weight_err"] += (0.5 * (w - batch["query_weights"]).abs().sum(-1).mean(1)).tolist()
        rest = dq_apply(free["pose"], batch["heads"])
        out["pose_err_pct"] += ((rest - batch["rest_heads"]).norm(dim=-1).mean(1, keepdim=True) * to_pct).ravel().tolist()
    return {k: float(np.mean(v)) for k, v in out.items() if v}


def validate_real(model: Rigger, bodies: list, holdout: tuple[str, ...] = ()) -> dict:
    """Bone-head error (% of height) and weight error on real rigged characters (`data.real.real_bodies`), rest and
    posed inputs, predicted as `animatable rig` predicts (`eval.real`); on a CPU copy of the model. The characters
    named in ``holdout`` (never trained on) are also scored on their own (``val_real_heldout_*``)."""

    from .eval.real import evaluate_real
    from .predict import Predictor

    rows = evaluate_real(Predictor(copy.deepcopy(model).float().cpu().eval()), bodies, heat=False)
    out = {}
    for prefix, keep in (("val_real", lambda r: True), ("val_real_heldout", lambda r: r["character"] in holdout)):
        for kind in ("rest", "posed"):
            errs = [r["joint_err_pct"] for r in rows if r["input"] == kind and keep(r)]
            if errs:
                out[f"{prefix}_{kind}_joint_err_pct"] = float(np.mean(errs))
    if all("weight_err" in r for r in rows):
        out["val_real_weight_err"] = float(np.mean([r["weight_err"] for r in rows]))
    return out


def save(path: Path, model: Rigger, opt, step: int, cfg: TrainConfig, best: float, trained_on: list[str]):
    tmp = path.with_suffix(".tmp")
    torch.save({"model": model.state_dict(), "opt": opt.state_dict(), "step": step, "model_config": model.cfg.to_dict(),
                "train_config": asdict(cfg), "best": best, "real_trained_on": trained_on}, tmp)
    tmp.replace(path)


def export_weights(model: torch.nn.Module, path: Path, meta: dict) -> Path:
    """fp16 weights for shipping, with the model config (``model.cfg``) beside them so loading rebuilds the exact
    model (a Rigger, `model.network.load_rigger`; a TurnClassifier, `model.turns.load_turns`)."""
    state = {k: v.half() if v.is_floating_point() else v for k, v in model.state_dict().items()}
    torch.save({"model": state, "model_config": model.cfg.to_dict(), "meta": meta}, path)
    return path


GROWN = ("bones.queries", "weights.head.net.2.weight", "weights.head.net.2.bias")  # tensors with a row per bone


def initialised(model: Rigger, path: str | Path) -> Rigger:
    """``model`` with the weights in ``path``; for a model with more bones (ears-tail) the standard bones' rows of
    the bone queries and the weight layer are copied and the extra rows keep their fresh initialisation."""
    state = torch.load(path, map_location="cpu", weights_only=False)["model"]
    own = model.state_dict()
    for key, value in state.items():
        if key not in own:
            raise ValueError(f"{path}: {key} is not in the model")
        if value.shape != own[key].shape and not (key in GROWN and value.shape[1:] == own[key].shape[1:]):
            raise ValueError(f"{path}: {key} has shape {tuple(value.shape)}, the model wants {tuple(own[key].shape)}")
        own[key][: len(value)] = value.float()
    model.load_state_dict(own)
    return model


def fine_tuned_parameters(model: Rigger, n_standard: int, tune: str = "last") -> list[torch.nn.Parameter]:
    """Freezes what an extra-bone fine-tune keeps and returns the parameters that learn: "last", the final weight
    layer and the extra bones' queries (the standard bones' query rows get a zero gradient); "decoders", everything
    but the shape encoder."""
    if tune not in ("last", "decoders"):
        raise ValueError(f"tune must be 'last' or 'decoders', not {tune!r}")
    for name, p in model.named_parameters():
        p.requires_grad_(name in GROWN if tune == "last" else not name.startswith("encoder."))
    if tune == "last":
        keep = torch.arange(model.cfg.n_bones, device=model.bones.queries.device) < n_standard
        model.bones.queries.register_hook(lambda g: g.masked_fill(keep[:, None], 0))
    return [p for p in model.parameters() if p.requires_grad]


def learning_parameters(model: Rigger, cfg: TrainConfig) -> list[torch.nn.Parameter]:
    """The parameters a run trains: those `fine_tuned_parameters` leaves learning for an extra-bone fine-tune, or for
    ``tune`` "decoders" (the shape encoder frozen); else all of them."""
    if cfg.extra_bones or cfg.tune == "decoders":
        return fine_tuned_parameters(model, load_skeleton("standard").n_bones, cfg.tune)
    return list(model.parameters())


def real_trained_on(cfg: TrainConfig, read: list | None = None) -> list[str]:
    """File stems of the real characters a run's weights were trained on: those it trains on (none without
    ``real_share``) and those its ``init`` weights were (a fine-tune without real characters still knows them);
    exported with the weights so an evaluation can tell them from the held-out ones. ``read``: `real_bodies` of
    ``real_train`` if already read (the validation folder is usually the same one)."""
    inherited = set(init_trained_on(cfg.init)) if cfg.init else set()
    if not cfg.real_share:
        return sorted(inherited)
    bodies = read if read is not None else real_bodies(cfg.real_train)
    stems = {stem for body, _ in bodies if (stem := Path(body.info["source"]).stem) not in cfg.holdout}
    if not stems:
        raise ValueError(f"{cfg.real_train}: no rigged character with a hips joint left to train on")
    return sorted(stems | inherited)


def init_trained_on(path: str | Path) -> list[str]:
    """The real characters the weights in ``path`` were trained on, as their file records them (a training
    checkpoint records none); none where the file is gone (a resumed run keeps what its checkpoint recorded)."""
    if not Path(path).is_file():
        return []
    state = torch.load(path, map_location="cpu", weights_only=False)
    return list(state.get("meta", {}).get("real_trained_on", ()))


def main(cfg: TrainConfig) -> Path:
    if cfg.real_share and not Path(cfg.real_train).is_dir():                   # before any worker starts
        raise ValueError(f"real_share={cfg.real_share} needs real_train, a folder of rigged characters (got {cfg.real_train!r})")
    keep_freed_memory()
    rank, world, device = distributed()
    torch.manual_seed(cfg.seed)
    skeleton = load_skeleton("ears-tail" if cfg.extra_bones else "standard")
    model_cfg = replace(PRESETS[cfg.model], n_bones=skeleton.n_bones, frame=cfg.frame, hand_points=cfg.hand_points,
                        hand_latents=cfg.hand_latents)
    model = Rigger(model_cfg, skeleton)
    out = Path(cfg.out)
    ckpt, log_path = out / "ckpt.pt", out / "log.jsonl"
    if cfg.init and not ckpt.exists():
        initialised(model, cfg.init)
    model.to(device)
    opt = torch.optim.AdamW(learning_parameters(model, cfg), lr=cfg.lr, weight_decay=0.0 if cfg.extra_bones else cfg.weight_decay)
    step, best, resumed_on = 0, float("inf"), []
    if ckpt.exists():                                                           # resume
        state = torch.load(ckpt, map_location="cpu", weights_only=False)
        model.load_state_dict(state["model"])
        opt.load_state_dict(state["opt"])
        step, best, resumed_on = state["step"], state.get("best", float("inf")), state.get("real_trained_on", [])
        print(f"resumed {ckpt} at step {step}")
    net = torch.nn.parallel.DistributedDataParallel(model) if world > 1 else model
    lead = rank == 0                                                            # validates, logs, saves
    if lead:
        out.mkdir(parents=True, exist_ok=True)
        print(f"model {model.extra_repr()}, ranks {world} on {device}, config {cfg}")
    val = validation_set(cfg, model_cfg) if lead else []
    real = real_bodies(cfg.real_val) if lead and cfg.real_val and Path(cfg.real_val).is_dir() else []  # read once
    same = bool(real) and Path(cfg.real_train).resolve() == Path(cfg.real_val).resolve()
    trained_on = sorted({*real_trained_on(cfg, real if same else None), *resumed_on}) if lead else []
    data = batches(cfg, model_cfg, rank, world)
    rng = np.random.default_rng(cfg.seed + step)
    start, first_step = time.perf_counter(), step
    loss_weights = {**LOSS_WEIGHTS, "joints": cfg.joint_weight}
    with (log_path.open("a") if lead else open(os.devnull, "w")) as log:
        while step < cfg.steps:
            batch = {k: v.to(device) for k, v in next(data).items()}
            for group in opt.param_groups:
                group["lr"] = learning_rate(step, cfg)
            with autocast(device, cfg.bf16):
                _, losses = net(batch, parent_noise=cfg.parent_noise, self_feed=rng.random() < cfg.self_feed,
                                loss_weights=loss_weights)
            opt.zero_grad(set_to_none=True)
            losses["total"].backward()
            torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
            opt.step()
            step += 1
            if not lead:
                continue
            record = {"step": step, "lr": opt.param_groups[0]["lr"], **{k: float(v.detach()) for k, v in losses.items()},
                      "samples_per_s": (step - first_step) * cfg.batch_size * world / (time.perf_counter() - start)}
            if step % cfg.val_every == 0 or step == cfg.steps:
                record.update({f"val_{k}": v for k, v in validate(model, val, cfg, device).items()})
                if real:
                    record.update(validate_real(model, real, cfg.holdout))
                meta = {"step": step, "config": asdict(cfg), "real_trained_on": trained_on,
                        "val": {k: v for k, v in record.items() if k.startswith("val_")}}
                export_weights(model, out / f"step{step}_fp16.pt", meta)          # every validated step: to compare, average
                if record["val_joint_err_pct"] < best:
                    best = record["val_joint_err_pct"]
                    export_weights(model, out / "best_fp16.pt", meta)
            log.write(json.dumps(record) + "\n")
            log.flush()
            if step % 25 == 0:
                print(" ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}" for k, v in record.items()), flush=True)
            if step % cfg.ckpt_every == 0 or step == cfg.steps:
                save(ckpt, model, opt, step, cfg, best, trained_on)
    if world > 1:
        torch.distributed.destroy_process_group()
    return out
