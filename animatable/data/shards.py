"""Writing synthetic samples to sharded .npz files, reading them back, and generating on the fly, for training.

A shard ``shard-00000.npz`` stacks ``shard_size`` samples: every field of `synthetic.posed_sample` with a leading
(B,) axis, plus ``phenotype`` (B, 6) and ``bone_scales`` (B, K, 2). Weight fields are stored as their 4 strongest
joints (``*_weights_idx`` uint8, ``*_weights_val`` float16) and made dense again on reading. Generation is deterministic for a seed: sample i of
a run uses the generator seeded with (seed, i), whatever the shard size or worker count.
"""

from __future__ import annotations

import io
import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import torch.utils.data

from ..io.files import write_atomic
from ..skeleton import load_skeleton
from .bodies import PHENOTYPES, AnnyBodies
from .kitbash import kitbashed
from .poses import PoseLibrary
from .synthetic import SampleConfig, random_sample


class RealSource:
    """Draws from a folder of real rigged characters (see `data.real`) but those whose file stem is in ``skip`` (held
    out for validation); ``phenotype`` is -1 for them."""

    def __init__(self, folder: str | Path, skip: tuple[str, ...] = (), kitbash: float = 0.0):
        from .real import real_bodies

        self.items = [(b, m) for b, m in real_bodies(folder) if Path(b.info["source"]).stem not in skip]
        if not self.items:
            raise ValueError(f"{folder}: no rigged character with a hips joint" + (" left to train on" if skip else ""))
        self.kitbash = kitbash if len(self.items) > 1 else 0.0

    def draw(self, rng: np.random.Generator):
        """A character as it is or, for ``kitbash`` of the draws, with parts of others grafted on (`data.kitbash`)."""
        if self.kitbash and rng.random() < self.kitbash:
            body, mask = kitbashed(self.items, rng)
        else:
            body, mask = self.items[rng.integers(len(self.items))]
        return body, mask, np.full(len(PHENOTYPES), -1.0)


class AnnySource:
    """Draws the anny body at a random phenotype."""

    def __init__(self):
        self.bodies = AnnyBodies()
        self.last: tuple[bytes, object] | None = None                      # the last body made, by phenotype

    def draw(self, rng: np.random.Generator):
        phenotype = rng.random((1, len(PHENOTYPES)))
        key = phenotype.tobytes()
        if self.last is None or self.last[0] != key:
            self.last = (key, self.bodies.bodies(phenotype)[0])
        return self.last[1], None, phenotype[0]


BODY_REUSE = 4  # training data: consecutive samples share a body (making one is ~30 % of a sample's cost); their
                # proportions, clothes, props and poses are still drawn afresh


def sample_at(source, seed: int, index: int, config: SampleConfig, library=None, reuse: int = 1) -> dict:
    """Sample number ``index`` of the run ``seed``: a body from ``source`` (the same for each run of ``reuse``
    consecutive indices), random proportions and pose (from the joint limits, or a frame of the `PoseLibrary`
    ``library``)."""
    rng = np.random.default_rng([seed, index])
    body_rng = rng if reuse == 1 else np.random.default_rng([seed, index // reuse, 1])
    body, mask, phenotype = source.draw(body_rng)
    sample = random_sample(body, rng, config, mask, library)
    scales = np.asarray(sample.pop("bone_scales", np.ones((body.skeleton.n_bones, 2))), np.float32)
    return {**sample, "phenotype": np.asarray(phenotype, np.float32), "bone_scales": scales}


WEIGHT_FIELDS = ("point_weights", "query_weights")


def top4(W: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The 4 strongest joints (..., 4) uint8 and their weights (..., 4) float16 of dense weights (..., K)."""
    idx = np.argsort(-W, axis=-1)[..., :4]
    return idx.astype(np.uint8), np.take_along_axis(W, idx, -1).astype(np.float16)


def dense(idx: np.ndarray, val: np.ndarray, K: int) -> np.ndarray:
    """Dense float32 weights (..., K) from top-4 joints and weights, renormalised to sum to 1."""
    out = np.zeros((*idx.shape[:-1], K), np.float32)
    np.put_along_axis(out, idx.astype(np.int64), val.astype(np.float32), -1)
    return out / np.maximum(out.sum(-1, keepdims=True), 1e-12)


def write_shards(out: str | Path, n: int, seed: int = 0, shard_size: int = 256, config: SampleConfig = SampleConfig(),
                 progress: bool = True, real: str | Path | None = None, motions=()) -> list[Path]:
    """Generate ``n`` samples into ``out/shard-*.npz`` (atomically, one shard at a time) plus ``out/meta.json``;
    from the anny body, or from the rigged characters in the folder ``real``."""
    from tqdm import tqdm

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    source = RealSource(real) if real is not None else AnnySource()
    if real is not None:
        config = real_config(config)
    library = PoseLibrary(motions, load_skeleton("standard")) if motions else None
    paths = []
    bar = tqdm(total=n, desc="samples", unit="sample", disable=not progress)
    for shard, start in enumerate(range(0, n, shard_size)):
        samples = []
        for i in range(start, min(start + shard_size, n)):
            samples.append(sample_at(source, seed, i, config, library, BODY_REUSE))
            bar.update(1)
        stacked = {k: np.stack([s[k] for s in samples]) for k in samples[0]}
        for key in WEIGHT_FIELDS:
            stacked[f"{key}_idx"], stacked[f"{key}_val"] = top4(stacked.pop(key))
        buf = io.BytesIO()
        np.savez_compressed(buf, **stacked)
        paths.append(write_atomic(out / f"shard-{shard:05d}.npz", buf.getvalue()))
    bar.close()
    meta = {"n": n, "seed": seed, "shard_size": shard_size, "config": config.__dict__, "real": str(real) if real else None,
            "motions": [m.name for m in motions],
            "skeleton": list(load_skeleton("ears-tail" if config.extra_bones else "standard").names), "phenotypes": list(PHENOTYPES)}
    write_atomic(out / "meta.json", json.dumps(meta, indent=1).encode())
    return paths


class ShardDataset:
    """A map-style dataset (usable with torch's DataLoader) over the samples of a shard folder."""

    def __init__(self, folder: str | Path):
        self.paths = sorted(Path(folder).glob("shard-*.npz"))
        if not self.paths:
            raise FileNotFoundError(f"{folder}: no shard-*.npz files")
        self.sizes = [len(np.load(p)["bone_mask"]) for p in self.paths]
        self.starts = np.cumsum([0] + self.sizes)
        self._cache: tuple[int, dict] | None = None

    def __len__(self) -> int:
        return int(self.starts[-1])

    def __getitem__(self, i: int) -> dict:
        shard = int(np.searchsorted(self.starts, i, side="right") - 1)
        if self._cache is None or self._cache[0] != shard:
            with np.load(self.paths[shard]) as data:
                self._cache = (shard, {k: data[k] for k in data.files})
        row = {k: v[i - self.starts[shard]] for k, v in self._cache[1].items()}
        K = len(row["bone_mask"])
        for key in WEIGHT_FIELDS:
            row[key] = dense(row.pop(f"{key}_idx"), row.pop(f"{key}_val"), K)
        return row


class OnTheFlyDataset(torch.utils.data.IterableDataset):
    """An endless stream of fresh samples for torch's DataLoader; each worker of each rank (DDP) draws its own
    indices. With a ``real`` folder of rigged characters, ``real_share`` of the samples pose one of them (but those
    in ``skip``) instead of the anny body, restyled by ``real_stylise`` (`real_config`), ``real_kitbash`` of them
    with parts of the others grafted on (`RealSource`)."""

    def __init__(self, seed: int = 0, config: SampleConfig = SampleConfig(), rank: int = 0, world: int = 1,
                 real: str = "", real_share: float = 0.0, skip: tuple[str, ...] = (), real_stylise: float = 0.0,
                 real_kitbash: float = 0.0):
        super().__init__()
        self.seed, self.config, self.rank, self.world = seed, config, rank, world
        self.real, self.real_share, self.skip, self.real_stylise = real, real_share, skip, real_stylise
        self.real_kitbash = real_kitbash

    def __iter__(self):
        info = torch.utils.data.get_worker_info()
        worker, workers = (info.id, info.num_workers) if info is not None else (0, 1)
        source = AnnySource()
        rigged = RealSource(self.real, self.skip, self.real_kitbash) if self.real and self.real_share > 0 else None
        rigged_config = real_config(self.config, self.real_stylise)
        index, stride = self.rank * workers + worker, self.world * workers
        while True:
            if rigged is not None and np.random.default_rng([self.seed, index, 2]).random() < self.real_share:
                yield sample_at(rigged, self.seed, index, rigged_config)
            else:
                yield sample_at(source, self.seed, index, self.config, reuse=BODY_REUSE)
            index += stride


def real_config(config: SampleConfig, stylise: float = 0.0) -> SampleConfig:
    """The sample config for a real rigged character: posed as drawn, but as it is made — its own clothes, and its
    own proportions unless ``stylise`` > 0 gives it the plain build's cartoon proportions at that strength (chibi
    and short-legged builds, shifted joints, long arms, rigid cutting and animal parts assume anny's joint
    placement; the accessories are sized for anny's body in metres)."""
    return replace(config, stylise=stylise, chibi=0.0, short_legged=0.0, segmented=0.0, animal_parts=0.0,
                   joint_shift=0.0, long_arms=0.0, accessories=0.0)
