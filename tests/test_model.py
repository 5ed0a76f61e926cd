"""The network's contracts: shapes, the ancestor mask, the zero-initialised normal branch, unit dual quaternions,
level-by-level decoding equal to teacher forcing on its own outputs, and a tiny model that overfits."""

from dataclasses import replace

import numpy as np
import pytest
import torch

from animatable.model.config import PRESETS
from animatable.model.network import LOSS_WEIGHTS, Rigger
from animatable.model.structure import unit_dual_quaternion
from animatable.skeleton import load_skeleton

SKELETON = load_skeleton("standard")
CFG = replace(PRESETS["tiny"], n_points=256, n_latents=32)


def fake_batch(B=2, N=256, Q=64, seed=0):
    g = torch.Generator().manual_seed(seed)
    return {"points": torch.rand(B, N, 3, generator=g) * 2 - 1, "normals": torch.nn.functional.normalize(torch.randn(B, N, 3, generator=g), dim=-1),
            "latent_idx": torch.randint(0, N, (B, CFG.n_latents), generator=g), "queries": torch.rand(B, Q, 3, generator=g) * 2 - 1}


def test_output_shapes():
    torch.manual_seed(0)
    model = Rigger(CFG, SKELETON)
    out, losses = model(fake_batch())
    assert losses is None
    assert out["weight_logits"].shape == (2, 64, 52) and out["joints"].shape == (2, 52, 6) and out["pose"].shape == (2, 52, 8)
    batch = fake_batch()
    model.eval()
    with torch.no_grad():
        full, _ = model(batch)
        bones, _ = model({k: v for k, v in batch.items() if k != "queries"})  # no queries: the same bones, no weights
    assert "weight_logits" not in bones and torch.equal(bones["joints"], full["joints"]) and torch.equal(bones["pose"], full["pose"])


def test_coarse_model_decodes_bones_only():
    torch.manual_seed(0)
    coarse = Rigger(replace(CFG, weights=False, parents=False), SKELETON).eval()
    assert coarse.weights is None
    assert sum(p.numel() for p in coarse.parameters()) < sum(p.numel() for p in Rigger(CFG, SKELETON).parameters())
    batch = fake_batch()
    out, _ = coarse(batch)
    assert "weight_logits" not in out and out["joints"].shape == (2, 52, 6)
    K = SKELETON.n_bones
    targets = {"heads": torch.rand(2, K, 3), "tails": torch.rand(2, K, 3), "rest_heads": torch.rand(2, K, 3),
               "rest_tails": torch.rand(2, K, 3), "pose_to_rest": unit_dual_quaternion(torch.randn(2, K, 8)),
               "bone_mask": torch.ones(2, K, dtype=torch.bool)}
    taught, losses = coarse({**batch, **targets})
    assert set(losses) == {"joints", "pose", "prior", "total"} and torch.isfinite(losses["total"])
    assert torch.allclose(taught["joints"], out["joints"], atol=1e-5)          # no parent attributes: nothing leaks in
    losses["total"].backward()



def test_loss_weights_scale_each_term_in_the_total():
    torch.manual_seed(0)
    model = Rigger(CFG, SKELETON)
    K = SKELETON.n_bones
    batch = {**fake_batch(), "query_weights": torch.softmax(torch.randn(2, 64, K), -1), "heads": torch.rand(2, K, 3),
             "tails": torch.rand(2, K, 3), "rest_heads": torch.rand(2, K, 3), "rest_tails": torch.rand(2, K, 3),
             "pose_to_rest": unit_dual_quaternion(torch.randn(2, K, 8)), "bone_mask": torch.ones(2, K, dtype=torch.bool)}
    _, plain = model(batch)
    _, heavy = model(batch, loss_weights={**LOSS_WEIGHTS, "joints": 5.0})
    assert torch.allclose(plain["joints"], heavy["joints"])
    assert torch.allclose(heavy["total"] - plain["total"], 4 * plain["joints"], atol=1e-5)
    assert torch.allclose(plain["total"], sum(LOSS_WEIGHTS[k] * v for k, v in plain.items() if k != "total"))

def test_dual_quaternion_head_is_unit_rigid():
    dq = unit_dual_quaternion(torch.randn(100, 8) * 3)
    assert torch.allclose(dq[:, :4].norm(dim=-1), torch.ones(100), atol=1e-6)
    assert torch.allclose((dq[:, :4] * dq[:, 4:]).sum(-1), torch.zeros(100), atol=1e-6)


def test_bones_attend_only_to_ancestors():
    torch.manual_seed(0)
    structure = Rigger(CFG, SKELETON).structure.eval()
    tokens, attrs = torch.randn(1, 52, CFG.dim), torch.randn(1, 52, 14)
    base, _ = structure(tokens, attrs)
    hand = SKELETON.index("mixamorig:LeftHand")
    poked = tokens.clone()
    poked[0, hand] += torch.randn(CFG.dim) * 3                                   # change the left hand's token
    moved, _ = structure(poked, attrs)
    changed = (moved - base).abs().amax(-1)[0] > 1e-6                             # (K,)
    descendants = set(np.flatnonzero(SKELETON.subtree(hand)))
    assert set(np.flatnonzero(changed.numpy())) == descendants                   # only itself and its subtree react


def test_normal_branch_has_no_effect_at_initialisation():
    torch.manual_seed(0)
    model = Rigger(CFG, SKELETON).eval()
    batch = fake_batch()
    a, _ = model(batch)
    b, _ = model({**batch, "normals": -batch["normals"]})
    assert torch.allclose(a["weight_logits"], b["weight_logits"]) and torch.allclose(a["joints"], b["joints"])


def test_the_context_of_more_points_is_the_two_contexts_joined():
    """What a second reading with hand samples relies on (`predict.Predictor`): the encoder's per-point context of
    points A then B is A's and B's joined, so the latents from it are those of encoding them all at once."""
    torch.manual_seed(0)
    encoder = Rigger(CFG, SKELETON).eval().encoder
    torch.nn.init.normal_(encoder.normal_attn.proj.weight)                     # the normal branch live, as trained
    batch = fake_batch()
    points, normals, idx = batch["points"], batch["normals"], batch["latent_idx"]
    with torch.no_grad():
        whole = encoder(points, normals, idx)
        joined = tuple(torch.cat(parts, 1) for parts in zip(encoder.context(points[:, :200], normals[:, :200]),
                                                             encoder.context(points[:, 200:], normals[:, 200:])))
        assert torch.allclose(encoder.latents(joined, idx), whole, atol=1e-5)
        assert not torch.allclose(encoder.latents(joined[:1] + joined[1:][::-1], idx), whole, atol=1e-3)  # each part counts


def test_level_by_level_decoding_equals_teacher_forcing_on_its_own_outputs():
    torch.manual_seed(0)
    structure = Rigger(CFG, SKELETON).structure.eval()
    tokens = torch.randn(2, 52, CFG.dim)
    joints, dq = structure.decode(tokens)
    again, dq_again = structure(tokens, torch.cat([joints, dq], -1))
    assert torch.allclose(joints, again, atol=1e-5) and torch.allclose(dq, dq_again, atol=1e-5)


def test_tiny_model_overfits_two_samples(capsule):
    from animatable.data.batches import collate
    from animatable.data.bodies import Body
    from animatable.data.poses import random_pose
    from animatable.data.synthetic import SampleConfig, posed_sample
    mesh, rig = capsule
    body = Body(mesh.vertices, mesh.faces, rig.weights, rig.heads, rig.tails, SKELETON, {})
    rng = np.random.default_rng(0)
    samples = [posed_sample(body, random_pose(SKELETON, rng, intensity=0.5), rng, SampleConfig(n_points=256, n_queries=64))
               for _ in range(2)]
    batch = collate(samples, replace(CFG, n_points=256), np.random.default_rng(1), train=False)
    torch.manual_seed(0)
    model = Rigger(CFG, SKELETON)
    opt = torch.optim.AdamW(model.parameters(), lr=3e-3)
    first = None
    for step in range(300):
        _, losses = model(batch)
        opt.zero_grad()
        losses["total"].backward()
        opt.step()
        first = first if first is not None else {k: float(v.detach()) for k, v in losses.items()}
    final = {k: float(v.detach()) for k, v in losses.items()}
    assert final["joints"] < 0.15 * first["joints"] and final["joints"] < 0.05          # unit frame: 5 % of the half-size
    assert final["weights"] < 0.5 * first["weights"]


def test_exported_weights_load_back_exactly(tmp_path):
    from animatable.model.network import load_rigger
    from animatable.train import export_weights
    torch.manual_seed(0)
    model = Rigger(CFG, SKELETON).eval()
    path = export_weights(model, tmp_path / "w.pt", {"note": "test"})
    again = load_rigger(path, SKELETON)
    batch = fake_batch()
    a, _ = model(batch)
    b, _ = again(batch)
    assert torch.allclose(a["joints"], b["joints"], atol=5e-2)                 # fp16 rounding of the weights only
    with pytest.raises(ValueError, match="do not fit"):
        load_rigger(path, load_skeleton("ears-tail"))


def test_predictor_shrinks_the_input_by_the_models_frame_and_answers_in_the_input_frame():
    from animatable.predict import Predictor
    torch.manual_seed(0)
    model = Rigger(replace(CFG, frame=1.25), SKELETON).eval()
    seen = []
    encode = model.encoder.context                                                  # what the encoder reads
    model.encoder.context = lambda points, normals: (seen.append(float(points.abs().max())), encode(points, normals))[1]
    points = np.random.default_rng(0).normal(size=(256, 3)) * [0.3, 0.9, 0.2] + [5.0, 1.0, -2.0]
    normals = np.zeros_like(points)
    a = Predictor(model)(points, normals)
    assert seen[0] == pytest.approx(0.8, abs=1e-5)                                  # [-1/1.25, 1/1.25]
    b = Predictor(model)(2 * points + 1, normals)                                   # the answer follows the input
    assert np.allclose(b.heads, 2 * a.heads + 1, atol=1e-3 * np.ptp(points))


def test_predictor_with_hand_samples_reads_again_with_samples_about_the_hands_it_found():
    from animatable.data.batches import hand_balls, unit_frame
    from animatable.predict import Predictor
    torch.manual_seed(0)
    model = Rigger(replace(CFG, hand_points=32, hand_latents=4), SKELETON).eval()
    plain = Rigger(CFG, SKELETON).eval()
    plain.load_state_dict(model.state_dict())                                       # the same network, one reading
    read, picked = [], []                                                           # points encoded, latent indices
    encode, gather = model.encoder.context, model.encoder.latents
    model.encoder.context = lambda points, normals: (read.append(points[0].numpy()), encode(points, normals))[1]
    model.encoder.latents = lambda context, idx: (picked.append(idx[0].numpy()), gather(context, idx))[1]
    rng = np.random.default_rng(0)
    points, pool = (rng.normal(size=(n, 3)) * [0.6, 0.9, 0.2] for n in (256, 4000))
    two = Predictor(model)(points, np.zeros_like(points), pool=(pool, np.zeros_like(pool)))
    assert [len(x) for x in read] == [256, 64] and [len(i) for i in picked] == [32, 32 + 8]  # the hands' samples added
    first = Predictor(plain)(points, np.zeros_like(points))                         # what the first reading found
    hands = np.concatenate(SKELETON.hands)
    body = np.setdiff1d(np.arange(SKELETON.n_bones), hands)
    assert np.allclose(two.heads[body], first.heads[body]) and np.allclose(two.spread[body], first.spread[body])
    assert not np.allclose(two.heads[hands], first.heads[hands])                    # the hands' from the second reading
    centre, scale = unit_frame(points, CFG.frame)
    centres, radii = hand_balls((first.heads - centre) / scale, (first.tails - centre) / scale, SKELETON.hands)
    x, idx = np.concatenate(read), picked[1]                                      # the second reading's
    every = (np.concatenate([points, pool]) - centre) / scale
    for h in range(2):
        part = x[256 + 32 * h: 256 + 32 * (h + 1)]
        d, all_d = np.linalg.norm(part - centres[h], axis=1), np.linalg.norm(every - centres[h], axis=1)
        assert (d < radii[h]).all() or np.allclose(np.sort(d), np.sort(all_d)[:32])  # in the ball, or its 32 nearest
        assert np.abs(every[None] - part[:, None]).sum(-1).min(1).max() < 1e-5     # drawn from the samples and the pool
        assert ((idx[32 + 4 * h: 36 + 4 * h] >= 256 + 32 * h) & (idx[32 + 4 * h: 36 + 4 * h] < 288 + 32 * h)).all()
