"""`animatable rig` end to end: files that open looking exactly like the input, a T-pose bind pose, posed inputs
brought back to the T-pose, options, reports, splats, batches and bad input."""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import animatable
from animatable.cli import main
from animatable.geometry import transforms
from animatable.geometry.rotations import axis_angle_to_matrix, rotation_angle
from animatable.geometry.unposing import agreeing_weights, rest_bones, tidy_bones, unposed_points
from animatable.io import read_character
from animatable.io.gltf_export import write_glb
from animatable.rigging import FLOOR, STRETCHED, _without_fingers
from animatable.skeleton import load_skeleton
from conftest import assert_valid_gltf, lying_sample, shared_file

ROOT = Path(__file__).resolve().parent.parent
SAMPLE = ROOT / "samples" / "mannequin.glb"


def heads_of(rig, *names):
    std = rig.standard_names()
    return np.stack([rig.heads[std.index(f"mixamorig:{n}")] for n in names])


def posed_copy(path: Path, out: Path, arms_down: float = 0.9, knee: float = 0.0) -> Path:
    """A static (unrigged) GLB of a rigged character with its arms lowered by ``arms_down`` radians."""
    character = read_character(path)
    rig = character.rig
    local = rig.rest_local().copy()
    std = rig.standard_names()
    for name, aa in (("LeftArm", [0, 0, -arms_down]), ("RightArm", [0, 0, arms_down]), ("LeftLeg", [knee, 0, 0])):
        k = std.index(f"mixamorig:{name}")
        local[k] = local[k] @ transforms.compose(axis_angle_to_matrix(np.array(aa, float)))
    moved = rig.deform(character.vertices, local)
    return write_glb(out, replace(character, vertices=moved, normals=None, rig=None), None)


@pytest.fixture(scope="module")
def sample_rig(tmp_path_factory):
    out = tmp_path_factory.mktemp("rig") / "sample.glb"
    report = out.with_suffix(".json")
    assert main(["rig", str(SAMPLE), "-o", str(out), "--report", str(report)]) == 0
    return out, json.loads(report.read_text())


def test_rigged_file_opens_exactly_like_the_input(sample_rig):
    out, _ = sample_rig
    assert_valid_gltf(out)
    src, got = read_character(SAMPLE), read_character(out)
    assert got.n_verts == src.n_verts and len(got.parts) == len(src.parts)
    assert np.array_equal(got.faces, src.faces)                                # vertex count and order kept
    assert len(got.materials) == len(src.materials)
    rig = got.rig
    assert rig.n_joints == 52 and rig.names[0] == "mixamorig:Hips"
    opened = rig.deform(got.vertices, rig.default_local())                     # what a viewer shows
    height = np.ptp(src.vertices[:, 1])
    assert np.abs(opened - src.vertices).max() < 1e-5 * height
    assert np.allclose(rig.weights.sum(1), 1, atol=1e-5) and ((rig.weights > 0).sum(1) <= 4).all()


def test_bind_pose_is_a_t_pose_in_the_input_frame(sample_rig):
    out, _ = sample_rig
    src, got = read_character(SAMPLE), read_character(out)
    arm, fore, hand = heads_of(got.rig, "LeftArm", "LeftForeArm", "LeftHand")
    height = np.ptp(src.vertices[:, 1])
    assert hand[0] > fore[0] > arm[0] > 0                                      # left arm out along +X
    assert abs(hand[1] - arm[1]) < 0.02 * height                               # and level
    floor = lambda v: np.quantile(v[:, 1], FLOOR)
    assert abs(floor(got.vertices) - floor(src.vertices)) < 1e-6 * height     # feet on the input's floor
    assert np.abs(got.vertices.mean(0) - src.vertices.mean(0)).max() < 0.05 * height  # not moved or rescaled


def test_posed_input_comes_back_in_t_pose(tmp_path):
    posed = posed_copy(SAMPLE, tmp_path / "posed.glb", arms_down=1.1)
    out = tmp_path / "rigged.glb"
    assert main(["rig", str(posed), "-o", str(out), "--pose", "rest"]) == 0
    assert_valid_gltf(out)
    src, got = read_character(posed), read_character(out)
    height = np.ptp(src.vertices[:, 1])
    rest_hand_y = got.vertices[:, 1][got.vertices[:, 0] > 0.8 * got.vertices[:, 0].max()].mean()
    posed_hand_y = src.vertices[:, 1][src.vertices[:, 0] > 0.8 * src.vertices[:, 0].max()].mean()
    arm = heads_of(got.rig, "LeftArm")[0]
    assert posed_hand_y < arm[1] - 0.12 * height                               # the input's hands hang low
    assert abs(rest_hand_y - arm[1]) < 0.05 * height                           # the rest pose's are at shoulder height
    assert np.allclose(got.rig.deform(got.vertices, got.rig.default_local()), got.vertices, atol=1e-6)  # opens at rest


def test_keep_pose_binds_the_input_as_it_is(tmp_path):
    posed = posed_copy(SAMPLE, tmp_path / "posed.glb")
    out = tmp_path / "kept.glb"
    assert main(["rig", str(posed), "-o", str(out), "--keep-pose"]) == 0
    src, got = read_character(posed), read_character(out)
    assert np.abs(got.vertices - src.vertices).max() < 1e-6


def test_no_fingers_merges_finger_weights_into_the_hands():
    full = animatable.rig(SAMPLE)
    cut = animatable.rig(SAMPLE, fingers=False)
    s = load_skeleton("standard")
    assert cut.rig.n_joints == 22 and not any("Index" in n for n in cut.rig.names)
    hand = cut.rig.names.index("mixamorig:LeftHand")
    left_hand_family = [k for k, n in enumerate(s.names) if n.startswith("mixamorig:LeftHand")]
    # vertices the full rig gives mostly to the left hand and fingers go to the hand
    mostly = full.weights[:, left_hand_family].sum(1) > 0.99
    assert mostly.sum() > 50 and cut.weights[mostly, hand].mean() > 0.9
    W = np.random.default_rng(0).random((10, s.n_bones))                    # before pruning the merge is exact
    _, merged, (names,) = _without_fingers(s, W, np.array(s.names))
    assert np.allclose(merged[:, list(names).index("mixamorig:LeftHand")], W[:, left_hand_family].sum(1))
    assert np.allclose(merged.sum(1), W.sum(1))


def test_blend_weights_are_the_mean_of_the_networks_and_bone_heats():
    """`--weights blend` keeps the network's skeleton and skins with the mean of its weights and bone heat's on that
    skeleton (pruned to 4 influences, so near the mean of the two pruned rigs, not equal to it)."""
    learned, heat, blend = (animatable.rig(SAMPLE, weights=w) for w in ("learned", "heat", "blend"))
    joints = learned.posed_heads()                                         # the same skeleton (its T-pose stands
    assert np.allclose(blend.posed_heads(), joints) and np.allclose(heat.posed_heads(), joints)  # by its weights' feet)
    mean = 0.5 * (learned.weights + heat.weights)
    off = lambda W: float(np.abs(blend.weights - W).sum(1).mean())
    assert off(mean) < 0.5 * min(off(learned.weights), off(heat.weights))
    assert np.allclose(blend.weights.sum(1), 1, atol=1e-5) and ((blend.weights > 0).sum(1) <= 4).all()
    with pytest.raises(ValueError, match="weights must be one of"):
        animatable.rig(SAMPLE, weights="mixed")


def test_one_reading_rigs_every_weight_source_as_rigging_anew_does():
    """The eval reads a character once and rigs it with each weight source (`rig_reading`): the same rigs as
    `rig_character` reading it each time."""
    from animatable.predict import Predictor
    from animatable.rigging import RigOptions, character_reading, rig_character, rig_reading

    character, predictor = read_character(SAMPLE), Predictor.load()
    reading = character_reading(character, predictor)
    for source in ("learned", "heat"):
        options = RigOptions(weights=source)
        a, b = rig_reading(character, reading, predictor, options), rig_character(character, predictor, options)
        assert np.array_equal(a.heads, b.heads) and np.array_equal(a.weights, b.weights)
        assert np.array_equal(a.character.points, b.character.points)
        assert set(a.report["timings"]) == {"weights", "unpose"} and set(b.report["timings"]) >= {"sample", "network"}


def test_joints_move_their_share_of_the_way_to_those_read_off_the_weights():
    """Upper arms and legs, knees and toes sit part of the way from the network's joint to the weight boundary's
    centre (READ_OFF_SHARE) where the two agree, the torso at the network's, the forearms, hands and fingers at the
    boundary; a joint read far from the network's goes all the way."""
    from animatable.predict import NETWORK_JOINTS, READ_OFF_SHARE, Predictor, joint_shares
    from animatable.rigging import surface_samples

    character = read_character(SAMPLE)
    points, normals = surface_samples(character, 8192, np.random.default_rng(0))
    mixed = Predictor.load()
    full = Predictor(mixed.model)                                                   # the same network, its own shares
    full.read_off[:] = 1.0
    a, b = (p(points, normals, character.points) for p in (full, mixed))
    assert np.allclose(a.regressed, b.regressed)                                    # the same network reading
    by_name = dict(zip(mixed.skeleton.names, mixed.read_off))
    assert by_name["mixamorig:LeftArm"] == by_name["mixamorig:RightUpLeg"] == READ_OFF_SHARE["Arm"] == 0.5
    assert by_name["mixamorig:LeftHand"] == by_name["mixamorig:RightHandIndex2"] == 1.0
    name = np.array([n.split(":")[-1] for n in mixed.skeleton.names])
    torso = np.isin(name, NETWORK_JOINTS)
    assert np.allclose(b.heads[torso], b.regressed[torso]) and not by_name["mixamorig:Hips"]
    limbs = np.isin(name, ["LeftArm", "RightArm", "LeftLeg", "RightLeg", "LeftForeArm", "RightHand"])
    moved = limbs & (np.linalg.norm(a.heads - a.regressed, axis=1) > 1e-4)          # a clear boundary there
    assert moved.sum() >= 4
    share = joint_shares(mixed.read_off, a.regressed, a.heads, np.ptp(points, axis=0).max())
    expected = a.regressed + share[:, None] * (a.heads - a.regressed)
    assert np.allclose(b.heads[moved], expected[moved], atol=1e-6)
    far = a.regressed + [[0.0, 0.07, 0.0]]                                          # 7 % of a unit size away
    gated = joint_shares(mixed.read_off, a.regressed, far, 1.0)
    assert np.array_equal(gated, np.sign(mixed.read_off))                          # all the way, torso still kept
    assert np.array_equal(joint_shares(mixed.read_off, a.regressed, far, 2.0), mixed.read_off)


def test_spine_joints_lie_on_the_line_from_the_hips_to_the_neck():
    """Spine, Spine1 and Spine2 go to their SPINE_LINE shares of the way from the hips' head to the neck's and every
    other head stays; the rig's bones start there, the spine's tails at the next joint up."""
    from animatable.predict import SPINE_LINE, on_spine_line

    sk = load_skeleton("standard")
    ix = lambda name: sk.index(f"mixamorig:{name}")
    spine = [ix(b) for b in SPINE_LINE]
    heads = sk.heads + np.random.default_rng(0).normal(0, 0.03, sk.heads.shape)  # a spine that wanders off the line
    moved = on_spine_line(heads, sk)
    on_line = lambda h: [h[ix("Hips")] + t * (h[ix("Neck")] - h[ix("Hips")]) for t in SPINE_LINE.values()]
    assert np.allclose(moved[spine], on_line(heads)) and not np.allclose(heads[spine], on_line(heads), atol=1e-3)
    rest = np.setdiff1d(np.arange(sk.n_bones), spine)
    assert np.array_equal(moved[rest], heads[rest])
    assert 0 < SPINE_LINE["Spine"] < SPINE_LINE["Spine1"] < SPINE_LINE["Spine2"] < 1
    rig = animatable.rig(SAMPLE)
    read = rig.posed_heads()                                                # as read, in the input's pose
    assert np.allclose(read[spine], on_line(read), atol=1e-6)
    assert np.allclose(rig.tails[spine], rig.heads[[ix("Spine1"), ix("Spine2"), ix("Neck")]], atol=1e-6)


def test_motion_report_and_api(tmp_path, sample_rig):
    _, report = sample_rig
    assert len(report["bones"]) == 52
    bone = report["bones"][7]
    assert bone["name"] == "mixamorig:LeftArm" and bone["parent"] == "mixamorig:LeftShoulder"
    assert len(bone["head"]) == 3 and 0 <= bone["confidence"] <= 1
    assert {"read", "sample", "network", "stand", "weights", "unpose", "write"} <= set(report["timings"])
    assert isinstance(report["warnings"], list)
    out = tmp_path / "walk.glb"
    assert main(["rig", str(SAMPLE), "-o", str(out), "--motion", "walk"]) == 0
    assert_valid_gltf(out)
    clip = read_character(out).rig.clips[0]
    assert clip.n_frames > 10
    hips = clip.translations[:, 0]
    assert np.ptp(hips[:, 2]) > 0.3                                            # it walks forward


def test_ears_and_tail_skeleton_rigs_with_its_own_weights(tmp_path):
    out = tmp_path / "eared.glb"
    assert main(["rig", str(SAMPLE), "-o", str(out), "--skeleton", "ears-tail", "--motion", "walk"]) == 0
    assert_valid_gltf(out)
    rig = read_character(out).rig
    assert rig.n_joints == 61 and {"LeftEar2", "RightEar2", "Tail5"} <= set(rig.names)
    head, hips = heads_of(rig, "Head", "Hips")
    ear, tail = (rig.heads[rig.names.index(n)] for n in ("LeftEar1", "Tail1"))
    assert ear[1] > hips[1] and ear[0] > 0 and abs(tail[1] - hips[1]) < abs(head[1] - hips[1])  # ears up top, tail low
    src, rest = read_character(SAMPLE).vertices, read_character(out).vertices  # the T-posed sample's legs stay put:
    height = np.ptp(src[:, 1])                                              # its weights' pose head is not used
    legs = src[:, 1] < src[:, 1].min() + 0.3 * height                       # (5.5 % of the height off with it)
    assert np.linalg.norm(rest[legs] - src[legs], axis=1).mean() < 0.005 * height


def test_python_api_takes_arrays():
    src = read_character(SAMPLE)
    mesh = animatable.rig((src.vertices, src.faces))
    assert mesh.weights.shape == (src.n_verts, 52)
    assert np.abs(mesh.posed_points() - src.vertices).max() < 1e-6
    cloud = animatable.rig(src.vertices[::3])
    assert cloud.report["kind"] == "splats" and cloud.weights.shape == (len(src.vertices[::3]), 52)


def test_a_point_cloud_facing_away_is_rigged_with_its_own_left():
    """No normals, no faces: the sample's vertices turned half round read as its mirror image, and are turned back."""
    away = read_character(SAMPLE).vertices[::3] * [-1.0, 1.0, -1.0]
    cloud = animatable.rig(away)
    posed = dict(zip(cloud.rig.names, cloud.posed_heads()))
    assert cloud.report["turned_around"] and not cloud.report["warnings"]
    assert posed["mixamorig:LeftHand"][0] < -0.3 < 0.3 < posed["mixamorig:RightHand"][0]       # its left is -X now


def test_splats_rig_to_ply_and_glb(tmp_path):
    from test_splats import write_splat_ply

    src = read_character(SAMPLE)
    pick = np.random.default_rng(0).choice(src.n_verts, 3000, replace=False)
    ply = write_splat_ply(tmp_path / "s.ply", xyz=src.vertices[pick])
    out = tmp_path / "rigged.ply"
    assert main(["rig", str(ply), "-o", str(out)]) == 0
    back = read_character(out)
    assert back.rig is not None and back.rig.n_joints == 52 and back.n_splats == 3000
    assert main(["rig", str(ply), "-o", str(tmp_path / "points.glb"), "--motion", "idle"]) == 0
    assert_valid_gltf(tmp_path / "points.glb")


def test_upright_rigs_a_character_as_the_file_stands(tmp_path):
    """`rig --upright`: no search for which way is up, even for a character lying on its back."""
    path = lying_sample(tmp_path / "lying.glb")                               # rigged as is, turned 90°
    assert main(["rig", str(path), "-o", str(tmp_path / "as_is.glb"), "--upright", "--report", "-q"]) == 0
    report = json.loads((tmp_path / "as_is.report.json").read_text())
    assert report["turned_deg"] == 0 and not report["turned_sideways"]


def test_up_reads_a_file_by_the_axis_the_user_gives(tmp_path):
    """`rig --up Z`: a Z-up character in a file its reader takes for Y-up (lying on its back, as read) is rigged
    standing, without a search: the report's bones stand along the file's Z, the bind pose along Y."""
    from animatable.io.mesh import axis_to_y_up
    src = read_character(SAMPLE)
    to_file = np.linalg.inv(axis_to_y_up("Z"))[:3, :3]                        # Y-up -> the file's Z-up axes
    path = write_glb(tmp_path / "z_up.glb", replace(src, vertices=src.vertices @ to_file.T, normals=None, rig=None))
    assert main(["rig", str(path), "-o", str(tmp_path / "up.glb"), "--up", "Z", "--report", "-q"]) == 0
    report = json.loads((tmp_path / "up.report.json").read_text())
    bones = {b["name"]: np.array(b["head"]) for b in report["bones"]}
    height = np.ptp(src.vertices[:, 1])
    assert report["turned_deg"] == 0 and report["up_axis"] == "Z"
    assert bones["mixamorig:Head"][2] > bones["mixamorig:LeftFoot"][2] + 0.6 * height  # along the file's up
    rig = read_character(tmp_path / "up.glb").rig
    rest = dict(zip(rig.names, rig.heads))
    assert rest["mixamorig:Head"][1] > rest["mixamorig:LeftFoot"][1] + 0.6 * height   # the bind pose stands on +Y


def test_batch_continues_past_failures(tmp_path, capsys):
    folder = tmp_path / "in"
    folder.mkdir()
    (folder / "a.glb").write_bytes(SAMPLE.read_bytes())
    posed_copy(SAMPLE, folder / "b.glb")
    (folder / "broken.obj").write_text("this is not an obj\n")
    code = main(["rig", str(folder), "-o", str(tmp_path / "out"), "--report", "-q"])
    err = capsys.readouterr()
    assert code == 1 and "broken.obj" in err.err and "rigged 2 of 3" in err.out
    assert (tmp_path / "out" / "a.glb").exists() and (tmp_path / "out" / "b.report.json").exists()


def knows_up(up: np.ndarray, gap: float = 1.0):
    """The shipped fine stage with a stand-in weight entropy: lowest for the samples turned by ``up`` (3, 3), higher
    the further a turn leaves them from it; counts the turn searches (the facing check's quick look at two turns is
    not one)."""
    from animatable.geometry.rotations import rotation_angle
    from animatable.predict import Predictor

    class KnowsUp(Predictor):
        calls = 0

        def entropy(self, points, normals, rotations, n_queries=None, n_latents=None):
            KnowsUp.calls += len(rotations) > 2
            return 1.0 + gap * rotation_angle(rotations @ up.T) / 180

    return KnowsUp(Predictor.load().model)


def test_turn_search_takes_the_surest_quarter_turn_by_a_margin_and_only_when_needed():
    from animatable.orientation import TURN_MARGIN
    from animatable.rigging import RigOptions, character_reading, rig_character
    src = replace(read_character(SAMPLE), normals=None, rig=None)
    lay = axis_angle_to_matrix(np.array([np.pi / 2, 0, 0]))                   # on its back, head towards +Z
    lying = replace(src, vertices=src.vertices @ lay.T)
    rigged = rig_character(lying, knows_up(lay.T))
    assert rigged.report["turned_deg"] == pytest.approx(90) and not rigged.report["warnings"]
    close = knows_up(lay.T, gap=TURN_MARGIN)                                  # the best turn lowers it by half the margin
    assert character_reading(lying, close).angle == 0 and close.calls == 1     # (its rig, lying, would be re-read)
    upright = knows_up(lay.T)
    assert rig_character(src, upright).report["turned_deg"] == 0 and upright.calls == 0  # read as it stands: no search
    told = knows_up(lay.T)                                                    # the user says it stands as it is
    assert rig_character(lying, told, RigOptions(upright=True)).report["turned_deg"] == 0 and told.calls == 0


def test_a_doubted_rig_is_read_again_at_other_frames_and_the_surest_kept(monkeypatch):
    from animatable import rigging
    from animatable.predict import Predictor
    from animatable.rigging import REFRAME, REFRAMES, STAGES, Clock, RigOptions, character_reading, rig_reading, surest_rig
    src = replace(read_character(SAMPLE), normals=None, rig=None)
    lying = replace(src, vertices=src.vertices @ axis_angle_to_matrix(np.array([np.pi / 2, 0, 0])).T)
    options = RigOptions(upright=True)                                        # read lying as if it stood: torn
    predictor = Predictor.load()
    reports = {f: rig_reading(lying, character_reading(lying, p, options), p, options).report
               for f, p in ((f, predictor.at_frame(f)) for f in (predictor.frame, *REFRAMES))}
    # It tears 0.06 of the surface (more than 0.1 while every bone swung onto the template): the doubt is set below.
    assert 0.04 < reports[predictor.frame]["stretched"]
    monkeypatch.setattr(rigging, "STRETCHED", 0.04)
    surest = max(reports, key=lambda f: reports[f]["confidence"])
    told = []
    _, result = surest_rig(lying, predictor, options, Clock(told.append))
    assert told == [*STAGES, REFRAME]                                          # the CLI shows the second look
    assert result.report["confidence"] == reports[surest]["confidence"]
    assert result.report["reframed"] == (None if surest == predictor.frame else surest) and {*STAGES, REFRAME} <= set(result.report["timings"])
    from animatable.cli import stance_note
    assert ("read again at another size" in stance_note(result.report)) == (surest != predictor.frame)  # the CLI says so
    told.clear()
    _, standing = surest_rig(src, predictor, options, Clock(told.append))     # not doubted: read once
    assert told == list(STAGES)
    assert standing.report["stretched"] <= rigging.STRETCHED and standing.report["reframed"] is None
    assert REFRAME not in standing.report["timings"]


def test_a_sure_reading_without_warnings_is_only_turned_about_the_up_axis():
    """The turn search on a reading that stands up already (no stance warning, weights surer than STANDING_ENTROPY)
    tries only the turns about the up axis, however much surer a tipping turn reads; an unsure one tries them all.
    Without a warning a turn must gain QUIET_MARGIN, not only TURN_MARGIN."""
    from animatable.orientation import QUIET_MARGIN, STANDING_ENTROPY, TURN_MARGIN, Reading, stood_up
    from animatable.predict import Predictor
    from animatable.rigging import surface_samples
    src = read_character(SAMPLE)
    side = axis_angle_to_matrix(np.array([0, np.pi / 2, 0]))                  # standing, facing +X: deeper than wide
    sideways = replace(src, vertices=src.vertices @ side.T, normals=None, rig=None)
    tip = axis_angle_to_matrix(np.array([np.pi / 2, 0, 0]))

    def stand_in(as_is: float, about_up: float):
        class Table(Predictor):                                               # identity, the way back, a tip, the rest
            reads = 0

            def __call__(self, *args, **kwargs):
                Table.reads += 1
                return super().__call__(*args)

            def entropy(self, points, normals, rotations, n_queries=None, n_latents=None):
                table = lambda R: (as_is if np.allclose(R, np.eye(3)) else about_up if np.allclose(R, side.T)
                                   else 0.1 if np.allclose(R, tip) else 2.0)
                return np.array([table(R) for R in rotations])
        return Table(Predictor.load().model)

    predictor = stand_in(STANDING_ENTROPY - 0.2, STANDING_ENTROPY - 0.3 - QUIET_MARGIN)
    samples, normals = surface_samples(sideways, predictor.n_points, np.random.default_rng(0))
    reading = Reading(sideways, samples, normals, predictor(samples, normals, sideways.points))
    found = stood_up(reading, predictor)
    assert found is not None and found.sideways and np.allclose(found.turn[:3, :3], side.T)
    close = stand_in(STANDING_ENTROPY - 0.2, STANDING_ENTROPY - 0.2 - (TURN_MARGIN + QUIET_MARGIN) / 2)
    assert stood_up(reading, close) is None and close.reads == 0              # surer, but by less than QUIET_MARGIN
    sure = stand_in(STANDING_ENTROPY - 0.2, 2.0)                              # only the tip reads surer
    assert stood_up(reading, sure) is None and sure.reads == 0                # not even tried
    unsure = stand_in(STANDING_ENTROPY + 0.2, 2.0)
    tipped = stood_up(reading, unsure)                                        # unsure: the tip is tried, read again
    assert unsure.reads == 1 and (tipped is None or np.allclose(tipped.turn[:3, :3], tip))


def test_lying_and_upside_down_characters_are_stood_up_and_open_as_they_lie(tmp_path):
    """The shipped fine stage finds which way up the sample is (or which way round, standing sideways); the rig
    stands up facing +Z with the character's own left, the file opens as the input lies."""
    from animatable.predict import Predictor
    from animatable.rigging import rig_character
    src = read_character(SAMPLE)
    predictor = Predictor.load()
    height = np.ptp(src.vertices[:, 1])
    # on its back (head towards +Z); upside down; standing, facing +X and -X
    for turn, angle in (((np.pi / 2, 0, 0), 90), ((0, 0, np.pi), 180), ((0, np.pi / 2, 0), 90), ((0, -np.pi / 2, 0), 90)):
        R = axis_angle_to_matrix(np.array(turn))
        lying = replace(src, vertices=src.vertices @ R.T, normals=None, rig=None)
        rigged = rig_character(lying, predictor)
        assert rigged.report["turned_deg"] == pytest.approx(angle)
        assert rigged.report["turned_sideways"] == (turn[1] != 0)             # about the up axis: it stood sideways
        assert not any("upright" in w for w in rigged.report["warnings"])
        assert np.abs(rigged.posed_points() - lying.vertices).max() < 1e-5 * height  # opens exactly as the input lies
        rest = dict(zip(rigged.rig.names, rigged.heads))
        head, hips, foot = (rest[f"mixamorig:{n}"] for n in ("Head", "Hips", "LeftFoot"))
        assert head[1] > hips[1] + 0.2 * height and hips[1] > foot[1] + 0.3 * height  # the bind pose stands up
        assert abs(rest["mixamorig:LeftHand"][1] - rest["mixamorig:LeftArm"][1]) < 0.03 * height  # in a T-pose
        posed = dict(zip(rigged.rig.names, rigged.posed_heads()))
        up = R[:, 1]                                                          # the input's up
        assert (posed["mixamorig:Head"] - posed["mixamorig:LeftFoot"]) @ up > 0.6 * height  # posed bones lie like the mesh
        assert (posed["mixamorig:LeftHand"] - posed["mixamorig:RightHand"]) @ R[:, 0] > 0.5 * height  # its own left
    assert_valid_gltf(rigged.save(tmp_path / "sideways.glb"))
    assert rig_character(replace(src, rig=None), predictor).report["turned_deg"] == 0  # an upright input stays
    from animatable.cli import stance_note
    keep = "; --upright keeps it as the file stands"                         # the way out where it was wrong
    assert stance_note(rigged.report) == f"; turned to face forward (90°{keep})"  # what the CLI's last line says
    assert stance_note({"turned_deg": 180.0, "turned_sideways": False}) == f"; stood up (180°{keep})"


def test_a_tilted_character_is_levelled_and_opens_as_it_leans(tmp_path):
    """The shipped networks read a character tilted 20° as if it stood upright; the rig levels it by the weights'
    body axis (`orientation.levelled`): the report says by how much, the bind pose stands up straight, the posed
    bones lean with the mesh and the file opens exactly as the input leans. An upright input is not levelled."""
    from animatable.predict import Predictors
    from animatable.rigging import rig_character
    src = replace(read_character(SAMPLE), normals=None, rig=None)
    predictor = Predictors()("standard")
    height = np.ptp(src.vertices[:, 1])
    upright = rig_character(src, predictor)
    assert upright.report["levelled_deg"] == 0
    axis = np.array([1.0, 0.0, 1.0]) / np.sqrt(2)
    R = axis_angle_to_matrix(axis * np.radians(20))
    rigged = rig_character(replace(src, vertices=src.vertices @ R.T), predictor)
    assert rigged.report["levelled_deg"] == pytest.approx(20, abs=3) and rigged.report["turned_deg"] == 0
    rest = dict(zip(rigged.rig.names, rigged.heads))
    spine = rest["mixamorig:Head"] - rest["mixamorig:Hips"]
    assert np.degrees(np.arccos(spine[1] / np.linalg.norm(spine))) < 6            # the bind pose stands up
    posed = dict(zip(rigged.rig.names, rigged.posed_heads()))
    lean = posed["mixamorig:Head"] - posed["mixamorig:Hips"]
    assert np.degrees(np.arccos(lean @ R[:, 1] / np.linalg.norm(lean))) < 6       # the posed bones lean as the mesh
    assert np.abs(rigged.posed_points() - src.vertices @ R.T).max() < 1e-5 * height
    assert_valid_gltf(rigged.save(tmp_path / "leaning.glb"))
    from animatable.cli import stance_note
    assert stance_note(rigged.report) == f"; levelled ({rigged.report['levelled_deg']:.0f}°)"


def test_a_turn_that_would_stand_a_character_on_its_head_off_flat_soles_is_not_taken():
    """`orientation.flatness`: a flat sole puts most of the lowest points in the thinnest slab, a ball's crown a
    sixth of them (its cap's area grows with its depth). `lifts_floor` refuses a turn over from a flat bottom onto a
    rounded top, not the other way, nor a turn about the up axis or one that lays it down. A bottom narrower than
    FOOTPRINT is no floor."""
    from animatable.orientation import FLAT_SLAB, FLOOR_SLAB, HALF_TURN, flatness, lifts_floor
    rng = np.random.default_rng(0)
    ball = rng.normal(size=(200_000, 3))
    ball /= np.linalg.norm(ball, axis=1, keepdims=True)
    assert flatness(ball) == pytest.approx(FLAT_SLAB / FLOOR_SLAB, abs=0.02)
    sole = np.c_[rng.uniform(-0.3, 0.3, 20_000), np.zeros(20_000), rng.uniform(-0.5, 0.5, 20_000)]  # a flat box foot
    side = np.c_[rng.uniform(-0.3, 0.3, 20_000), rng.uniform(0.0, 0.4, 20_000), np.full(20_000, 0.5)]
    chibi = np.concatenate([sole, side, 0.8 * ball + [0.0, 2.2, 0.0]])       # feet below a huge head
    assert flatness(chibi) > 0.5
    upside_down = axis_angle_to_matrix(np.array([np.pi, 0.0, 0.0]))
    assert lifts_floor(chibi, upside_down)                                    # off its soles onto its crown: refused
    assert not lifts_floor(chibi @ upside_down.T, upside_down)               # on its head: stood up as before
    assert not lifts_floor(chibi, HALF_TURN)                                  # about the up axis: the same floor
    assert not lifts_floor(chibi, axis_angle_to_matrix(np.array([np.pi / 2, 0.0, 0.0])))  # laid down: not judged
    angle = rng.uniform(0, 2 * np.pi, 2_000)
    tip = np.c_[0.01 * np.cos(angle), np.full(2_000, -0.9), 0.01 * np.sin(angle)]   # a rod's flat end under a ball
    rod = tip + np.c_[np.zeros(2_000), rng.uniform(0.0, 0.1, 2_000), np.zeros(2_000)]
    assert flatness(np.concatenate([0.8 * ball, tip, rod])) == 0.0        # flat, but no wider than a fingertip


def test_the_chibi_platformer_in_an_a_pose_is_not_stood_on_its_head():
    """The platformer's huge head reads surer upside down (0.8-0.9 nats against 1.7-1.9) over the A-pose input's
    sample draws 1-3, which the turn search took (45 % of the height); its flat soles keep it standing."""
    from conftest import shared_glob
    from animatable.data.real import standard_body
    from animatable.eval.evaluate import character_rng, eval_inputs
    from animatable.pipeline import load_predictor
    from animatable.rigging import RigOptions, surest_rig

    sk = load_skeleton("standard")
    paths = shared_glob("characters/humanoid/quaternius_platformer_character.glb") or pytest.skip("not in the dev set")
    mesh = read_character(paths[0])
    body, mask = standard_body(mesh, sk)
    a_pose, heads, _ = eval_inputs(replace(mesh, rig=None), body, character_rng(paths[0].stem))[0]["A-pose"]
    _, rigged = surest_rig(a_pose, load_predictor(), RigOptions(seed=1))
    err = np.linalg.norm(rigged.posed_heads()[:sk.n_bones] - heads, axis=1)[mask & ~sk.fingers].mean()
    assert rigged.report["turned_deg"] == 0 and err < 0.06 * np.ptp(body.vertices[:, 1]), err


def test_the_cyberpunk_character_whose_toes_are_level_with_its_ankles_is_not_turned_round():
    """Its toes reach 0.013-0.020 of the height forward turned round with sample draws 3-5, and all three facing cues
    sent its rest input to face away (22.6 % of the height); toes short of TOE_FORWARD say nothing of the facing."""
    from conftest import shared_glob
    from animatable.pipeline import load_predictor
    from animatable.rigging import RigOptions, surest_rig

    paths = shared_glob("characters/humanoid/quaternius_cyberpunk_character.glb") or pytest.skip("not in the dev set")
    _, rigged = surest_rig(replace(read_character(paths[0]), rig=None), load_predictor(), RigOptions(seed=3))
    assert not rigged.report["turned_around"] and rigged.report["turned_deg"] == 0


def test_a_lying_character_tilted_off_a_quarter_turn_is_stood_up_and_levelled():
    """The turn search's quarter turns leave the rest of a tilt, which levelling (`orientation.levelled`) undoes:
    the sample on its back with its head raised 15° stands up by a quarter turn and 15° more."""
    from animatable.predict import Predictors
    from animatable.rigging import rig_character
    src = replace(read_character(SAMPLE), normals=None, rig=None)
    lie = axis_angle_to_matrix(np.array([np.pi / 2, 0, 0]))                   # on its back, head towards +Z
    R = axis_angle_to_matrix(np.array([np.radians(15), 0.0, 0.0])) @ lie       # and its head 15° off the floor
    height = np.ptp(src.vertices[:, 1])
    rigged = rig_character(replace(src, vertices=src.vertices @ R.T), Predictors()("standard"))
    assert rigged.report["turned_deg"] == pytest.approx(90) and not rigged.report["warnings"]
    assert rigged.report["levelled_deg"] == pytest.approx(15, abs=3)
    assert np.abs(rigged.posed_points() - src.vertices @ R.T).max() < 1e-5 * height  # opens as the input lies


def test_a_turned_reading_that_fails_its_checks_is_levelled_and_checked_again(monkeypatch):
    """`stood_up` keeps a quarter turn whose own reading fails its checks if that reading levelled passes them."""
    from animatable import orientation
    from animatable.orientation import Reading, stood_up
    from animatable.rigging import surface_samples
    src = replace(read_character(SAMPLE), normals=None, rig=None)
    lay = axis_angle_to_matrix(np.array([np.pi / 2, 0, 0]))
    lying = replace(src, vertices=src.vertices @ lay.T)
    level = {}                                                              # characters `levelled` made: they pass

    def levelled(reading, predictor, warned=False):
        assert warned                                                       # a turned reading warns: level it anyway
        out = replace(reading, character=replace(reading.character), level=12.0)
        level[id(out.character)] = out
        return out

    monkeypatch.setattr(orientation, "levelled", levelled)
    monkeypatch.setattr(orientation, "stance_warnings",
                        lambda character, *a: ([] if id(character) in level else ["warned"], 0.9, True))
    monkeypatch.setattr(orientation, "weakest_region", lambda *a: 1.0)
    monkeypatch.setattr(orientation, "legs_apart", lambda *a: True)
    predictor = knows_up(lay.T)
    samples, normals = surface_samples(lying, predictor.n_points, np.random.default_rng(0))
    found = stood_up(Reading(lying, samples, normals, predictor(samples, normals, lying.points)), predictor)
    assert found is not None and found.level == 12.0 and found.angle == pytest.approx(90)
    assert np.allclose(found.turn[:3, :3], lay.T, atol=1e-6)                # the quarter turn that stands it up
    monkeypatch.setattr(orientation, "levelled", lambda reading, predictor, warned=False: None)
    assert stood_up(Reading(lying, samples, normals, predictor(samples, normals, lying.points)), predictor) is None


def test_levelling_is_taken_only_where_the_weights_read_surer_levelled(monkeypatch):
    """`levelled` reads a leaning character again only where its weights' entropy is lower levelled than as it
    stands; a character whose body axis leans less than LEVEL_FROM is not even looked at, nor one whose reading
    raises a stance warning unless the caller checks it itself (``warned``)."""
    from animatable import orientation
    from animatable.orientation import LEVEL_FROM, Reading, body_axis, levelled
    from animatable.predict import Predictor, decoded_rows
    from animatable.rigging import surface_samples
    src = replace(read_character(SAMPLE), normals=None, rig=None)

    def stand_in(surer_levelled: bool):
        class Table(Predictor):
            reads = looks = 0

            def __call__(self, *args, **kwargs):
                Table.reads += 1
                return super().__call__(*args, **kwargs)

            def entropy(self, points, normals, rotations, n_queries=None, n_latents=None):
                Table.looks += 1
                return np.array([0.6, 0.5 if surer_levelled else 0.7])
        return Table(Predictor.load().model)

    def reading_of(character, predictor):
        samples, normals = surface_samples(character, predictor.n_points, np.random.default_rng(0))
        return Reading(character, samples, normals, predictor(samples, normals, character.points))

    R = axis_angle_to_matrix(np.array([np.radians(2 * LEVEL_FROM), 0.0, 0.0]))
    tilted = replace(src, vertices=src.vertices @ R.T)
    for surer in (True, False):
        predictor = stand_in(surer)
        reading = reading_of(tilted, predictor)
        rows = decoded_rows(len(reading.pred.weights))
        lean = np.degrees(np.arccos(body_axis(tilted.points[rows], reading.pred.weights[rows], predictor.skeleton)[1]))
        assert lean > LEVEL_FROM                                              # the weights follow the tilt
        done = levelled(reading, predictor)
        assert predictor.looks == 1 and predictor.reads == 1 + surer          # read again only where surer
        assert (done is not None) == surer and (not surer or done.level == pytest.approx(lean))
    calm = stand_in(True)
    assert levelled(reading_of(src, calm), calm) is None and calm.looks == 0  # upright: not looked at
    monkeypatch.setattr(orientation, "stance_warnings", lambda *a: (["not a biped"], 0.1, False))
    warned = stand_in(True)
    reading = reading_of(tilted, warned)
    assert levelled(reading, warned) is None and warned.looks == 0           # a warned reading is left alone ...
    assert levelled(reading, warned, warned=True) is not None and warned.looks == 1  # ... unless the caller checks


def test_body_axis_runs_from_the_legs_weighted_points_to_the_heads():
    from animatable.orientation import FEET_END, HEAD_END, body_axis
    skeleton = load_skeleton("standard")
    points = np.array([[0.0, 0, 0], [0.2, 0, 0], [0.1, 1, 0.3], [5.0, 5, 5]])
    W = np.zeros((4, skeleton.n_bones))
    W[0, skeleton.index(f"mixamorig:{FEET_END[0]}")] = W[1, skeleton.index(f"mixamorig:{FEET_END[-1]}")] = 1.0
    W[2, skeleton.index(f"mixamorig:{HEAD_END[0]}")] = 1.0
    W[3, skeleton.index("mixamorig:LeftHand")] = 1.0                          # the arms say nothing
    np.testing.assert_allclose(body_axis(points, W, skeleton), np.array([0.0, 1, 0.3]) / np.hypot(1, 0.3))


def test_the_orientation_network_stands_the_character_and_the_rigging_network_rigs_it():
    """`animatable rig` settles which way up and round with the shipped orientation network (its readings are what
    the turn search's thresholds were chosen on), only where orientation is in question, and the rigging network
    reads the character again where it was turned; an upright character is read once, by the rigging network."""
    from animatable.model.network import load_rigger
    from animatable.predict import ORIENTERS, WEIGHTS, Predictor, Predictors
    from animatable.rigging import rig_character

    shipped = Predictors()("standard")
    one = Predictor.load(WEIGHTS, orienter=WEIGHTS)                         # the same file: one network
    assert shipped.orienter is not shipped and one.orienter is one
    calls = []

    class Logged(Predictor):
        def __call__(self, points, *args, **kwargs):
            calls.append((self.name, points.copy()))
            return super().__call__(points, *args, **kwargs)

    orienter = Logged(load_rigger(ORIENTERS["standard"], shipped.skeleton))
    rigger = Logged(load_rigger(WEIGHTS, shipped.skeleton), orienter)
    orienter.name, rigger.name = "orienter", "rigger"
    src = read_character(SAMPLE)
    R = axis_angle_to_matrix(np.array([np.pi / 2, 0, 0]))                   # on its back
    result = rig_character(replace(src, vertices=src.vertices @ R.T, normals=None, rig=None), rigger)
    assert result.report["turned_deg"] == pytest.approx(90)                 # stood up ...
    names = [n for n, _ in calls]
    assert names[0] == names[-1] == "rigger" and set(names[1:-1]) == {"orienter"} and len(names) >= 3
    up = calls[-1][1]                                                       # ... by the orienter; the rigger read it standing
    assert np.ptp(up[:, 1]) > 2 * np.ptp(up[:, 2])
    calls.clear()
    upright = rig_character(replace(src, rig=None), rigger)
    assert [n for n, _ in calls] == ["rigger"] and upright.report["turned_deg"] == 0  # nothing in question


def test_the_orientation_networks_doubt_puts_a_calm_reading_in_question():
    """The rigging network can read a character calmly (no stance warning, a sure body) that the orientation network
    would not stand as it is (the fine_cpu_s14 candidate read the dev set's upside-down robot so): the orientation network's
    quick look at or above QUICK_UNSURE puts it in question, one below leaves it as it is."""
    from animatable import orientation
    from animatable.predict import Predictor, Predictors
    from animatable.rigging import surface_samples

    class Quick(Predictor):                                                   # the quick look's entropy, set
        def entropy(self, points, normals, rotations, n_queries=None, n_latents=None):
            return np.array([self.as_is, self.as_is + 0.5])[:len(rotations)]  # turned round: less sure

    shipped = Predictors()("standard")
    src = replace(read_character(SAMPLE), rig=None)
    samples, normals = surface_samples(src, shipped.n_points, np.random.default_rng(0))
    reading = orientation.Reading(src, samples, normals, shipped(samples, normals, src.points))
    for as_is, doubted in ((orientation.QUICK_UNSURE - 0.2, False), (orientation.QUICK_UNSURE + 0.2, True)):
        orienter = Quick(shipped.orienter.model)
        orienter.as_is = as_is
        assert orientation.in_question(reading, Predictor(shipped.model, orienter)) is doubted


def test_the_orientation_network_takes_its_quick_look_once_for_the_gate_and_the_facing_check():
    """`in_question` and the facing check it lets through read the same samples with the same network: the quick look
    (a network pass) is taken once, and the facing check still reads the character turned round."""
    from animatable import orientation
    from animatable.predict import Predictor, Predictors
    from animatable.rigging import surface_samples

    class Counted(Predictor):                                                 # a quick look surer turned round
        looks = reads = 0

        def entropy(self, points, normals, rotations, n_queries=None, n_latents=None):
            Counted.looks += 1
            return np.array([0.8, 0.7])

        def __call__(self, *args, **kwargs):
            Counted.reads += 1
            return super().__call__(*args, **kwargs)

    shipped = Predictors()("standard")
    src = replace(read_character(SAMPLE), rig=None)
    samples, normals = surface_samples(src, shipped.n_points, np.random.default_rng(0))
    reading = orientation.Reading(src, samples, normals, shipped(samples, normals, src.points))
    orientation.settled(reading, Predictor(shipped.model, Counted(shipped.orienter.model)), search=False)
    assert Counted.reads >= 2                               # its own reading, then the look at it turned round
    assert Counted.looks == 1


def test_a_lying_character_no_turn_reads_better_is_flagged():
    from animatable.predict import Predictor
    from animatable.rigging import rig_character
    src = read_character(SAMPLE)
    lying = src.vertices @ axis_angle_to_matrix(np.array([np.pi / 2, 0, 0])).T

    class Unsure(Predictor):                                                  # no turn reads any better
        def entropy(self, points, normals, rotations, n_queries=None, n_latents=None):
            return np.full(len(rotations), 2.0)

    rigged = rig_character(replace(src, vertices=lying, normals=None), Unsure(Predictor.load().model))
    assert any("not upright" in w for w in rigged.report["warnings"]) and rigged.report["turned_deg"] == 0


def test_warnings_for_two_figures(tmp_path):
    src = read_character(SAMPLE)
    two = np.concatenate([src.vertices, src.vertices + [3.0, 0, 0]])
    rigged = animatable.rig((two, np.concatenate([src.faces, src.faces + src.n_verts])))
    assert any("2 separate figures" in w for w in rigged.report["warnings"])
    alone = animatable.rig(SAMPLE)
    assert not any("figures" in w or "upright" in w for w in alone.report["warnings"])


def test_bad_rig_inputs(tmp_path):
    assert main(["rig", str(SAMPLE), "-o", str(SAMPLE)]) == 2                   # never overwrite the input
    assert main(["rig", str(SAMPLE), "-o", str(tmp_path / "x.glb"), "--skeleton", str(tmp_path / "none.json")]) == 2
    assert main(["rig", str(tmp_path / "nope.glb"), "-o", str(tmp_path / "x.glb")]) == 2
    assert main(["rig", str(tmp_path / "*.glb"), "-o", str(tmp_path / "out")]) == 2  # a glob matching nothing
    with pytest.raises(animatable.io.InputError):
        animatable.rig(np.zeros((5, 2)))


def test_unposed_points_skin_back_exactly():
    rng = np.random.default_rng(0)
    K, V = 6, 500
    M = transforms.compose(axis_angle_to_matrix(rng.normal(size=(K, 3)) * 0.5), rng.normal(size=(K, 3)))
    W = rng.random((V, K)) ** 4
    W /= W.sum(1, keepdims=True)
    points = rng.normal(size=(V, 3))
    rest, _ = unposed_points(points, W, M)
    back = np.einsum("vk,kij->vij", W, transforms.rigid_inverse(M))
    assert np.abs(transforms.apply(back, rest[:, None])[:, 0] - points).max() < 1e-9


def test_a_point_follows_the_heavier_of_bones_that_unpose_it_far_apart():
    # bone 0 stays, bone 1 turns 90 degrees about the origin, bone 2 moves a point 3 units (a hand on the head)
    M = transforms.compose(np.stack([np.eye(3), axis_angle_to_matrix(np.array([0, 0, np.pi / 2])), np.eye(3)]),
                           np.array([[0, 0, 0], [0, 0, 0], [3.0, 0, 0]]))
    points = np.array([[0.1, 0, 0], [0.1, 0, 0], [0.1, 0, 0], [2.0, 0, 0]])
    W = np.array([[0.5, 0.5, 0], [0.6, 0, 0.4], [0.3, 0, 0.7], [0.5, 0.5, 0]], np.float32)
    got = agreeing_weights(points, W, M, tolerance=0.5, influences=2)
    assert np.allclose(got[0], W[0])                      # 0.14 apart: a bend at a joint keeps its blend
    assert np.allclose(got[1], [1, 0, 0]) and np.allclose(got[2], [0, 0, 1])  # 3 apart: the heavier bone alone
    assert np.allclose(got[3], [1, 0, 0]) or np.allclose(got[3], [0, 1, 0])   # 2.8 apart at a tie: one of them
    rest, _ = unposed_points(points, got, M)
    assert np.allclose(rest[1], points[1]) and np.allclose(rest[2], points[2] + [3, 0, 0])


def test_tidy_bones_undo_a_lowered_arm_and_keep_a_stance_and_the_networks_turns():
    s = load_skeleton("standard")
    arm = s.index("mixamorig:LeftArm")
    down = axis_angle_to_matrix(np.array([0, 0, -0.8]))
    heads = s.heads.copy()
    below = [k for k in range(s.n_bones) if arm in (k, *ancestors(s, k))]   # the arm and everything under it
    heads[below] = (heads[below] - s.heads[arm]) @ down.T + s.heads[arm]
    leg = s.index("mixamorig:LeftLeg")                                      # a knee a little out: 5 degrees
    heads[leg:leg + 3] = (heads[leg:leg + 3] - s.heads[leg - 1]) @ axis_angle_to_matrix(np.array([0, 0, 0.09])).T + s.heads[leg - 1]
    eye = np.tile(np.eye(3), (s.n_bones, 1, 1))
    swung = np.array([n.split(":")[1] in ("LeftArm", "LeftForeArm", "LeftHand") for n in s.names])
    tails, R = tidy_bones(heads, eye, s.parents, s.connected, s.heads, s.tails, swung)
    fore, hand = arm + 1, arm + 2
    assert np.allclose(R[arm] @ (heads[fore] - heads[arm]), s.heads[fore] - s.heads[arm], atol=1e-9)  # lowering undone
    assert np.allclose(R[leg - 1], np.eye(3)) and np.allclose(R[s.index("mixamorig:Spine")], np.eye(3))  # stance kept
    rest_heads, _ = rest_bones(heads, tails, R, s.parents)
    assert np.allclose(rest_heads[[arm, fore, hand]], s.heads[[arm, fore, hand]], atol=1e-9)
    fingers = [k for k in below if k not in (arm, fore, hand)]              # they turn with the hand's swing
    assert len(fingers) == 15 and np.allclose(R[fingers], R[hand])
    assert np.abs(rest_heads[fingers] - s.heads[fingers]).max() < 0.003   # back up to the T-pose with the hand (they
                                                                            # stayed bent down 0.8 rad: 0.02 off)
    assert np.allclose(rest_heads[leg], heads[leg])
    turns = eye.copy()                                                      # the network's: a neck turned 40 degrees
    neck, head = s.index("mixamorig:Neck"), s.index("mixamorig:Head")      # about its own axis, an arm twisted 30
    turns[neck] = axis_angle_to_matrix(np.array([0, 0.7, 0]))
    turns[arm] = axis_angle_to_matrix(0.5 * (s.heads[fore] - s.heads[arm]) / np.linalg.norm(s.heads[fore] - s.heads[arm]))
    _, R = tidy_bones(s.heads, turns, s.parents, s.connected, s.heads, s.tails, swung)
    assert np.allclose(R[neck], turns[neck]) and np.allclose(R[head], turns[neck])  # kept; the leaf follows it
    assert np.allclose(R[arm], turns[arm])                                  # along the T-pose already: no swing
    raised = s.heads.copy()                                                 # a thigh raised 45 degrees off the
    up = s.index("mixamorig:RightUpLeg")                                    # template, a knee out 5
    below = [k for k in range(s.n_bones) if up in (k, *ancestors(s, k))]
    raised[below] = (raised[below] - s.heads[up]) @ axis_angle_to_matrix(np.array([0.8, 0, 0])).T + s.heads[up]
    raised[leg:leg + 3] = heads[leg:leg + 3]
    kept = tidy_bones(raised, eye, s.parents, s.connected, s.heads, s.tails, swung)[1]
    _, R = tidy_bones(raised, eye, s.parents, s.connected, s.heads, s.tails, swung, tolerance=(10.0, 30.0))
    assert np.allclose(kept[up], np.eye(3)) and not np.allclose(R[up], np.eye(3))  # only a tolerance swings it
    assert np.allclose(R[up] @ (raised[up + 1] - raised[up]), s.heads[up + 1] - s.heads[up], atol=1e-9)
    assert np.allclose(R[leg - 1], np.eye(3))                               # 5 degrees: kept either way


def test_the_turn_of_trunk_and_head_the_network_still_sees_in_the_t_pose_is_undone_too(monkeypatch):
    from animatable import rigging
    from animatable.predict import Predictor
    from animatable.rigging import RigOptions, character_reading, rig_reading
    src = replace(read_character(SAMPLE), normals=None, rig=None)
    predictor = Predictor.load()
    reading = character_reading(src, predictor, RigOptions(upright=True))
    s, seen, degrees = predictor.skeleton, [], [10.0]

    def quick_turns(points, normals):                                       # it sees every bone turned about Y
        seen.append(points)
        return np.tile(axis_angle_to_matrix(np.array([0.0, np.radians(degrees[0]), 0.0])), (s.n_bones, 1, 1))

    monkeypatch.setattr(predictor, "quick_turns", quick_turns)
    trunk = [k for k, n in enumerate(s.bare_names) if n in rigging.UNDONE_BONES]
    assert rotation_angle(reading.pred.to_rest[trunk]).max() < 10           # the sample stands nearly at rest
    monkeypatch.setattr(rigging, "UNDO_FROM", 10.0)                         # where that is not posed enough
    once = rig_reading(src, reading, predictor)
    assert seen == [] and rigging.UNDO_ROUNDS == 2                          # it is not read again
    monkeypatch.setattr(rigging, "UNDO_FROM", 0.0)                          # where it is
    twice = rig_reading(src, reading, predictor)
    assert len(seen) == 2 and seen[0].shape == (predictor.n_points, 3)
    assert not np.allclose(seen[0], seen[1])                                # the T-pose, turned in between
    w = twice.weights
    only = w[:, trunk].sum(1) > 0.999                                       # vertices the trunk and head alone move
    hips, height = once.heads[0], np.ptp(src.vertices[:, 1])
    turn = axis_angle_to_matrix(np.array([0.0, np.radians(20.0), 0.0]))    # both rounds' turns undone
    expected = (once.character.vertices[only] - hips) @ turn.T + hips
    assert only.sum() > 1000 and np.abs(twice.character.vertices[only] - expected).max() < 1e-3 * height
    leg = [k for k, n in enumerate(s.bare_names) if n.startswith("Left") and ("Leg" in n or "Toe" in n or "Foot" in n)]
    legs = w[:, leg].sum(1) > 0.999                                         # the legs keep their own turns: moved
    moved = twice.character.vertices[legs] - once.character.vertices[legs]  # with the hips, not turned
    assert legs.sum() > 1000 and np.abs(moved - moved.mean(0)).max() < 1e-3 * height < np.abs(moved.mean(0)).max()
    for degrees[0] in (20.0, 0.5):                                          # beyond UNDO_LIMIT, or under UNDO_DONE:
        seen.clear()                                                        # not undone, and not read a second time
        assert np.allclose(rig_reading(src, reading, predictor).character.vertices, once.character.vertices)
        assert len(seen) == 1
    seen.clear()
    rig_reading(src, reading, predictor, RigOptions(keep_pose=True))        # bound as it stands: nothing undone
    monkeypatch.setattr(predictor, "undoes_pose", False)                    # a pose head not trusted: not asked
    rig_reading(src, reading, predictor)
    assert seen == []


def ancestors(s, k):
    out = []
    while s.parents[k] >= 0:
        k = s.parents[k]
        out.append(k)
    return out


def test_dev_character_rigs_and_validates(tmp_path):
    src = shared_file("characters", "humanoid", "m2m_human_male.glb")
    out = tmp_path / "male.glb"
    assert main(["rig", str(src), "-o", str(out), "--motion", "dance"]) == 0
    assert_valid_gltf(out)
    a, b = read_character(src), read_character(out)
    assert b.n_verts == a.n_verts and len(b.materials) == len(a.materials)


def test_the_surest_turn_about_the_up_axis_is_read_where_the_surest_fails_and_has_a_lower_floor(monkeypatch):
    """The surest turn is read again and, where its reading fails, the surest turn about the up axis (up to
    TURN_TRIES in all; never a second tipping turn: those stood the dev set's horse and shark up): a lying reading
    (it warns) gives way to it. A turn about the up axis cannot stand a quadruped on its hind legs, so its reading
    need only be as sure as the input's or BODY_UNSURE, whichever is lower: doubtful bones once turned are taken
    where they were more doubtful as the character stood, not where they were surer."""
    import animatable.orientation as orientation
    from animatable.orientation import TURN_TRIES, Reading, stood_up
    from animatable.predict import Predictor
    from animatable.rigging import surface_samples
    src = read_character(SAMPLE)
    side = axis_angle_to_matrix(np.array([0, np.pi / 2, 0]))
    sideways = replace(src, vertices=src.vertices @ side.T, normals=None, rig=None)
    tip, tip2 = axis_angle_to_matrix(np.array([np.pi / 2, 0, 0])), axis_angle_to_matrix(np.array([0, 0, np.pi / 2]))

    class Table(Predictor):                                                   # unsure as is; two tips, then the side
        reads = 0

        def __call__(self, *args, **kwargs):
            Table.reads += 1
            return super().__call__(*args)

        def entropy(self, points, normals, rotations, n_queries=None, n_latents=None):
            return np.array([1.5 if np.allclose(R, np.eye(3)) else 0.1 if np.allclose(R, tip) else 0.2
                             if np.allclose(R, tip2) else 0.3 if np.allclose(R, side.T) else 2.0 for R in rotations])

    predictor = Table(Predictor.load().model)
    samples, normals = surface_samples(sideways, predictor.n_points, np.random.default_rng(0))
    reading = Reading(sideways, samples, normals, predictor(samples, normals, sideways.points))
    real = orientation.stance_warnings

    def turned_with(after: float):
        """stood_up where the input's bones read at confidence 0.2, the tip's warn, the side turn's at ``after``."""
        seen = []

        def stance(character, *args):
            warnings, _, biped = real(character, *args)
            seen.append(character)
            return (["lying"], 0.5, biped) if len(seen) == 2 else ([], 0.2 if len(seen) == 1 else after, biped)

        monkeypatch.setattr(orientation, "stance_warnings", stance)
        Table.reads = 0
        found = stood_up(reading, predictor)
        assert TURN_TRIES >= 2 and Table.reads == 2 and len(seen) == 3      # the tip, then the side turn; not tip2
        return found

    found = turned_with(0.3)                                                  # under BODY_UNSURE, surer than as is
    assert found is not None and found.sideways and np.allclose(found.turn[:3, :3], side.T)
    assert turned_with(0.15) is None                                          # less sure than as it stood


def test_a_tipping_turn_is_kept_only_where_every_limb_reads_surely(monkeypatch):
    """A turn that tips the character must read each body region at REGION_UNSURE or surer, not only the whole body
    at BODY_UNSURE: the dev set's spider, stood on its side by the seventh weights, read its body at 0.41 from sure
    arms and spine and legs at 0.17-0.24."""
    import animatable.orientation as orientation
    from animatable.confidence import REGION_UNSURE
    from animatable.orientation import Reading, stood_up
    from animatable.predict import Predictor
    from animatable.rigging import surface_samples
    src = read_character(SAMPLE)
    tip = axis_angle_to_matrix(np.array([np.pi / 2, 0, 0]))
    lying = replace(src, vertices=src.vertices @ tip, normals=None, rig=None)      # tip stands it up again

    class Table(Predictor):                                                   # only the tip reads surer
        def entropy(self, points, normals, rotations, n_queries=None, n_latents=None):
            return np.array([1.5 if np.allclose(R, np.eye(3)) else 0.1 if np.allclose(R, tip) else 2.0 for R in rotations])

    predictor = Table(Predictor.load().model)
    samples, normals = surface_samples(lying, predictor.n_points, np.random.default_rng(0))
    reading = Reading(lying, samples, normals, predictor(samples, normals, lying.points))
    real = orientation.stance_warnings
    calls = []

    def stance(character, *args):                                             # lying as is; the tip reads at 0.5
        calls.append(character)
        return (["lying"], 0.2, True) if len(calls) == 1 else ([], 0.5, real(character, *args)[2])

    monkeypatch.setattr(orientation, "stance_warnings", stance)
    for weakest, kept in ((REGION_UNSURE + 0.01, True), (REGION_UNSURE - 0.01, False)):
        monkeypatch.setattr(orientation, "weakest_region", lambda *args: weakest)
        calls.clear()
        found = stood_up(reading, predictor)
        assert (found is not None) == kept and len(calls) == 2                # as is, then the tip read again
        assert not kept or np.allclose(found.turn[:3, :3], tip)


def test_legs_apart_needs_the_knees_or_feet_half_as_far_apart_as_the_hips():
    from animatable.confidence import LEGS_APART, legs_apart
    from animatable.skeleton import load_skeleton

    skeleton = load_skeleton("standard")
    heads = np.zeros((skeleton.n_bones, 3))
    at = lambda bone, x: heads.__setitem__(skeleton.index(f"mixamorig:{bone}"), [x, 0, 0])
    for side, sign in (("Left", 1), ("Right", -1)):
        at(f"{side}UpLeg", 0.1 * sign)
    assert not legs_apart(heads, skeleton)                                  # knees and feet together: one leg
    at("LeftFoot", 0.2 * LEGS_APART + 0.001)
    assert legs_apart(heads, skeleton)                                      # one foot out: feet half the hips apart
    at("LeftFoot", 0.0), at("LeftLeg", 0.06), at("RightLeg", -0.06)
    assert legs_apart(heads, skeleton)                                      # knees apart, feet together


def test_dev_humanoids_at_rest_are_rigged_as_they_stand():
    """Every dev-set humanoid as it comes (at rest, Y up, facing +Z) is rigged without a turn, its own left hand
    named left: the turn search and the facing check read the network's weights, which each fine-tune moves (the
    sixth weights turned the frog and mirrored the cyberpunk character, MODEL_CARD.md)."""
    from conftest import shared_glob

    for path in shared_glob("characters/humanoid/*.glb"):
        rigged = animatable.rig(replace(read_character(path), rig=None))
        posed = dict(zip(rigged.rig.names, rigged.posed_heads()))
        assert rigged.report["turned_deg"] == 0 and not rigged.report["turned_around"], path.name
        assert posed["mixamorig:LeftHand"][0] > posed["mixamorig:RightHand"][0], path.name


def test_animals_are_told_apart_from_humanoids():
    from conftest import shared_glob

    others, humans = shared_glob("characters/other/*.glb"), shared_glob("characters/humanoid/*.glb")
    biped = lambda path: not any("not look like a humanoid" in w for w in animatable.rig(path).report["warnings"])
    assert not any(biped(p) for p in others)
    assert all(biped(p) for p in humans)


def test_units_and_floaters_do_not_change_the_rig():
    src = read_character(SAMPLE)
    base = animatable.rig(src.vertices[::2])
    height = np.ptp(src.vertices[:, 1])
    for scale in (0.01, 100.0):                                                # centimetres or kilometres: same rig
        scaled = animatable.rig(src.vertices[::2] * scale)
        assert np.abs(scaled.posed_heads() / scale - base.posed_heads()).max() < 0.01 * height
    rng = np.random.default_rng(1)
    junk = rng.uniform(-6, 6, size=(300, 3)) + [0, 1, 0]                       # floaters all around, 5 % of points
    noisy = animatable.rig(np.concatenate([src.vertices[::2], junk]))
    err = np.linalg.norm(noisy.posed_heads() - base.posed_heads(), axis=1).mean()
    assert err < 0.03 * height


def test_one_stray_vertex_does_not_lift_the_rest_character():
    from animatable.io.mesh import Frame, Mesh
    from animatable.rigging import _rest_rig
    from animatable.skeleton import load_skeleton

    s = load_skeleton("standard")
    rng = np.random.default_rng(0)
    body = rng.uniform([-0.2, 0.0, -0.1], [0.2, 1.0, 0.1], size=(2000, 3))  # stands on y = 0, bound to the hips
    arm = s.index("mixamorig:LeftForeArm")
    stray = s.heads[arm] + [0.0, 1.6, 0.0]                                   # above the elbow, bound to the forearm
    points = np.concatenate([body, stray[None]])
    weights = np.zeros((len(points), s.n_bones), np.float32)
    weights[:-1, 0], weights[-1, arm] = 1.0, 1.0
    R = np.tile(np.eye(3), (s.n_bones, 1, 1))
    R[arm] = np.diag([1.0, -1.0, -1.0])                                      # a wild half turn flings it 3.2 m down
    mesh = Mesh.one_part(points, np.zeros((0, 3), np.int64), Frame("x", "glb"), "pts")
    _, rest = _rest_rig(mesh, s, s.heads, s.tails, R, weights, np.eye(4), influences=4)
    assert rest.vertices[-1, 1] < body[:, 1].min() - 0.1                     # the stray fell below the floor
    assert abs(rest.vertices[:-1, 1].min() - body[:, 1].min()) < 0.005       # the body stays on its floor (was 0.2 m off)


def facing_away_copy(tmp_path) -> tuple[Path, np.ndarray]:
    """A plain GLB of the sample turned half round the up axis (facing -Z), and its vertices."""
    src = replace(read_character(SAMPLE), normals=None, rig=None)
    away = replace(src, vertices=src.vertices * [-1.0, 1.0, -1.0])
    return write_glb(tmp_path / "away.glb", away, None), away.vertices


def assert_rigged_facing_minus_z(rigged, vertices, tmp_path):
    """The character's own left hand gets LeftHand (-X when it faces -Z), its toes point -Z, the file opens
    exactly as it stands and validates."""
    posed = dict(zip(rigged.rig.names, rigged.posed_heads()))
    height = np.ptp(vertices[:, 1])
    assert posed["mixamorig:LeftHand"][0] < -0.2 * height < 0.2 * height < posed["mixamorig:RightHand"][0]
    assert posed["mixamorig:LeftToeBase"][2] < posed["mixamorig:LeftFoot"][2]
    assert np.abs(rigged.posed_points() - vertices).max() < 1e-5 * height
    assert rigged.report["turned_deg"] == 0
    assert_valid_gltf(rigged.save(tmp_path / "rigged.glb"))


def test_vrm0_avatar_facing_minus_z_is_rigged_with_its_own_left_and_opens_as_it_faces(tmp_path):
    """VRM 0.x avatars face -Z by their spec: the rig is made facing +Z and turned back."""
    import pygltflib

    plain, vertices = facing_away_copy(tmp_path)
    doc = pygltflib.GLTF2.load(plain)
    doc.extensionsUsed = ["VRM"]
    doc.extensions = {"VRM": {"specVersion": "0.0", "humanoid": {"humanBones": []}}}
    doc.save_binary(str(tmp_path / "avatar.vrm"))
    avatar = read_character(tmp_path / "avatar.vrm")
    assert avatar.frame.facing == "-Z"
    rigged = animatable.rig(avatar)
    assert rigged.report["facing"] == "-Z" and not rigged.report["turned_around"]  # the spec said it: no search
    assert_rigged_facing_minus_z(rigged, vertices, tmp_path)


def test_a_plain_file_facing_away_is_turned_round_by_its_toes(tmp_path, sample_rig, capsys):
    """A file that says nothing of its facing, facing -Z: the toes' weights reach backwards, so the character is read
    again turned round and rigged with its own left (as it stands, left and right came out swapped)."""
    _, report = sample_rig
    assert report["turned_around"] is False                                  # the sample as it comes faces +Z
    path, vertices = facing_away_copy(tmp_path)
    rigged = animatable.rig(path)
    assert rigged.report["facing"] == "+Z" and rigged.report["turned_around"]
    assert report["facing_odds"] > 0 and rigged.report["facing_odds"] > 0   # the classifier agrees with both rigs
    assert_rigged_facing_minus_z(rigged, vertices, tmp_path)
    assert main(["rig", str(path), "-o", str(tmp_path / "cli.glb")]) == 0
    assert "; turned round (it faced away))" in capsys.readouterr().out      # the CLI says what it did


def test_weights_beyond_the_decode_budget_blend_from_decoded_vertices(monkeypatch):
    import animatable.predict as predict
    from animatable.geometry.sampling import spread_subset
    from animatable.rigging import surface_samples

    mesh = read_character(SAMPLE)
    predictor = predict.Predictor.load()
    samples, normals = surface_samples(mesh, predictor.n_points, np.random.default_rng(0))
    monkeypatch.setattr(predict, "DECODED_QUERIES", len(mesh.vertices))
    full = predictor(samples, normals, mesh.vertices)
    monkeypatch.setattr(predict, "DECODED_QUERIES", 2048)
    part = predictor(samples, normals, mesh.vertices)
    decoded = spread_subset(len(mesh.vertices), 2048)
    assert len(mesh.vertices) > 2 * 2048
    height = np.ptp(mesh.vertices[:, 1])
    # joints read off 2,048 decoded vertices instead of all 13,380 (measured: 1.3 % of the height at most)
    assert np.abs(part.heads - full.heads).max() < 0.02 * height
    error = 0.5 * np.abs(part.weights - full.weights).sum(1)
    assert error[decoded].mean() < 0.03                                     # measured 0.016: the network's own
    # measured 0.054 and 0.42 (1 in 6.5 decoded) with the fourth weights, 0.059 and 0.54 with the fifth
    assert error.mean() < 0.08 and np.quantile(error, 0.99) < 0.6
    part = part.weights
    assert np.allclose(part.sum(1), 1, atol=1e-5)


def test_stretched_share_counts_edge_length_stretched_beyond_the_factor():
    from animatable.geometry.unposing import stretched_share

    before = np.array([[0.0, 0, 0], [1, 0, 0], [1, 3, 0]])                  # edges of length 1 and 3
    edges = np.array([[0, 1], [1, 2]])
    assert stretched_share(before, before * 7.0, edges) == 1.0              # uniform scale 7: all of it
    after = before.copy()
    after[2] = [1, 1.5, 0]                                                   # the long edge halved
    assert stretched_share(before, after, edges) == pytest.approx(0.75)
    assert stretched_share(before, after, edges, factor=2.5) == 0.0


def test_surface_edges_are_triangle_sides_or_nearest_neighbours_within_the_limit():
    from animatable.geometry.unposing import surface_edges

    rng = np.random.default_rng(0)
    faces = np.array([[0, 1, 2], [2, 1, 3]])
    edges = surface_edges(np.zeros((4, 3)), faces, rng, limit=100)
    assert sorted(map(tuple, np.sort(edges, 1))) == [(0, 1), (0, 2), (1, 2), (1, 2), (1, 3), (2, 3)]
    many = rng.integers(0, 50, (1000, 3))
    assert len(surface_edges(np.zeros((50, 3)), many, rng, limit=300)) == 300    # 100 of the faces, 3 sides each
    line = np.c_[np.arange(20.0), np.zeros(20), np.zeros(20)]                  # points 1 apart on a line
    pairs = surface_edges(line, None, rng, limit=40)                            # 10 points, 4 nearest each
    assert len(pairs) == 40 and len(set(pairs[:, 0])) == 10
    assert np.abs(line[pairs[:, 0], 0] - line[pairs[:, 1], 0]).max() <= 4    # neighbours, never the point itself
    assert (pairs[:, 0] != pairs[:, 1]).all()


def test_a_rig_whose_t_pose_tears_the_surface_is_warned(sample_rig):
    """The sample rigs cleanly; with its predicted joints and turns scattered (a misread skeleton, whatever the
    weights), the T-pose tears the surface and the report says so."""
    from animatable.predict import Predictor, Predictors
    from animatable.rigging import rig_character

    _, report = sample_rig
    assert report["stretched"] < 0.05 and not any("stretches" in w for w in report["warnings"])
    shipped = Predictors()("standard")
    rng = np.random.default_rng(0)

    class Scattered(Predictor):                     # every joint off by ~10 % of the height, every turn by ~35 degrees
        def __call__(self, points, *args, **kwargs):
            pred = super().__call__(points, *args, **kwargs)
            shift = rng.normal(0, 0.1 * np.ptp(points[:, 1]), pred.heads.shape)
            turn = axis_angle_to_matrix(rng.normal(0, 0.35, pred.heads.shape))
            return replace(pred, heads=pred.heads + shift, to_rest=turn @ pred.to_rest,
                           regressed=None if pred.regressed is None else pred.regressed + shift)

    result = rig_character(replace(read_character(SAMPLE), rig=None), Scattered(shipped.model, shipped.orienter))
    assert result.report["stretched"] > STRETCHED
    assert any("skeleton is likely misplaced" in w for w in result.report["warnings"])


def test_the_facing_check_reads_again_only_where_needed_and_turns_an_input_as_filed_only_where_all_three_cues_agree(monkeypatch):
    """The second reading costs a network pass: it is made only where the toes do not reach forward and the weights
    at a quarter of the samples are not clearly surer as they are. It is kept where its weights are surer and its
    toes and the surface below its ankles both reach further forward; any split leaves the reading as it was,
    marked doubtful. A character the search stood up (its file's facing no prior) is kept turned where its weights
    are surer and the toes or the feet agree, marked doubtful unless both do. Toes reaching forward skip even the
    quick check; weights unsure everywhere read again only where the quick look is surer turned round and sure there
    (below QUICK_UNSURE); a quick entropy only a little higher turned round (within QUICK_MARGIN) still reads
    again."""
    import animatable.orientation as orientation
    from animatable.io import Frame, Splats
    from animatable.orientation import FACING_ENTROPY, FOOT_FORWARD, SURE_FACING, Reading, facing_vote, toe_reach, turned_around
    from animatable.predict import Prediction, mean_entropy

    # the dev set's cyberpunk character facing +Z, sixth weights: surer turned round, its toes and feet further forward
    # turned round but level with the ankles both ways: a split, not a turn
    assert facing_vote(-0.013, 0.009, 0.568, 0.545, -0.004, 0.000) == (False, True)
    assert facing_vote(-0.013, 0.03, 0.568, 0.545, -0.004, 0.000) == (False, True)    # toes reach, the feet do not
    assert facing_vote(-0.013, 0.03, 0.568, 0.545, -0.004, 0.01) == (True, False)     # all three agree
    assert facing_vote(-0.013, 0.03, 0.568, 0.545, -0.004, 0.000, as_filed=False) == (True, True)  # stood up: no prior
    assert facing_vote(-0.013, 0.009, 0.568, 0.545, -0.004, 0.000, as_filed=False) == (False, True)
    assert facing_vote(-0.013, 0.013, 0.549, 0.537, -0.006, 0.010) == (False, True)  # sample draw 3: toes short
    from animatable.skeleton import load_skeleton

    skeleton = load_skeleton("standard")
    K = skeleton.n_bones
    rng = np.random.default_rng(0)
    points = rng.uniform(-0.5, 0.5, (400, 3)) + [0, 1, 0]                 # 1 unit tall, centred on z = 0
    character = Splats(positions=points, frame=Frame("cloud", "points-ply"))
    feet = [skeleton.index("mixamorig:LeftFoot"), skeleton.index("mixamorig:RightFoot")]
    toes = [skeleton.index("mixamorig:LeftToeBase"), skeleton.index("mixamorig:RightToeBase")]
    foot_reach = {}                                                           # the feet cue, set per prediction
    monkeypatch.setattr(orientation, "foot_reach", lambda pred, samples, skeleton: foot_reach[pred])

    def prediction(foot_z, toe_share, feet_reach=0.0):
        heads = np.zeros((K, 3))
        heads[feet, 2] = foot_z
        weights = np.zeros((len(points), K))
        weights[:, toes] = toe_share                                          # the rest on the hips
        weights[:, 0] = 1 - 2 * toe_share
        pred = Prediction(heads=heads, tails=heads + [0, 0.1, 0], to_rest=np.tile(np.eye(3), (K, 1, 1)),
                          weights=weights, spread=np.zeros(K))
        foot_reach[pred] = feet_reach
        return pred

    class Fake:
        skeleton = load_skeleton("standard")

        def __init__(self, quick, again):
            self.quick, self.again, self.reads, self.quick_reads = quick, again, 0, 0

        def entropy(self, samples, normals, rotations, n_queries=None, n_latents=None):
            self.quick_reads += 1
            return np.array(self.quick)                                       # [as it is, half turned]

        def __call__(self, samples, normals, queries, pool=None):
            self.reads += 1
            return self.again

    first = Reading(character, points, np.zeros_like(points), prediction(0.0, 0.2))   # toes reach 0, entropy 0.95
    assert abs(toe_reach(first.pred, points, skeleton)) < 0.05 and abs(mean_entropy(first.pred.weights) - 0.95) < 0.01
    unsure = replace(first.pred, weights=np.full((len(points), K), 1.0 / K))    # entropy ln 52 > FACING_ENTROPY
    foot_reach[unsure] = 0.0
    better = prediction(-0.5, 0.5, 0.1)                                       # toes reach 0.5, entropy ln 2, feet 0.1
    cases = [(first, [1.0, 0.5], better, 1, "turned"),                        # all three cues
             (first, [1.0, 0.5], prediction(-0.5, 0.25, 0.1), 1, "doubt"),      # toes and feet, not surer
             (first, [1.0, 0.5], prediction(0.2, 0.5, 0.1), 1, "doubt"),           # feet and surer, toes short
             (first, [1.0, 0.5], prediction(-0.5, 0.5), 1, "doubt"),           # toes and surer, feet not
             (replace(first, angle=90.0), [1.0, 0.5], prediction(0.2, 0.5, 0.1), 1, "turned, doubt"),  # stood up
             (replace(first, angle=90.0), [1.0, 0.5], prediction(-0.5, 0.5), 1, "turned, doubt"),     # by the search
             (replace(first, angle=90.0), [1.0, 0.5], prediction(-0.5, 0.25, 0.1), 1, "doubt"),
             (first, [1.0, 0.5], prediction(0.2, 0.25, 0.1), 1, "doubt"),       # feet only
             (first, [1.0, 0.5], prediction(0.2, 0.5, FOOT_FORWARD / 2), 1, "doubt"),  # surer, feet short of forward
             (first, [1.0, 0.5], prediction(0.2, 0.5), 1, "doubt"),             # surer only
             (first, [1.0, 0.5], prediction(0.2, 0.25), 1, "kept"),             # none
             (first, [0.5, 1.0], better, 0, "kept"),                            # the quick entropy says +Z
             (first, [0.5, 0.53], better, 1, "turned"),                         # ... not clearly: read again
             (replace(first, pred=unsure), [1.2, 1.1], better, 0, "kept"),      # weights say nothing, nor the quick
             (replace(first, pred=unsure), [0.9, 0.92], better, 0, "kept"),     # ... the quick not surer turned round
             (replace(first, pred=unsure), [1.0, 0.5], better, 1, "turned"),    # ... but the quick is, and sure
             (replace(first, pred=prediction(-2 * SURE_FACING, 0.2)), [1.0, 0.5], better, 0, "kept")]
    assert mean_entropy(first.pred.weights) < FACING_ENTROPY < np.log(K)
    for reading, quick, again, reads, kept in cases:
        fake = Fake(quick, again)
        back = turned_around(reading, fake)
        assert fake.reads == reads
        assert (back is not None and back.around) == kept.startswith("turned")
        assert (back is not None and back.facing_doubt) == kept.endswith("doubt")
        if kept == "doubt":                                                   # left as it is, with a warning
            assert back.pred is reading.pred and np.array_equal(back.turn, reading.turn)
        assert fake.quick_reads == (0 if reading.pred.heads[feet[0], 2] < 0 else 1)      # toes reaching forward
        if kept.startswith("turned"):
            assert back.pred is again and np.allclose(back.turn[:3, :3], np.diag([-1.0, 1.0, -1.0]))


def test_foot_reach_is_how_far_the_surface_below_the_ankles_reaches_forward():
    """Two feet, boxes below the ankles reaching 0.04 behind them and 0.16 ahead, under a body: the surface within
    0.12 of the height of each ankle (0.04 behind to 0.12 ahead) has its centroid 0.04 ahead; turned half round,
    0.04 behind. The weights play no part."""
    from animatable.orientation import HALF_TURN, foot_reach
    from animatable.predict import Prediction
    from animatable.skeleton import load_skeleton

    skeleton = load_skeleton("standard")
    K = skeleton.n_bones
    rng = np.random.default_rng(0)
    body = rng.uniform([-0.2, 0.1, -0.1], [0.2, 1.0, 0.1], (4000, 3))
    foot = lambda x: rng.uniform([x - 0.03, 0.0, -0.04], [x + 0.03, 0.08, 0.16], (2000, 3))
    points = np.concatenate([body, foot(0.1), foot(-0.1)])
    heads = np.zeros((K, 3))
    heads[skeleton.index("mixamorig:LeftFoot")] = [0.1, 0.08, 0.0]
    heads[skeleton.index("mixamorig:RightFoot")] = [-0.1, 0.08, 0.0]
    pred = lambda h: Prediction(heads=h, tails=h, to_rest=np.tile(np.eye(3), (K, 1, 1)), weights=None,
                                spread=np.zeros(K))
    assert abs(foot_reach(pred(heads), points, skeleton) - 0.04) < 0.005
    assert abs(foot_reach(pred(heads @ HALF_TURN), points @ HALF_TURN, skeleton) + 0.04) < 0.005


def test_the_turn_classifier_reads_the_sample_facing_plus_z_surely_and_turned_round_as_surely_away():
    """The shipped turn classifier's facing log-odds: the sample as it comes faces +Z by more than FACING_SURE, with
    normals or without (splats, point clouds), and the same samples turned half round read the opposite, exactly."""
    from animatable.model.turns import load_turns
    from animatable.orientation import FACING_SURE
    from animatable.predict import FACING, TurnReader
    from animatable.geometry.rotations import HALF_TURN
    from animatable.rigging import surface_samples

    reader = TurnReader(load_turns(FACING))
    points, normals = surface_samples(read_character(SAMPLE), 4096, np.random.default_rng(0))
    odds = reader.facing_odds(points, normals)
    away = reader.facing_odds(points @ HALF_TURN.T + [1.0, 0.0, 2.0], normals @ HALF_TURN.T)  # anywhere in the file
    assert odds > FACING_SURE and reader.facing_odds(points, 0 * normals) > FACING_SURE
    assert abs(away + odds) < 1e-3 * abs(odds)


def test_a_character_facing_away_that_the_cues_pass_by_is_turned_round_by_the_classifier(tmp_path, monkeypatch):
    """The rigging network's facing cues often never look at a posed character facing away (`in_question`), or read
    it the wrong way: the classifier has the last word. Here the cues are silenced: the facing-away sample is still
    rigged facing +Z with its own left; without the classifier it stays mirrored."""
    from animatable import orientation
    from animatable.pipeline import load_predictor
    from animatable.rigging import rig_character

    monkeypatch.setattr(orientation, "turned_around", lambda reading, predictor: None)
    path, vertices = facing_away_copy(tmp_path)
    predictor = load_predictor()
    rigged = rig_character(read_character(path), predictor)
    assert rigged.report["turned_around"] and not rigged.report["warnings"]
    assert_rigged_facing_minus_z(rigged, vertices, tmp_path)
    monkeypatch.setattr(predictor, "facing", None)
    assert not rig_character(read_character(path), predictor).report["turned_around"]


def test_the_classifier_does_not_overrule_toes_that_reach_forward(monkeypatch):
    """The dev set's cyberpunk character facing +Z with its arms hung 85°: the classifier reads it facing away by more
    than 3 log-odds (trained with standing stances, it still misreads this one with its arms right down); taken as sure
    from 3, it would turn it round, but its toes reach forward (`toes_sure`) and the rig leaves it facing +Z."""
    from animatable import orientation
    from conftest import shared_glob

    from animatable.data.real import standard_body
    from animatable.eval.evaluate import stance_of
    from animatable.pipeline import load_predictor
    from animatable.rigging import surface_samples

    (path,) = shared_glob("characters/humanoid/quaternius_cyberpunk_character.glb")
    mesh, predictor = read_character(path), load_predictor()
    body, _ = standard_body(mesh, predictor.skeleton)
    character, _ = stance_of(mesh, body, predictor.skeleton, 85.0)
    samples = surface_samples(character, predictor.n_points, np.random.default_rng(0))
    assert predictor.facing.facing_odds(*samples) < -3.0
    monkeypatch.setattr(orientation, "FACING_SURE", 3.0)
    assert not animatable.rig(character).report["turned_around"]


def test_a_stance_facing_away_that_the_cues_split_on_is_settled_by_the_classifier_leaning(monkeypatch):
    """The dev set's knight with its arms hung 45° (an A-pose), turned half round: the facing cues split (the report's
    doubt), the classifier reads it facing away by more than FACING_LEAN but less than FACING_SURE; the rig turns it
    round. Asked to be as sure as elsewhere, it leaves it facing away."""
    from conftest import shared_glob

    from animatable import orientation
    from animatable.data.real import standard_body
    from animatable.eval.evaluate import stance_of
    from animatable.pipeline import load_predictor

    (path,) = shared_glob("characters/humanoid/quaternius_knight.glb")
    mesh, predictor = read_character(path), load_predictor()
    body, _ = standard_body(mesh, predictor.skeleton)
    away, _ = stance_of(mesh, body, predictor.skeleton, 45.0, turned=True)
    report = animatable.rig(away).report
    assert report["turned_around"] and report["facing_cues_split"]
    lean, sure = orientation.FACING_LEAN, orientation.FACING_SURE
    assert lean <= report["facing_odds"] < sure                             # sure enough of the facing it was given
    monkeypatch.setattr(orientation, "FACING_LEAN", sure)
    report = animatable.rig(away).report
    assert not report["turned_around"] and -sure < report["facing_odds"] <= -lean   # left as read: facing away


def test_turn_classifier_weights_that_do_not_fit_name_the_file():
    from animatable.model.turns import load_turns
    from animatable.predict import WEIGHTS

    with pytest.raises(ValueError, match="fine_cpu.pt: weights do not fit the turn classifier"):
        load_turns(WEIGHTS)


def test_a_facing_check_whose_cues_disagree_leaves_the_rig_and_warns():
    """The dev set's witch, facing +Z as she should: read turned half round, her weights are surer but her toes reach
    less far, so she is left facing +Z (rightly) and the report says the facing is uncertain."""
    from conftest import shared_glob

    from animatable.rigging import FACING_DOUBT

    (path,) = shared_glob("characters/humanoid/quaternius_modular_witch.glb")
    rigged = animatable.rig(replace(read_character(path), rig=None))
    assert not rigged.report["turned_around"] and FACING_DOUBT in rigged.report["warnings"]
    assert FACING_DOUBT not in animatable.rig(SAMPLE).report["warnings"]


def test_a_character_facing_away_that_reads_badly_is_turned_round_by_the_search(tmp_path, monkeypatch):
    """A character facing -Z that reads with a stance warning (the dev set's cyberpunk character did, at confidence
    0.04, with the fourth weights), not only as its mirror image: the turn search, where a reading warns, also tries
    the half turn about the up axis, and rigs it facing +Z with its own left. Here the sample facing away, its first
    reading made to warn, and a weight entropy lowest turned half round."""
    import animatable.orientation as orientation
    from animatable.orientation import HALF_TURN
    from animatable.rigging import rig_character

    warned = []

    def first_warns(*args):
        out = real(*args)
        if not warned:
            warned.append(True)
            return ["input does not look like an upright biped"], 0.1, True
        return out

    real = orientation.stance_warnings
    monkeypatch.setattr(orientation, "stance_warnings", first_warns)
    path, vertices = facing_away_copy(tmp_path)
    predictor = knows_up(HALF_TURN)
    rigged = rig_character(read_character(path), predictor)
    assert warned and predictor.calls == 1
    assert rigged.report["turned_around"] and not rigged.report["warnings"]
    assert_rigged_facing_minus_z(rigged, vertices, tmp_path)


def test_numpy_blas_runs_on_one_thread_while_rigging_and_is_given_back():
    # numpy's BLAS threads spin after each call and take the cores from the network's next pass (rigging.py)
    from threadpoolctl import threadpool_info

    from animatable.predict import Predictor
    from animatable.rigging import rig_character

    blas = lambda: [p["num_threads"] for p in threadpool_info() if p["user_api"] == "blas"]
    before, seen = blas(), []
    if not before or max(before) == 1:
        pytest.skip("numpy's BLAS already runs on one thread here")
    rig_character(read_character(SAMPLE), Predictor.load(), progress=lambda stage: seen.append(blas()))
    assert seen and all(threads == [1] * len(before) for threads in seen)
    assert blas() == before


def test_the_facing_check_looks_at_a_subset_of_a_big_mesh_and_keeps_a_full_reading(tmp_path, monkeypatch):
    """Above CHECK_POINTS points the turned-round look blends weights to a spread subset only (the same decoded
    vertices): the facing-away sample is still turned round, and the kept reading has weights at every vertex,
    equal to the full look's."""
    from animatable import orientation

    path, _ = facing_away_copy(tmp_path)
    full = animatable.rig(path)
    looks = []
    read_turned = orientation.Reading.read_turned
    def spy(self, M, predictor, at=None, **changes):
        looks.append(None if at is None else len(at))
        return read_turned(self, M, predictor, at=at, **changes)
    monkeypatch.setattr(orientation.Reading, "read_turned", spy)
    monkeypatch.setattr(orientation, "CHECK_POINTS", 300)
    small = animatable.rig(path)
    assert full.report["turned_around"] and small.report["turned_around"]
    assert looks[0] is not None and looks[0] < full.character.vertices.shape[0] and looks[-1] is None  # look, then keep
    assert small.weights.shape == full.weights.shape and np.abs(small.weights - full.weights).max() < 1e-5


def test_a_model_with_hand_samples_rigs_a_character_drawing_them_from_its_own_pool(capsule):
    import torch
    from animatable.model.config import PRESETS
    from animatable.model.network import Rigger
    from animatable.predict import Predictor
    from animatable.rigging import RigOptions, character_reading, rig_reading
    torch.manual_seed(0)
    cfg = replace(PRESETS["tiny"], n_points=256, n_latents=32, hand_points=32, hand_latents=4)
    predictor = Predictor(Rigger(cfg, load_skeleton("standard")).eval())
    assert predictor.n_pool == 7 * 256
    seen = []                                                             # points the encoder reads, per call
    encode = predictor.model.encoder.context
    predictor.model.encoder.context = lambda points, normals: (seen.append(points.shape[1]), encode(points, normals))[1]
    mesh, _ = capsule
    reading = character_reading(mesh, predictor, RigOptions(weights="learned"))
    assert seen[:2] == [256, 64]                                          # a first reading, then the hands' added
    assert reading.samples.shape == (256, 3) and reading.pool[0].shape == (7 * 256, 3)
    assert np.allclose(reading.pool[0][:, 1].min(), mesh.vertices[:, 1].min(), atol=0.05)  # drawn over the whole surface
    rigged = rig_reading(mesh, reading, predictor, RigOptions(weights="learned"))
    assert rigged.rig.weights.shape == (mesh.n_verts, 52) and np.isfinite(rigged.heads).all()


def _robot_hips(hips_y: float, thigh_y: float):
    """A torso box (y 1.0-1.6) over two leg boxes (y 0-0.9): a body built apart, and standard heads with the neck in
    the torso, the hips at ``hips_y`` and the thighs' heads at ``thigh_y``."""
    import trimesh

    parts = [trimesh.creation.box((0.4, 0.6, 0.25), transforms.compose(t=np.array([0, 1.3, 0.0])))]
    parts += [trimesh.creation.box((0.15, 0.9, 0.15), transforms.compose(t=np.array([x, 0.45, 0.0]))) for x in (-0.1, 0.1)]
    mesh = trimesh.util.concatenate(parts)
    s = load_skeleton("standard")
    heads = s.heads.copy()
    heads[s.index("mixamorig:Hips")] = [0, hips_y, 0]
    heads[s.index("mixamorig:Neck")] = [0, 1.5, 0]
    for side, x in (("Left", 0.1), ("Right", -0.1)):
        heads[s.index(f"mixamorig:{side}UpLeg")] = [x, thigh_y, 0]
    return s, heads, np.asarray(mesh.vertices), np.asarray(mesh.faces)


def test_a_pelvis_read_in_the_gap_between_torso_and_legs_rises_into_the_torso():
    from animatable.joints_inside import lifted_pelvis

    s, heads, V, F = _robot_hips(0.95, 0.97)
    out = lifted_pelvis(heads, s, V, F)
    hips, legs = s.index("mixamorig:Hips"), [s.index("mixamorig:LeftUpLeg"), s.index("mixamorig:RightUpLeg")]
    step = 0.15 * 1.6 / 60
    assert 1.0 <= out[hips, 1] <= 1.0 + step and np.allclose(out[hips, [0, 2]], 0)     # to the torso's underside
    assert np.all((out[legs, 1] >= 1.0) & (out[legs, 1] <= 1.0 + step))              # 0.03 up: within the hips' 0.05
    others = np.setdiff1d(np.arange(s.n_bones), [hips, *legs])
    assert np.array_equal(out[others], heads[others])
    # faces pointing inwards read the same; thighs further below than the hips rose stay where they were
    assert np.array_equal(lifted_pelvis(heads, s, V, F[:, ::-1]), out)
    s, low, V, F = _robot_hips(0.95, 0.93)
    lifted = lifted_pelvis(low, s, V, F)
    assert lifted[hips, 1] >= 1.0 and np.array_equal(lifted[legs], low[legs])


def test_a_pelvis_inside_the_body_or_with_nothing_above_it_stays():
    from animatable.joints_inside import lifted_pelvis

    s, heads, V, F = _robot_hips(1.05, 1.02)                                           # inside the torso already
    assert np.array_equal(lifted_pelvis(heads, s, V, F), heads)
    s, heads, V, F = _robot_hips(0.5, 0.5)                                             # between the legs, 0.5 below
    assert np.array_equal(lifted_pelvis(heads, s, V, F), heads)                        # the torso: too far to rise


def test_the_rig_reads_a_mesh_pelvis_inside_and_leaves_splats_as_read():
    from animatable.io import Frame, Splats
    from animatable.io.mesh import Mesh
    from animatable.orientation import Reading
    from animatable.predict import Prediction
    from animatable.rigging import with_joints_inside

    s, heads, V, F = _robot_hips(0.95, 0.97)
    pred = Prediction(heads=heads, tails=heads, to_rest=np.tile(np.eye(3), (s.n_bones, 1, 1)), weights=None,
                      spread=np.zeros(s.n_bones))
    predictor = type("P", (), {"skeleton": s})()
    mesh = Mesh.one_part(V, F, Frame("box", "glb", unit="m"))
    lifted = with_joints_inside(Reading(mesh, V, V, pred), predictor).pred
    assert lifted.heads[s.index("mixamorig:Hips"), 1] >= 1.0 and lifted.tails is pred.tails
    splats = Reading(Splats(positions=V, frame=Frame("box", "ply", unit="m")), V, V, pred)
    assert with_joints_inside(splats, predictor) is splats


def test_the_arms_down_reading_is_kept_where_it_reads_the_arms_hanging_or_the_first_reads_them_uncertain(capsule, capsule_body):
    from animatable.data.poses import lowered_arms
    from animatable.data.synthetic import pose_transforms
    from animatable.orientation import Reading
    from animatable.predict import Prediction
    from animatable.data.poses import arms_below
    from animatable.rigging import ARMS_DOWN_FROM, arms_down_reading

    mesh, body = capsule[0], capsule_body
    sk = body.skeleton
    hung = lambda angle: transforms.apply(pose_transforms(body, lowered_arms(sk, body.heads, (angle, angle))),
                                          body.heads[:, None])[:, 0]
    assert np.allclose(arms_below(sk, hung(0.0)), 0.0) and np.allclose(arms_below(sk, hung(60.0)), 60.0)
    samples = mesh.vertices[::4]

    class StandIn:                                          # answers with fixed heads, counts readings and looks
        def __init__(self, heads, spread=0.0):
            self.calls, self.looks, self.skeleton = 0, 0, sk
            self.pred = Prediction(heads, heads, np.tile(np.eye(3), (sk.n_bones, 1, 1)), None, np.full(sk.n_bones, spread))

        def __call__(self, *args, **kwargs):
            self.calls += 1
            return self.pred

        def quick_heads(self, *args):
            self.looks += 1
            return self.pred.heads - 0.01                   # the quick look reads the arms as the reading does

    def read(first_angle, second_angle, spread=0.0):
        first, second = StandIn(hung(first_angle), spread), StandIn(hung(second_angle) + 0.01)
        first.arms_down = second
        reading = Reading(mesh, samples, np.zeros_like(samples), first.pred)
        return arms_down_reading(reading, first), second.calls, second.looks

    # (first reading's angle, arms-down reading's angle, first's spread, kept the arms-down reading): the arms-down
    # network's own angle decides, whatever the first read (the dev set's robot in an A-pose reads level first)
    for first_angle, second_angle, spread, again in (
            (0.0, 0.0, 0.0, False), (0.0, ARMS_DOWN_FROM - 5, 0.0, False), (0.0, ARMS_DOWN_FROM + 5, 0.0, True),
            (ARMS_DOWN_FROM + 20, 0.0, 0.0, False), (0.0, 0.0, 0.5, True)):   # ...; unsure arms
        done, calls, looks = read(first_angle, second_angle, spread)
        assert done.arms_down == again and calls == int(again) and looks == int(spread == 0.0)  # unsure: no look
        assert np.allclose(done.pred.heads, hung(second_angle) + 0.01 if again else hung(first_angle))


def test_dev_humanoids_with_their_arms_down_are_read_by_the_arms_down_network():
    """The shipped fine stage reads the m2m humans' arms hanging 75° at 8.9-9.3 % of the height, their
    arms-down reading at 1.3-2.5 (benchmarks/stance.py)."""
    from conftest import shared_glob
    from animatable.cli import stance_note
    from animatable.data.poses import lowered_arms
    from animatable.data.real import standard_body
    from animatable.eval.evaluate import posed_as

    sk = load_skeleton("standard")
    arms = [sk.index(f"mixamorig:{side}{b}") for side in ("Left", "Right") for b in ("Arm", "ForeArm", "Hand")]
    for path in shared_glob("characters/humanoid/m2m_human_*.glb"):
        mesh = read_character(path)
        body, _ = standard_body(mesh, sk)
        down, M = posed_as(replace(mesh, rig=None), body, lowered_arms(sk, body.heads, (75.0, 75.0)))
        rigged = animatable.rig(down)
        truth = transforms.apply(M, body.heads[:, None])[:, 0]
        err = np.linalg.norm(rigged.posed_heads()[arms] - truth[arms], axis=1).mean() / np.ptp(body.vertices[:, 1])
        assert rigged.report["arms_down"] and err < 0.05, (path.name, err)
        assert "read again with its arms down" in stance_note(rigged.report)          # the CLI says so


def test_a_robot_in_an_a_pose_whose_arms_the_fine_stage_reads_level_is_read_by_the_arms_down_network():
    """The fine stage reads the dev set's robot with its arms hung 45° as if they were level (-3° and -9°); the
    arms-down network reads them hanging, so its reading is kept (body joints 8.7 → 6.5 % of the height in the eval)."""
    from conftest import shared_glob
    from animatable.data.poses import lowered_arms
    from animatable.data.real import standard_body
    from animatable.eval.evaluate import A_POSE, posed_as

    sk = load_skeleton("standard")
    paths = shared_glob("characters/humanoid/robot_expressive.glb") or pytest.skip("the robot is not in the dev set")
    for path in paths:
        mesh = read_character(path)
        body, mask = standard_body(mesh, sk)
        a_pose, M = posed_as(replace(mesh, rig=None), body, lowered_arms(sk, body.heads, (A_POSE, A_POSE)))
        rigged = animatable.rig(a_pose)
        truth = transforms.apply(M, body.heads[:, None])[:, 0]
        err = np.linalg.norm(rigged.posed_heads() - truth, axis=1)[mask & ~sk.fingers].mean() / np.ptp(body.vertices[:, 1])
        assert rigged.report["arms_down"] and err < 0.075, err


def test_raised_arms_level_hung_upper_arms_and_leave_the_rest_of_the_body_alone(capsule_body):
    from animatable.data.poses import arms_below, arms_off_level, lowered_arms
    from animatable.data.synthetic import pose_transforms
    from animatable.rigging import raised_arms

    body = capsule_body
    sk = body.skeleton
    posed = lambda below: transforms.apply(pose_transforms(body, lowered_arms(sk, body.heads, below)),
                                           body.heads[:, None])[:, 0]
    hung = posed((40.0, 50.0))
    M = raised_arms(sk, hung)
    raised = transforms.apply(M, hung[:, None])[:, 0]
    assert np.allclose(arms_below(sk, hung), (40.0, 50.0), atol=0.5)
    assert np.allclose(arms_below(sk, raised), 0.0, atol=1e-6)
    assert np.allclose(raised, posed((0.0, 0.0)), atol=1e-6)                # the body with its arms hung level
    level_rest = arms_off_level(sk, posed((0.0, 0.0)))               # the capsule's upper arms: 7.5° off ±X, in depth
    assert 5.0 < level_rest < 10.0 and np.isclose(arms_off_level(sk, hung), 50.0, atol=1.0)   # 50° down the furthest
    moved = np.flatnonzero(~np.isclose(M, np.eye(4)).all(axis=(1, 2)))
    arms = {n for n in sk.names if any(b in n for b in ("Arm", "Hand"))}
    assert moved.size and {sk.names[k] for k in moved} <= arms             # only the arms' bones turn


def test_a_stance_is_read_again_with_its_arms_raised_and_the_joints_carried_back(capsule, capsule_body):
    """Arms hung 45° are raised by the first reading's joints and weights and read again; the second reading's
    joints (read on the raised character) come back by each bone's raise. Arms a pose holds apart, or hung outside
    the stance range, are not read again, and a second reading that does not find the arms level is not kept."""
    from animatable.data.poses import lowered_arms
    from animatable.data.synthetic import pose_transforms
    from animatable.orientation import Reading
    from animatable.predict import Prediction
    from animatable.geometry.skinning import linear_blend
    from animatable.rigging import raised_arms, raised_reading

    mesh, body = capsule[0], capsule_body
    sk = body.skeleton
    hung = lambda left, right: transforms.apply(pose_transforms(body, lowered_arms(sk, body.heads, (left, right))),
                                                body.heads[:, None])[:, 0]
    weights = body.weights.astype(np.float32)
    prediction = lambda heads: Prediction(heads, heads, np.tile(np.eye(3), (sk.n_bones, 1, 1)), weights,
                                          np.zeros(sk.n_bones))

    class StandIn:                                              # the fine stage: answers with fixed heads, counts calls
        n_points, n_pool, skeleton = 512, 0, sk

        def __init__(self, heads):
            self.heads, self.calls = heads, 0

        def __call__(self, samples, normals, queries, pool=None):
            self.calls += 1
            return prediction(self.heads)

    def read(left, right, second_heads):
        first = hung(left, right)
        posed = replace(mesh, vertices=linear_blend(mesh.vertices, body.weights.astype(np.float64),
                                                    pose_transforms(body, lowered_arms(sk, body.heads, (left, right)))))
        reader = StandIn(second_heads)
        done = raised_reading(Reading(posed, posed.vertices[::4], np.zeros_like(posed.vertices[::4]), prediction(first)),
                              reader)
        return first, done, reader.calls

    level = hung(0.0, 0.0) + [0.0, 0.0, 0.01]                 # the second reading: the arms level, a little forward
    first, done, calls = read(45.0, 45.0, level)
    back = transforms.apply(np.linalg.inv(raised_arms(sk, first)), level[:, None])[:, 0]
    kept = ~sk.fingers & (np.array(sk.names) != "mixamorig:Hips")   # the joints `with_joints_inside` leaves be
    assert calls == 1 and done.raised and np.allclose(done.pred.heads[kept], back[kept])
    assert np.allclose(np.linalg.norm(done.pred.heads - first, axis=1)[kept], 0.01)  # carried back onto the hung arms
    for left, right in ((10.0, 10.0), (70.0, 70.0), (20.0, 60.0)):            # near a T-pose; arms down; a pose
        _, done, calls = read(left, right, level)
        assert calls == 0 and not done.raised
    _, done, calls = read(45.0, 45.0, hung(45.0, 45.0))                        # the second reading finds them hung
    assert calls == 1 and not done.raised and np.allclose(done.pred.heads, hung(45.0, 45.0))


def test_dev_characters_in_an_a_pose_are_read_again_with_their_arms_raised():
    """The eval's A-pose input (arms hung 45°) of two stylised characters never trained on: both networks read them
    hung worse than T-posed (the cyberpunk character 5.6 % of the height, the platformer 6.6); raised and read again
    3.5 and 3.4 (`animatable eval`)."""
    from conftest import shared_glob
    from animatable.cli import stance_note
    from animatable.data.real import standard_body
    from animatable.eval.evaluate import character_rng, eval_inputs

    sk = load_skeleton("standard")
    paths = [p for name in ("quaternius_cyberpunk_character", "quaternius_platformer_character")
             for p in shared_glob(f"characters/humanoid/{name}.glb")] or pytest.skip("not in the dev set")
    for path in paths:
        mesh = read_character(path)
        body, mask = standard_body(mesh, sk)
        a_pose, heads, _ = eval_inputs(replace(mesh, rig=None), body, character_rng(path.stem))[0]["A-pose"]
        rigged = animatable.rig(a_pose)
        err = np.linalg.norm(rigged.posed_heads() - heads, axis=1)[mask & ~sk.fingers].mean() / np.ptp(body.vertices[:, 1])
        assert rigged.report["arms_raised"] and err < 0.045, (path.name, err)
        assert "read again with its arms raised" in stance_note(rigged.report)         # the CLI says so
