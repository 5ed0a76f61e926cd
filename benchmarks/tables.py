"""What the benchmarks share: where the dev set lies (`--data` defaults to it), its characters that have a standard
body, held-out synthetic samples, and the ending every one has — its markdown lines written to results/NAME.md, and
printed."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"
DEV_SET = Path(__file__).resolve().parent.parent.parent / "shared/data/characters/humanoid"  # ../shared beside the repo
TRAINED_NOTE = " † marks the characters these weights were trained on; \"never trained on\" means the others."


def mean_groups(trained: set[str]) -> list[tuple[str, callable]]:
    """The rows a results table averages over: every character, and where the weights were trained on some real
    characters (`Rigger.trained_on`) those never trained on alone; each (label, keep(character name))."""
    every = [("**mean**", lambda name: True)]
    return every + [("**mean, never trained on**", lambda name: name not in trained)] if trained else every


def character_parser(seed: int, seed_help: str | None = None) -> argparse.ArgumentParser:
    """The options of the orientation benchmarks, which read held-out synthetic characters and the dev set with some
    weights (default: the shipped orientation network, `predict.ORIENTERS`): --weights, --data, --synthetic (how
    many), --seed (their synthetic seed)."""
    from animatable.predict import ORIENTERS

    parser = argparse.ArgumentParser()
    parser.add_argument("--weights", type=Path, default=ORIENTERS["standard"])
    parser.add_argument("--data", type=Path, default=DEV_SET)
    parser.add_argument("--synthetic", type=int, default=32)
    parser.add_argument("--seed", type=int, default=seed, help=seed_help)
    return parser


def dev_and_synthetic_parser(seeds: int, synthetic_help: str) -> argparse.ArgumentParser:
    """The options of the benchmarks that rig the dev set's eval inputs and held-out synthetic characters: --data,
    --seeds (pose seeds of the posed inputs, default ``seeds``), --synthetic (how many, 40)."""
    parser = argparse.ArgumentParser()
    parser.add_argument("--data", type=Path, default=DEV_SET)
    parser.add_argument("--seeds", type=int, default=seeds, help="pose seeds of the dev set's posed inputs")
    parser.add_argument("--synthetic", type=int, default=40, help=synthetic_help)
    return parser


def synthetic_samples(seed: int, n: int, config):
    """The first ``n`` held-out synthetic samples of data seed ``seed`` (`data.shards.sample_at`; needs anny)."""
    from animatable.data.shards import AnnySource, sample_at

    source = AnnySource()
    return (sample_at(source, seed, i, config) for i in range(n))


def synthetic_meshes(seed: int, n: int, predictor, **config):
    """(name, mesh, sample) of the first ``n`` held-out synthetic characters of data seed ``seed`` as rigged meshes
    (one part, metres), in the data engine's poses and its shares of chibi, short-legged and animal-part bodies;
    ``config``: other `SampleConfig` fields (``stance=1.0, rest_fraction=0.0``: every one standing in a stance)."""
    from animatable.data.synthetic import SampleConfig

    cfg = SampleConfig(n_points=predictor.n_points, n_queries=16, chibi=0.3, short_legged=0.25, animal_parts=0.3,
                       mesh=True, **config)
    return sample_meshes(synthetic_samples(seed, n, cfg), f"synthetic {seed}")


def real_meshes(folder: Path, keep: list[str], seed: int, n: int, predictor, kitbash: float = 0.0, **config):
    """(name, mesh, sample) like `synthetic_meshes`, each one of the rigged characters in ``folder`` whose file stems
    are in ``keep``, posed as the data engine poses real characters (`data.shards.real_config`: their own build and
    clothes), ``kitbash`` of them with parts of the others grafted on (`data.kitbash`)."""
    from animatable.data.shards import RealSource, real_config, sample_at
    from animatable.data.synthetic import SampleConfig

    stems = {p.stem for p in Path(folder).iterdir()}
    source = RealSource(folder, tuple(sorted(stems - set(keep))), kitbash)
    cfg = real_config(SampleConfig(n_points=predictor.n_points, n_queries=16, mesh=True, **config))
    return sample_meshes((sample_at(source, seed, i, cfg) for i in range(n)), f"real {seed}")


def sample_meshes(samples, label: str):
    """(name, mesh, sample) of data-engine samples drawn with their meshes (`SampleConfig.mesh`): one part, metres."""
    from animatable.io import Frame, Material, Mesh

    for i, smp in enumerate(samples):
        v, f = smp["vertices"].astype(np.float64), smp["faces"]
        mesh = Mesh.one_part(v, f, Frame(f"{label.replace(' ', '_')}_{i}", "glb", unit="m"), materials=(Material(name="body"),))
        yield f"{label} #{i}", mesh, smp


def dev_bodies(folder: Path, skeleton):
    """(path, mesh, standard body, bone mask) of each rigged character in ``folder`` (none if it is absent), in name
    order, leaving out characters without a hips joint (not comparable): `data.real.rigged_characters`."""
    from animatable.data.real import rigged_characters

    return rigged_characters(folder, skeleton) if folder.exists() else iter(())


def results_name(name: str, weights: str | Path, shipped: Path) -> str:
    """``name`` for the ``shipped`` weights' table, else ``name_<stem of weights>``: measuring a candidate never
    overwrites the table the docs cite."""
    return name if Path(weights).resolve() == Path(shipped).resolve() else f"{name}_{Path(weights).stem}"


def write_results(name: str, lines: list[str]) -> Path:
    """Write ``lines`` to results/``name``.md and print them; the path written."""
    out = RESULTS / f"{name}.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return out
