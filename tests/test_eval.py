"""Evaluation metrics against known answers, and `animatable eval` end to end on a folder holding the sample."""

import json
from pathlib import Path

import numpy as np
import pytest

from animatable.cli import main
from animatable.eval.evaluate import character_rng, deformation, template_bones, _test_poses
from animatable.eval.metrics import weight_error
from animatable.eval.skeleton_metrics import bone_matching, cd_b2b, cd_j2b, cd_j2j, chamfer, skeleton_scores
from animatable.data.real import standard_body
from animatable.io import read_character
from animatable.rigs import rig_from_bones
from animatable.skeleton import load_skeleton

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT / "samples" / "mannequin.glb"


@pytest.fixture(scope="module")
def template():
    s = load_skeleton("standard")
    return s, s.heads, s.tails


def test_each_character_gets_its_own_reproducible_pose_and_turn():
    from animatable.data.poses import whole_body_turn
    names = ["m2m_human_female", "m2m_human_male", "quaternius_knight", "robot_expressive"]
    turns = [whole_body_turn(character_rng(n)) for n in names]
    assert all(not np.allclose(a, b) for i, a in enumerate(turns) for b in turns[i + 1:])
    assert np.array_equal(whole_body_turn(character_rng("quaternius_knight")), turns[2])


def test_the_a_pose_input_hangs_the_arms_and_keeps_the_other_inputs():
    """The A-pose input is the rest with its upper arms A_POSE below horizontal and nothing else moved; it draws
    nothing, so the posed and turned inputs are those of an eval without it."""
    from dataclasses import replace

    from animatable.data.poses import arms_below
    from animatable.eval.evaluate import A_POSE, eval_inputs, posed_input

    mesh = read_character(SAMPLE)
    body, _ = standard_body(mesh, load_skeleton("standard"))
    inputs, _ = eval_inputs(replace(mesh, rig=None), body, character_rng("mannequin"))
    character, heads, _ = inputs["A-pose"]
    assert np.allclose(arms_below(body.skeleton, heads), A_POSE, atol=0.5)
    assert np.allclose(arms_below(body.skeleton, body.heads), 0.0, atol=3.0)     # the sample stands in a T-pose
    legs = [body.skeleton.index(n) for n in body.skeleton.names if "Leg" in n or "Foot" in n]
    assert np.allclose(heads[legs], body.heads[legs]) and not np.allclose(character.vertices, mesh.vertices)
    alone, _ = posed_input(replace(mesh, rig=None), body, character_rng("mannequin"))
    assert np.array_equal(inputs["posed"][0].vertices, alone.vertices)


def test_the_posed_input_stands_on_the_rest_inputs_floor_and_its_truth_moves_with_it():
    """A pose bends the legs about the hips, which stay put, so the skinned body's feet float above where the rest
    stands; the eval lifts it down onto the rest's floor, as a posed character stands, and its truth with it."""
    from dataclasses import replace
    from animatable.eval.evaluate import POSE_INTENSITY, posed_as, posed_input
    from animatable.data.poses import random_pose
    from animatable.geometry import transforms
    from animatable.geometry.skinning import linear_blend
    from animatable.rigging import FLOOR

    mesh = read_character(SAMPLE)
    body, _ = standard_body(mesh, load_skeleton("standard"))
    floor = lambda v: np.quantile(v[:, 1], FLOOR)
    lifts = []
    for seed in range(4):
        posed, M = posed_input(replace(mesh, rig=None), body, character_rng("mannequin", seed))
        assert np.isclose(floor(posed.vertices), floor(mesh.vertices), atol=1e-6)
        assert np.allclose(posed.vertices, linear_blend(body.vertices, body.weights.astype(np.float64), M), atol=1e-5)
        pose = random_pose(body.skeleton, character_rng("mannequin", seed), intensity=POSE_INTENSITY)
        floating, F = posed_as(replace(mesh, rig=None), body, pose)             # the same pose before the lift
        lifts.append(floor(mesh.vertices) - floor(floating.vertices))
        assert np.allclose(transforms.apply(M, body.heads[:, None])[:, 0],
                           transforms.apply(F, body.heads[:, None])[:, 0] + [0, lifts[-1], 0])
    assert max(abs(np.array(lifts))) > 0.005 * np.ptp(mesh.vertices[:, 1])        # the poses did lift the feet


def test_identical_skeletons_score_zero_and_match_fully(template):
    s, h, t = template
    got = skeleton_scores(h, t, h, t, scale=1.0)
    assert got["cd_j2j"] == got["cd_j2b"] == got["cd_b2b"] == 0
    assert got["precision"] == got["recall"] == got["f1"] == got["iou"] == 1


def test_a_shifted_skeleton_scores_the_shift():
    grid = np.stack(np.meshgrid(*[np.arange(4.0)] * 3), -1).reshape(-1, 3)  # joints 1 apart
    shift = np.array([0.03, -0.04, 0.0])                                       # |shift| = 0.05
    assert np.isclose(cd_j2j(grid + shift, grid), 0.05)
    assert np.isclose(chamfer(grid, grid + shift), 0.05)
    heads, tails = np.zeros((1, 3)), np.array([[0.0, 1.0, 0.0]])               # one bone along y, moved along x
    assert np.isclose(cd_b2b((heads + [0.2, 0, 0], tails + [0.2, 0, 0]), (heads, tails)), 0.2)
    assert np.isclose(cd_j2b(heads + [0.2, 0, 0], (heads + [0.2, 0, 0], tails + [0.2, 0, 0]), heads, (heads, tails)), 0.2)
    inside, outside = bone_matching(grid + shift, grid, 0.06), bone_matching(grid + shift, grid, 0.04)
    assert inside["f1"] == 1 and outside["f1"] == 0 and outside["iou"] == 0
    half = bone_matching(np.r_[grid, grid + 10], grid, 0.01)                   # twice as many predictions
    assert half["precision"] == 0.5 and half["recall"] == 1 and np.isclose(half["iou"], 0.5)


def test_weight_and_deformation_errors_are_zero_for_the_truth():
    body, mask = standard_body(read_character(SAMPLE))
    truth = rig_from_bones(body.skeleton, body.heads, body.tails, body.weights)
    poses = _test_poses(truth, mask)
    height = np.ptp(body.vertices[:, 1])
    assert weight_error(body.weights, body.weights) == 0
    assert deformation(truth, body.heads, body.tails, body.weights, body, poses, height) < 1e-9
    assert deformation(truth, body.heads + [0, 0.05 * height, 0], body.tails + [0, 0.05 * height, 0], body.weights, body, poses, height) > 0.1
    K = body.weights.shape[1]
    a, b = np.eye(K)[body.weights.argmax(1)], np.eye(K)[(body.weights.argmax(1) + 1) % K]
    assert np.isclose(weight_error(a, b), 1)                                  # disjoint weights: 1


def test_template_baseline_fills_the_character_height(template):
    s, _, _ = template
    body, _ = standard_body(read_character(SAMPLE))
    th, tt = template_bones(s, body.vertices)
    top = max(th[:, 1].max(), tt[:, 1].max())
    assert body.vertices[:, 1].min() < th[:, 1].min() < top < body.vertices[:, 1].max()


def test_eval_command_writes_page_json_and_figures(tmp_path):
    data = tmp_path / "data"
    data.mkdir()
    (data / "mannequin.glb").write_bytes(SAMPLE.read_bytes())
    out = tmp_path / "docs" / "evaluation.md"
    assert main(["eval", "--data", str(data), "-o", str(out)]) == 0
    page = out.read_text()
    assert "| animatable | rest |" in page and "paper" in page and "mannequin" in page
    assert f"Command: `animatable eval --data {data} -o {out}`" in page        # the command as it was given
    rows = json.loads(out.with_suffix(".json").read_text())["rows"]
    rest = next(r for r in rows if r["input"] == "rest")
    assert 0 <= rest["ours_f1"] <= 1 and rest["ours_joint_err_pct"] > 0
    assert sorted(r["input"] for r in rows) == ["A-pose", "posed", "rest", "turned"]
    assert "| animatable | A-pose |" in page and "A-posed inputs: body joint error" in page
    assert rest["heat_weight_err"] < rest["template_weight_err"]               # the true skeleton beats the template
    mean = 0.5 * (rest["ours_weight_err"] + rest["ours_heat_weight_err"])       # L1 to the truth: the mean's error is
    assert rest["ours_blend_weight_err"] <= mean + 0.01                         # at most the errors' mean (pruning aside)
    assert "`--weights blend` | predicted" in page
    for png in ("evaluation_bars.png", "evaluation_sheet.png"):
        assert (out.parent / "images" / png).stat().st_size > 10_000
    assert main(["eval", "--data", str(tmp_path / "none"), "-o", str(out)]) == 2
    from animatable.eval.report import markdown                                # weights trained on one of two
    meta = json.loads(out.with_suffix(".json").read_text())["meta"]
    assert "mannequin" not in meta["trained_on"]                                 # the sample: never trained on
    other = [{**r, "character": "other", "ours_joint_err_pct": 9.876} for r in rows if r["input"] in ("rest", "posed")]
    page = markdown(rows + other, [], {**meta, "trained_on": ["mannequin"]}, {})
    assert "| mannequin † |" in page and "| other |" in page
    assert "| animatable | rest, never trained on (1) |" in page and page.count("| 9.88 |") == 2  # rest and posed
