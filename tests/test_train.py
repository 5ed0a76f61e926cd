import json

import numpy as np
import pytest
import torch

from animatable.train import TrainConfig, learning_rate


def test_learning_rate_warms_up_then_decays_to_the_floor():
    cfg = TrainConfig(steps=1000, lr=1e-3, min_lr=1e-5, warmup=0.01)
    assert learning_rate(0, cfg) == pytest.approx(1e-4)                         # 1/10 of the way through warm-up
    assert learning_rate(9, cfg) == pytest.approx(1e-3)
    assert learning_rate(505, cfg) == pytest.approx((1e-3 + 1e-5) / 2, rel=1e-3)  # half-way down the cosine
    assert learning_rate(1000, cfg) == pytest.approx(1e-5)
    steps = [learning_rate(s, cfg) for s in range(10, 1000)]
    assert all(a >= b for a, b in zip(steps, steps[1:]))


def test_configs_reject_unknown_keys_and_ship_valid(tmp_path):
    from animatable.train import CONFIG_DIR
    for path in CONFIG_DIR.glob("*.json"):
        TrainConfig.load(path)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"model": "tiny", "stpes": 5}))
    with pytest.raises(ValueError, match="stpes"):
        TrainConfig.load(bad)


def test_real_character_validation_runs_on_a_rigged_folder(tmp_path, capsule):
    from dataclasses import replace
    from animatable.eval.real import evaluate_real
    from animatable.io.gltf_export import write_glb
    from animatable.model.config import PRESETS
    from animatable.model.network import Rigger
    from animatable.skeleton import load_skeleton
    mesh, rig = capsule
    write_glb(tmp_path / "capsule.glb", mesh, rig)
    torch.manual_seed(0)
    model = Rigger(replace(PRESETS["tiny"], n_points=512, n_latents=32), load_skeleton("standard")).eval()
    from animatable.predict import Predictor
    rows = evaluate_real(Predictor(model), tmp_path)
    assert [r["input"] for r in rows] == ["rest", "posed"] and rows[0]["bones"] == 52
    assert all(np.isfinite(r["joint_err_pct"]) and 0 <= r["weight_err"] <= 1 and 0 <= r["heat_weight_err"] <= 1 for r in rows)
