import json
from pathlib import Path

import numpy as np
import pytest
import torch

from animatable.cli import main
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
    bad.write_text(json.dumps({"model": "tiny", "tune": "everything"}))
    with pytest.raises(ValueError, match="tune"):                                 # at load, not in a worker later
        TrainConfig.load(bad)
    assert main(["train", "--config", str(bad)]) == 2                            # a one-line error, no traceback
    bad.write_text(json.dumps({"model": "tiny", "frame": 1.1, "frame_jitter": 1.1}))
    with pytest.raises(ValueError, match="frame_jitter"):                         # no shrink drawn at or below zero
        TrainConfig.load(bad)
    for bad_tilt in ({"tilt": 20, "tilt_share": 1.5}, {"tilt": -5, "tilt_share": 0.5}):
        bad.write_text(json.dumps({"model": "tiny", **bad_tilt}))
        with pytest.raises(ValueError, match="tilt"):
            TrainConfig.load(bad)
    from animatable.model.config import ModelConfig
    for points, latents in ((32, 0), (0, 8), (8, 16)):                             # hand samples need both, latents among them
        with pytest.raises(ValueError, match="hand_latents"):
            ModelConfig(hand_points=points, hand_latents=latents)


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
    from animatable.train import validate_real
    logged = validate_real(model, str(tmp_path))                                  # what a training run logs
    assert set(logged) == {"val_real_rest_joint_err_pct", "val_real_posed_joint_err_pct", "val_real_weight_err"}
    assert logged["val_real_rest_joint_err_pct"] == pytest.approx(rows[0]["joint_err_pct"], rel=1e-4)
    held = validate_real(model, str(tmp_path), holdout=("capsule",))              # the one character, held out
    assert held["val_real_heldout_posed_joint_err_pct"] == pytest.approx(held["val_real_posed_joint_err_pct"])
    assert "val_real_heldout_rest_joint_err_pct" not in validate_real(model, str(tmp_path), holdout=("other",))


def test_real_characters_join_the_training_stream_but_the_held_out_ones_never(tmp_path, capsule):
    from dataclasses import replace
    from animatable.data.shards import OnTheFlyDataset, RealSource
    from animatable.data.synthetic import SampleConfig
    from animatable.io.gltf_export import write_glb
    mesh, rig = capsule
    write_glb(tmp_path / "kept.glb", mesh, rig)
    bind = rig.bind.copy()
    bind[:, :3, 3] *= 3
    write_glb(tmp_path / "held.glb", replace(mesh, vertices=mesh.vertices * 3), replace(rig, bind=bind, tails=rig.tails * 3))
    assert [Path(b.info["source"]).stem for b, _ in RealSource(tmp_path, skip=("held",)).items] == ["kept"]
    with pytest.raises(ValueError, match="left to train on"):
        RealSource(tmp_path, skip=("held", "kept"))
    stream = iter(OnTheFlyDataset(0, SampleConfig(n_points=256, n_queries=64), real=str(tmp_path), real_share=1.0,
                                  skip=("held",)))
    samples = [next(stream) for _ in range(6)]
    assert all(s["phenotype"][0] == -1 for s in samples)                         # every one a real character
    heights = [float(np.ptp(s["heads"][:, 1])) for s in samples]                   # posed: about the rest height
    assert max(heights) < 1.5 * np.ptp(rig.bind[:, 1, 3])                         # the kept one only, never 3x
    assert all((s["bone_scales"] == 1).all() for s in samples)                    # as it is made


def test_real_characters_can_be_given_cartoon_proportions(tmp_path, capsule):
    from animatable.data.shards import OnTheFlyDataset
    from animatable.data.synthetic import SampleConfig
    from animatable.io.gltf_export import write_glb
    mesh, rig = capsule
    write_glb(tmp_path / "kept.glb", mesh, rig)
    stream = iter(OnTheFlyDataset(0, SampleConfig(n_points=256, n_queries=64), real=str(tmp_path), real_share=1.0,
                                  real_stylise=0.5))
    samples = [next(stream) for _ in range(6)]
    scales = np.stack([s["bone_scales"] for s in samples])                       # (6, K, 2)
    assert (scales != 1).any(axis=(1, 2)).sum() >= 4                             # most restyled (strength 0.5 × √U)
    lo, hi = 0.55 * 0.7, 3.0 * 1.3                                               # full strength's extremes (length × width)
    assert lo ** 0.5 < scales.min() and scales.max() < hi ** 0.5                 # half strength: their square roots


def test_a_grafted_part_lands_at_the_bodys_joint_with_its_own_rig(capsule):
    from dataclasses import replace
    from animatable.data.kitbash import PARTS, grafted
    from animatable.data.real import standard_body
    mesh, rig = capsule
    body, mask = standard_body(replace(mesh, rig=rig))
    s = body.skeleton
    # the donor: the same character twice the size and elsewhere, its arms' tips pulled out 0.1 and no fingers
    donor = replace(body, vertices=2 * body.vertices + [5, 1, 0], heads=2 * body.heads + [5, 1, 0],
                    tails=2 * body.tails + [5, 1, 0])
    donor_mask = mask & ~s.fingers
    rng = np.random.default_rng(0)
    for part in PARTS:
        out, out_mask = grafted(body, mask, donor, donor_mask, part, rng)
        bones = np.logical_or.reduce([s.subtree(s.index(r)) for r in PARTS[part]])
        assert np.allclose(out.heads, body.heads) and np.allclose(out.tails, body.tails)  # scaled by 1/2, moved back
        assert (out_mask[bones] == donor_mask[bones]).all() and (out_mask[~bones] == mask[~bones]).all()
        assert np.allclose(out.weights.sum(1), 1) and out.faces.max() < len(out.vertices)
        own = body.weights[:, bones].sum(1)
        assert len(out.vertices) == (own <= 0.9).sum() + (own > 0.1).sum()     # the seam's vertices twice
    arm = s.index("mixamorig:LeftArm")
    left = s.subtree(arm)                                                      # a donor whose left arm is 1.5x long
    stretch = lambda p: np.where(left[:, None], body.heads[arm] + (p - body.heads[arm]) * [1.5, 1, 1], p)
    longer = replace(body, heads=stretch(body.heads), tails=stretch(body.tails))
    scales = [grafted(body, mask, longer, mask, "arms", rng)[0].info["grafted"][0][2] for _ in range(8)]
    assert min(scales) > (1 / 1.5 + 1) / 2 - 1e-3 and max(scales) <= 1 and np.ptp(scales) > 0  # between length, height


def test_kitbashed_real_characters_join_the_stream(tmp_path, capsule):
    from dataclasses import replace
    from animatable.data.shards import OnTheFlyDataset, RealSource
    from animatable.data.synthetic import SampleConfig
    from animatable.io.gltf_export import write_glb
    mesh, rig = capsule
    write_glb(tmp_path / "small.glb", mesh, rig)
    assert RealSource(tmp_path, kitbash=1.0).kitbash == 0                       # one character: nothing to graft
    bind = rig.bind.copy()
    bind[:, :3, 3] *= 3
    write_glb(tmp_path / "big.glb", replace(mesh, vertices=mesh.vertices * 3), replace(rig, bind=bind, tails=rig.tails * 3))
    rng = np.random.default_rng(0)
    drawn = [RealSource(tmp_path, kitbash=1.0).draw(rng)[0] for _ in range(4)]
    for body in drawn:                                                          # each part from the other one
        assert body.info["grafted"] and all(Path(src).stem != Path(body.info["source"]).stem
                                            for _, src, _ in body.info["grafted"])
    plain, mixed = (iter(OnTheFlyDataset(0, SampleConfig(n_points=256, n_queries=64, mesh=True), real=str(tmp_path),
                                         real_share=1.0, real_kitbash=k)) for k in (0.0, 1.0))
    sizes = lambda stream: {len(next(stream)["vertices"]) for _ in range(6)}
    assert sizes(plain) == {len(mesh.vertices)} and len(mesh.vertices) not in sizes(mixed)  # grafts: seams twice


def test_extra_bone_fine_tune_trains_only_the_extra_queries_and_the_weight_layer(tmp_path):
    from dataclasses import replace
    from animatable.model.config import PRESETS
    from animatable.model.network import Rigger
    from animatable.skeleton import load_skeleton
    from animatable.train import export_weights, fine_tuned_parameters, initialised
    cfg = replace(PRESETS["tiny"], n_points=128, n_latents=16)
    standard, extended = load_skeleton("standard"), load_skeleton("ears-tail")
    torch.manual_seed(0)
    base = Rigger(cfg, standard)
    path = export_weights(base, tmp_path / "base.pt", {})
    model = initialised(Rigger(replace(cfg, n_bones=extended.n_bones), extended), path)
    K = standard.n_bones
    assert torch.allclose(model.bones.queries[:K], base.bones.queries.half().float())
    before = {k: v.clone() for k, v in model.state_dict().items()}
    opt = torch.optim.AdamW(fine_tuned_parameters(model, K), lr=1e-2, weight_decay=0.0)
    g = torch.Generator().manual_seed(1)
    B, N, Q, E = 2, 128, 32, extended.n_bones
    batch = {"points": torch.rand(B, N, 3, generator=g) * 2 - 1, "normals": torch.zeros(B, N, 3),
             "latent_idx": torch.randint(0, N, (B, 16), generator=g), "queries": torch.rand(B, Q, 3, generator=g),
             "query_weights": torch.softmax(torch.randn(B, Q, E, generator=g), -1), "heads": torch.rand(B, E, 3, generator=g),
             "tails": torch.rand(B, E, 3, generator=g), "rest_heads": torch.rand(B, E, 3, generator=g),
             "rest_tails": torch.rand(B, E, 3, generator=g), "bone_mask": torch.ones(B, E, dtype=torch.bool),
             "pose_to_rest": torch.cat([torch.ones(B, E, 1), torch.zeros(B, E, 7)], -1)}
    for _ in range(2):
        _, losses = model(batch)
        opt.zero_grad()
        losses["total"].backward()
        opt.step()
    after = model.state_dict()
    changed = {k for k in after if not torch.equal(after[k], before[k])}
    assert changed == {"bones.queries", "weights.head.net.2.weight", "weights.head.net.2.bias"}
    assert torch.equal(after["bones.queries"][:K], before["bones.queries"][:K])   # the standard bones stay as trained
    assert not torch.equal(after["bones.queries"][K:], before["bones.queries"][K:])
    model = initialised(Rigger(replace(cfg, n_bones=extended.n_bones), extended), path)
    before = {k: v.clone() for k, v in model.state_dict().items()}
    opt = torch.optim.AdamW(fine_tuned_parameters(model, K, "decoders"), lr=1e-2, weight_decay=0.0)
    _, losses = model(batch)
    losses["total"].backward()
    opt.step()
    changed = {k for k, v in model.state_dict().items() if not torch.equal(v, before[k])}
    assert changed and not any(k.startswith("encoder.") for k in changed)        # decoders learn, the encoder stays
    assert {k.split(".")[0] for k in changed} == {"weights", "bones", "structure"}


def test_a_standard_fine_tune_can_freeze_the_shape_encoder():
    from dataclasses import replace
    from animatable.model.config import PRESETS
    from animatable.model.network import Rigger
    from animatable.skeleton import load_skeleton
    from animatable.train import learning_parameters
    model = Rigger(replace(PRESETS["tiny"], n_points=128, n_latents=16), load_skeleton("standard"))
    names = {id(p): n for n, p in model.named_parameters()}
    learning = lambda cfg: {names[id(p)].split(".")[0] for p in learning_parameters(model, cfg)}
    assert learning(TrainConfig(model="tiny", tune="decoders")) == {"weights", "bones", "structure"}
    assert not any(p.requires_grad for p in model.encoder.parameters())
    assert len(learning_parameters(model, TrainConfig(model="tiny"))) == len(list(model.parameters()))


def test_training_runs_under_torchrun_with_two_ranks(tmp_path):
    import subprocess
    import sys
    from animatable.train import CONFIG_DIR
    config = json.loads((CONFIG_DIR / "tiny.json").read_text())
    config.update(out=str(tmp_path / "run"), steps=2, val_every=2, val_samples=2, ckpt_every=2, batch_size=2,
                  frame=1.2, frame_jitter=0.1, hand_points=32, hand_latents=8, uniform_share=0.5, tilt=20, tilt_share=0.5)
    (tmp_path / "tiny.json").write_text(json.dumps(config))
    run = subprocess.run([sys.executable, "-m", "torch.distributed.run", "--standalone", "--nproc_per_node", "2",
                          "-m", "animatable", "train", "--config", str(tmp_path / "tiny.json")],
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr[-2000:]
    assert "ranks 2" in run.stdout
    log = [json.loads(line) for line in (tmp_path / "run" / "log.jsonl").read_text().splitlines()]
    assert [r["step"] for r in log] == [1, 2] and "val_joint_err_pct" in log[-1]       # one log, rank 0's
    assert (tmp_path / "run" / "ckpt.pt").exists() and (tmp_path / "run" / "step2_fp16.pt").exists()
    exported = torch.load(tmp_path / "run" / "step2_fp16.pt", weights_only=False)
    assert exported["model_config"]["frame"] == 1.2                              # inference shrinks as trained
    assert (exported["model_config"]["hand_points"], exported["model_config"]["hand_latents"]) == (32, 8)
    ckpt = torch.load(tmp_path / "run" / "ckpt.pt", weights_only=False)
    ckpt["real_trained_on"] = ["a_char"]                            # as a run from weights trained on one records it
    torch.save(ckpt, tmp_path / "run" / "ckpt.pt")
    config.update(steps=3, val_every=3, ckpt_every=3)
    (tmp_path / "tiny.json").write_text(json.dumps(config))
    assert main(["train", "--config", str(tmp_path / "tiny.json")]) == 0          # resumed in one process
    assert torch.load(tmp_path / "run" / "step3_fp16.pt", weights_only=False)["meta"]["real_trained_on"] == ["a_char"]


def test_soup_tool_writes_the_weighted_average_and_refuses_other_models(tmp_path):
    import subprocess
    import sys
    from dataclasses import replace
    from animatable.model.config import PRESETS
    from animatable.model.network import Rigger, load_rigger
    from animatable.skeleton import load_skeleton
    from animatable.train import export_weights
    cfg, skeleton = replace(PRESETS["tiny"], n_points=128, n_latents=16), load_skeleton("standard")
    paths = []
    for seed, trained in ((0, ["a_char"]), (1, ["b_char"])):
        torch.manual_seed(seed)
        paths.append(export_weights(Rigger(cfg, skeleton), tmp_path / f"{seed}.pt", {"real_trained_on": trained}))
    tool = Path(__file__).resolve().parents[1] / "tools" / "soup.py"
    out = tmp_path / "soup.pt"
    subprocess.run([sys.executable, str(tool), *map(str, paths), "--mix", "0.25", "-o", str(out)], check=True)
    a, b = (load_rigger(p, skeleton).state_dict() for p in paths)
    souped = load_rigger(out, skeleton)
    for key, value in souped.state_dict().items():
        if value.is_floating_point():
            assert torch.allclose(value, 0.75 * a[key] + 0.25 * b[key], atol=2e-3), key
    assert set(souped.trained_on) == {"a_char", "b_char"}             # held-out checks must leave out either's characters
    subprocess.run([sys.executable, str(tool), *map(str, paths), str(paths[0]), "--mix", "0.5", "-o", str(out)], check=True)
    for key, value in load_rigger(out, skeleton).state_dict().items():     # the two after the first share half
        if value.is_floating_point():
            assert torch.allclose(value, 0.75 * a[key] + 0.25 * b[key], atol=2e-3), key
    export_weights(Rigger(replace(cfg, dim=cfg.dim * 2), skeleton), tmp_path / "big.pt", {})
    bad = subprocess.run([sys.executable, str(tool), str(paths[0]), str(tmp_path / "big.pt"), "-o", str(out)],
                         capture_output=True, text=True)
    assert bad.returncode != 0 and "different models" in bad.stderr
    original = paths[0].read_bytes()
    for args in (["--mix", "1.5", "-o", str(out)], ["-o", str(paths[0])]):     # extrapolation; overwriting an input
        bad = subprocess.run([sys.executable, str(tool), *map(str, paths), *args], capture_output=True, text=True)
        assert bad.returncode != 0 and "Traceback" not in bad.stderr
    assert paths[0].read_bytes() == original                                        # the input untouched


def test_a_fine_tune_records_the_real_characters_its_init_was_trained_on(tmp_path):
    from dataclasses import replace
    from types import SimpleNamespace
    from animatable.model.config import PRESETS
    from animatable.model.network import Rigger
    from animatable.skeleton import load_skeleton
    from animatable.train import export_weights, real_trained_on
    init = export_weights(Rigger(replace(PRESETS["tiny"], n_points=128, n_latents=16), load_skeleton("standard")),
                          tmp_path / "init.pt", {"real_trained_on": ["a_char"]})
    # without real characters of its own, a fine-tune still knows its parent's: held-out checks must leave them out
    assert real_trained_on(TrainConfig(model="tiny", init=str(init))) == ["a_char"]
    read = [(SimpleNamespace(info={"source": f"/data/{stem}.glb"}), None) for stem in ("b_char", "c_char")]
    cfg = TrainConfig(model="tiny", init=str(init), real_share=0.5, holdout=("c_char",))
    assert real_trained_on(cfg, read) == ["a_char", "b_char"]
    assert real_trained_on(replace(cfg, init=""), read) == ["b_char"]


def test_validation_reads_roots_alike_both_ways_and_leaves_the_model_training(capsule):
    """Teacher forcing changes only what parents tell their children: the root, which has none, reads the same
    free-running and teacher-forced; the others differ (an untrained model's parents are wrong); validation puts
    the model back in training mode, and its distances are those of the heads to the truth."""
    from dataclasses import replace
    from animatable.data.bodies import Body
    from animatable.data.poses import random_pose
    from animatable.data.synthetic import SampleConfig, posed_sample
    from animatable.model.config import PRESETS
    from animatable.model.network import Rigger
    from animatable.skeleton import load_skeleton
    from animatable.train import head_distances, validation_readings
    mesh, rig = capsule
    skeleton = load_skeleton("standard")
    body = Body(mesh.vertices, mesh.faces, rig.weights, rig.heads, rig.tails, skeleton, {})
    rng = np.random.default_rng(0)
    samples = [{**posed_sample(body, random_pose(skeleton, rng, intensity=0.5), rng,
                               SampleConfig(n_points=256, n_queries=64)), "posed_height": 2.0} for _ in range(3)]
    torch.manual_seed(0)
    model = Rigger(replace(PRESETS["tiny"], n_points=256, n_latents=32), skeleton).train()
    read = list(validation_readings(model, samples, TrainConfig(batch_size=2, bf16=False)))
    assert model.training and len(read) == 2                                       # batches of 2 and 1
    roots = torch.as_tensor(skeleton.parents < 0)
    for batch, free, teacher, to_pct in read:
        f, t = free["joints"], teacher["joints"]
        assert torch.allclose(f[:, roots], t[:, roots], atol=1e-5)
        assert not torch.allclose(f[:, ~roots], t[:, ~roots], atol=1e-3)
        assert torch.allclose(to_pct, 100 * batch["scale"][:, None] / 2.0)
        off = torch.tensor([0.3, 0.4, 0.0])                                        # 0.5 from every true head
        shifted = {"joints": torch.cat([batch["heads"] + off, f[..., 3:]], -1)}
        assert torch.allclose(head_distances(shifted, batch), torch.full(batch["heads"].shape[:2], 0.5), atol=1e-5)
