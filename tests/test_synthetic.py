"""The synthetic engine's ground truth is exact: checked on the capsule body (fast) and on the anny body."""

from dataclasses import replace

import numpy as np
import pytest

from animatable.data.bodies import random_bone_scales, stylised
from animatable.data.poses import STANCE_ARMS, arm_bones, joint_limits, lowered_arms, mirrored_pose, random_pose, stance_pose
from animatable.data.synthetic import SampleConfig, pose_transforms, posed_sample
from animatable.geometry import transforms
from animatable.geometry.dual_quaternions import dq_to_matrix
from animatable.geometry.skinning import linear_blend
from animatable.model.config import ModelConfig


@pytest.fixture(scope="module")
def body(capsule_body):
    return capsule_body


def check_ground_truth(body, R, rng):
    sample = posed_sample(body, R, rng, SampleConfig(n_points=512, n_queries=256))
    height = np.ptp(body.vertices[:, 1])
    M = pose_transforms(body, R)
    posed = linear_blend(body.vertices, body.weights.astype(np.float64), M)
    # query vertices are rest vertices skinned by the ground-truth pose
    back = transforms.apply(dq_to_matrix(sample["pose_to_rest"].astype(np.float64)), sample["heads"][:, None].astype(np.float64))[:, 0]
    assert np.abs(back - body.heads).max() <= 1e-5 * height                # pose-to-rest takes posed bones to rest bones
    tails = transforms.apply(dq_to_matrix(sample["pose_to_rest"].astype(np.float64)), sample["tails"][:, None].astype(np.float64))[:, 0]
    assert np.abs(tails - body.tails).max() <= 1e-5 * height
    q = sample["query_index"]
    assert np.abs(sample["query_points"] - posed[q]).max() <= 1e-5 * height  # skinned rest = posed surface
    assert np.array_equal(sample["query_weights"], body.weights[q])
    assert np.allclose(sample["point_weights"].sum(1), 1, atol=1e-5) and np.allclose(sample["query_weights"].sum(1), 1, atol=1e-5)
    return sample


def test_ground_truth_is_consistent(body):
    rng = np.random.default_rng(0)
    for _ in range(3):
        check_ground_truth(body, random_pose(body.skeleton, rng, global_rotation=True), rng)


def test_surface_samples_lie_on_the_posed_mesh():
    from animatable.geometry.sampling import sample_surface
    import trimesh
    box = trimesh.creation.box(extents=[2.0, 1.0, 0.5])
    pts, face, bary = sample_surface(box.vertices, box.faces, 4000, np.random.default_rng(0))
    assert np.allclose(np.max(np.abs(pts) / [1.0, 0.5, 0.25], axis=1), 1)  # every sample on a face of the box
    area_share = np.bincount(np.abs(box.face_normals[face]).argmax(1), minlength=3) / 4000
    assert np.allclose(area_share, [1 / 7, 2 / 7, 4 / 7], atol=0.03)       # faces picked by area: 1 : 2 : 4
    assert np.allclose(bary.sum(1), 1) and (bary >= 0).all()


def test_stylised_bones_and_mesh_stay_consistent(body):
    rng = np.random.default_rng(3)
    scales = random_bone_scales(body.skeleton, rng)
    big = stylised(body, scales)
    head = body.skeleton.index("mixamorig:Head")
    ratio = np.linalg.norm(big.tails[head] - big.heads[head]) / np.linalg.norm(body.tails[head] - body.heads[head])
    assert np.isclose(ratio, scales[head, 0])
    arm = body.skeleton.index("mixamorig:LeftForeArm")                      # across: distance from the bone's axis
    own = body.weights[:, arm] > 0.999
    assert own.sum() >= 8 and not np.isclose(scales[arm, 0], scales[arm, 1], rtol=0.05)
    radius = lambda b: np.linalg.norm(np.cross(b.vertices[own] - b.heads[arm], b.tails[arm] - b.heads[arm]), axis=1) / np.linalg.norm(b.tails[arm] - b.heads[arm])
    assert np.allclose(radius(big), scales[arm, 1] * radius(body), rtol=1e-6, atol=1e-9)
    connected = np.flatnonzero(body.skeleton.connected)
    assert np.allclose(big.heads[connected], big.tails[body.skeleton.parents[connected]], atol=1e-9)
    check_ground_truth(big, random_pose(body.skeleton, rng), rng)
    assert np.allclose(random_bone_scales(body.skeleton, rng, strength=0.0), 1)


def test_chibi_proportions_put_a_big_head_on_short_legs(body):
    from animatable.data.bodies import on_the_floor

    rng = np.random.default_rng(5)
    s = body.skeleton
    def shares(chibi):  # heights of the hips and of the head's base, as shares of the character's height
        b = on_the_floor(stylised(body, random_bone_scales(s, rng, build="chibi" if chibi else "plain")))
        y = b.heads[[s.index("mixamorig:Hips"), s.index("mixamorig:Head")], 1] - b.vertices[:, 1].min()
        return y / np.ptp(b.vertices[:, 1])
    plain, chibi = np.array([shares(False) for _ in range(20)]), np.array([shares(True) for _ in range(20)])
    assert plain.min(0)[1] > 0.6 and chibi.max(0)[1] < 0.75 and np.median(chibi[:, 1]) < np.median(plain[:, 1]) - 0.15
    assert np.median(chibi[:, 0]) < np.median(plain[:, 0]) - 0.1


def test_short_legged_bodies_sit_low_under_a_high_head(body):
    """Between the plain draw and chibi: hips lower than plain draws put them, the head's base higher than chibi's."""
    from animatable.data.bodies import on_the_floor

    rng = np.random.default_rng(7)
    s = body.skeleton
    def shares(build):  # heights of the hips and of the head's base, as shares of the character's height
        b = on_the_floor(stylised(body, random_bone_scales(s, rng, build=build)))
        y = b.heads[[s.index("mixamorig:Hips"), s.index("mixamorig:Head")], 1] - b.vertices[:, 1].min()
        return y / np.ptp(b.vertices[:, 1])
    plain, chibi, short = (np.array([shares(b) for _ in range(30)]) for b in ("plain", "chibi", "short-legged"))
    assert np.median(short[:, 0]) < np.median(plain[:, 0]) - 0.1                # the hips low ...
    assert np.median(short[:, 1]) > np.median(chibi[:, 1]) + 0.1                # ... the head not sunk with them
    assert np.median(short[:, 1] - short[:, 0]) > np.median(plain[:, 1] - plain[:, 0]) + 0.05  # a long torso


def test_chibi_limbs_are_stubby_short_but_not_thin(body):
    s = body.skeleton
    rng = np.random.default_rng(6)
    thigh = s.index("mixamorig:LeftUpLeg")
    def along_across(chibi):  # the thigh's scale along and across
        return np.array([random_bone_scales(s, rng, build="chibi" if chibi else "plain")[thigh] for _ in range(200)])
    plain, chibi = along_across(False), along_across(True)
    assert np.median(chibi[:, 0]) < 0.6 * np.median(plain[:, 0])                # shorter ...
    assert chibi[:, 1].min() >= 0.8 - 1e-9 and np.median(chibi[:, 1]) > np.median(plain[:, 1])  # ... not thinner
    assert np.median(chibi[:, 1] / chibi[:, 0]) > 2 * np.median(plain[:, 1] / plain[:, 0])


def test_chibi_legs_may_stand_far_apart_on_a_wide_pelvis(body):
    """Chibi draws widen the Hips bone alone (across), so the thighs' heads sit further from the midline for the
    height than plain draws put them (the dev set's platformer: 14 % of its height)."""
    from animatable.data.bodies import on_the_floor

    rng = np.random.default_rng(8)
    s = body.skeleton
    hips, legs = s.index("mixamorig:Hips"), [s.index("mixamorig:LeftUpLeg"), s.index("mixamorig:RightUpLeg")]
    def spread(build):  # half the distance between the thighs' heads, as a share of the height; the pelvis' width
        scales = random_bone_scales(s, rng, build=build)
        b = on_the_floor(stylised(body, scales))
        return np.ptp(b.heads[legs, 0]) / 2 / np.ptp(b.vertices[:, 1]), scales[hips, 1] / scales[s.index("mixamorig:Spine"), 1]
    plain, chibi = (np.array([spread(b) for _ in range(40)]) for b in ("plain", "chibi"))
    assert np.allclose(plain[:, 1], 1) and np.median(chibi[:, 1]) > 1.3     # the pelvis its own width only in chibi
    assert np.percentile(chibi[:, 0], 90) > 1.5 * np.percentile(plain[:, 0], 90)


def test_symmetric_body_gives_mirrored_ground_truth(body):
    rng = np.random.default_rng(4)
    R = random_pose(body.skeleton, rng)
    a = posed_sample(body, R, rng, SampleConfig(n_points=16, n_queries=16))
    b = posed_sample(body, mirrored_pose(body.skeleton, R), rng, SampleConfig(n_points=16, n_queries=16))
    mirror = body.skeleton.mirror_index()
    assert np.allclose(b["heads"], a["heads"][mirror] * [-1, 1, 1], atol=1e-5)


def test_limits_are_mirrored_and_poses_stay_inside():
    from animatable.skeleton import load_skeleton
    s = load_skeleton("standard")
    lim = joint_limits(s)
    left, right = s.index("mixamorig:LeftArm"), s.index("mixamorig:RightArm")
    assert np.allclose(lim[right, 0], lim[left, 0]) and np.allclose(lim[right, 1:], -lim[left, 1:, ::-1])
    rest = random_pose(s, np.random.default_rng(0), intensity=0.0)
    assert np.allclose(rest, np.eye(3))


def arm_angles(body, R):
    """Degrees (below horizontal, forward) of each upper arm (left, right) of ``body`` posed by R."""
    heads = transforms.apply(pose_transforms(body, R), body.heads[:, None])[:, 0]
    out = []
    for sign, arm, fore in arm_bones(body.skeleton):
        d = heads[fore] - heads[arm]
        out.append((np.degrees(np.arctan2(-d[1], sign * d[0])), np.degrees(np.arcsin(d[2] / np.linalg.norm(d)))))
    return np.array(out)


def test_arms_hang_as_asked_from_a_t_pose_or_an_a_pose(body):
    rest = arm_angles(body, np.tile(np.eye(3), (body.skeleton.n_bones, 1, 1)))
    hung = arm_angles(body, lowered_arms(body.skeleton, body.heads, (45.0, 70.0)))
    assert np.allclose(hung[:, 0], [45.0, 70.0]) and np.allclose(hung[:, 1], rest[:, 1])  # in the frontal plane
    swung = arm_angles(body, lowered_arms(body.skeleton, body.heads, (45.0, 70.0), (10.0, 0.0)))
    assert np.allclose(swung[1], hung[1])                                  # the left one then turned about the X axis
    down = np.radians(hung[0, 0])
    d = np.array([np.cos(down), -np.sin(down), np.tan(np.radians(rest[0, 1]))])
    t = np.radians(10.0)
    turned = np.array([d[0], d[1] * np.cos(t) + d[2] * np.sin(t), -d[1] * np.sin(t) + d[2] * np.cos(t)])
    assert np.isclose(swung[0, 1], np.degrees(np.arcsin(turned[2] / np.linalg.norm(turned))))
    # the same stance from a rest already in an A-pose (arms 30° down): measured from where the arms point
    a_posed = transforms.apply(pose_transforms(body, lowered_arms(body.skeleton, body.heads, (30.0, 30.0))),
                               body.heads[:, None])[:, 0]
    again = lowered_arms(body.skeleton, a_posed, (45.0, 70.0))
    sign, arm, fore = arm_bones(body.skeleton)[1]
    d = a_posed[fore] - a_posed[arm]
    d = again[arm] @ d
    assert np.isclose(np.degrees(np.arctan2(-d[1], -d[0])), 70.0)


def test_stances_hang_both_arms_alike_and_barely_move_the_rest(body):
    rng = np.random.default_rng(3)
    for _ in range(20):
        R = stance_pose(body.skeleton, body.heads, rng)
        (left, _), (right, _) = arm_angles(body, R)
        assert STANCE_ARMS[0] - 8 < left < STANCE_ARMS[1] + 8 and abs(left - right) < 5 + 8   # shoulders move them a little
        legs = [body.skeleton.index(f"mixamorig:{s}UpLeg") for s in ("Left", "Right")]
        assert all(np.degrees(np.arccos((np.trace(R[k]) - 1) / 2)) < 20 for k in legs)  # 0.15 of the limits
    sample = check_ground_truth(body, stance_pose(body.skeleton, body.heads, rng), rng)
    assert sample["heads"].shape == body.heads.shape


def test_tilts_are_rotations_up_to_their_angle_about_every_axis():
    from animatable.data.poses import tilt
    from animatable.geometry.rotations import rotation_angle
    rng = np.random.default_rng(0)
    R = np.stack([tilt(rng, 25.0) for _ in range(400)])
    assert np.allclose(R @ R.transpose(0, 2, 1), np.eye(3), atol=1e-9) and np.allclose(np.linalg.det(R), 1)
    angles = rotation_angle(R)
    assert angles.max() <= 25.0 + 1e-6 and angles.max() > 24.0 and 10 < np.median(angles) < 15  # uniform in [0, 25]
    up = R[:, :, 1]                                                       # where +Y goes: tipped every way round
    assert np.all(up[:, 1] >= np.cos(np.radians(25)) - 1e-9) and (up[:, 0] > 0).mean() > 0.4 and (up[:, 2] > 0).mean() > 0.4
    assert np.allclose(rotation_angle(np.stack([tilt(rng, 20.0, exactly=True) for _ in range(20)])), 20.0)


@pytest.mark.xdist_group("anny")  # one worker builds anny's cache on a fresh machine, not two at once
def test_anny_bodies_are_t_posed_standard_skeletons(skeleton):
    pytest.importorskip("anny")
    from animatable.data.bodies import AnnyBodies
    bodies = AnnyBodies().bodies(np.array([[0.5] * 6, [0.0, 0.1, 1.0, 1.0, 0.0, 1.0]]))
    for body in bodies:
        assert body.skeleton.names == skeleton.names and np.allclose(body.weights.sum(1), 1, atol=1e-5)
        arm = body.skeleton.index("mixamorig:LeftArm")
        d = body.tails[arm] - body.heads[arm]
        assert abs(d[1]) / np.linalg.norm(d) < 0.02 and d[0] > 0            # upper arm horizontal, left at +X
        clavicle = body.skeleton.index("mixamorig:LeftShoulder")
        assert body.heads[clavicle, 1] == pytest.approx(body.heads[arm, 1])  # level with the arm (anny's: 3-5 % higher)
        assert 0 < body.heads[clavicle, 0] < 0.8 * body.heads[arm, 0]       # still starting in by the spine
        thighs = body.heads[[body.skeleton.index("mixamorig:LeftUpLeg"), body.skeleton.index("mixamorig:RightUpLeg")], 1]
        assert body.heads[0, 1] == pytest.approx(thighs.mean())              # hips level with the thighs (anny's: 2 % up)
        assert body.vertices[:, 1].min() == pytest.approx(0, abs=1e-6)
        check_ground_truth(body, random_pose(body.skeleton, np.random.default_rng(5)), np.random.default_rng(6))
    assert np.ptp(bodies[0].vertices[:, 1]) != pytest.approx(np.ptp(bodies[1].vertices[:, 1]), rel=0.02)


@pytest.mark.xdist_group("anny")
def test_generate_and_read_shards_deterministically(tmp_path):
    pytest.importorskip("anny")
    from animatable.cli import main
    from animatable.data.shards import ShardDataset
    for name in ("a", "b"):
        assert main(["data", "generate", "--n", "5", "--seed", "7", "--shard-size", "2", "--out", str(tmp_path / name)]) == 0
    a, b = ShardDataset(tmp_path / "a"), ShardDataset(tmp_path / "b")
    assert len(a) == 5 and len(a.paths) == 3
    for i in range(5):
        assert all(np.array_equal(a[i][k], b[i][k]) for k in a[i])
    assert np.allclose(a[4]["query_weights"].sum(1), 1, atol=1e-3)
    assert main(["data", "preview", str(tmp_path / "a"), "-o", str(tmp_path / "sheet.png"), "--n", "5"]) == 0
    assert (tmp_path / "sheet.png").stat().st_size > 10_000


def test_real_rigs_become_standard_bodies(capsule):
    from animatable.data.real import standard_body
    from animatable.io.gltf_export import write_glb
    from animatable.io import read_character
    import tempfile, pathlib
    mesh, rig = capsule
    with tempfile.TemporaryDirectory() as tmp:
        back = read_character(write_glb(pathlib.Path(tmp) / "c.glb", mesh, rig))
    body, mask = standard_body(back)
    assert mask.all() and np.allclose(body.heads, rig.heads, atol=1e-6)
    assert np.abs(body.weights - rig.weights).max() < 1e-6
    check_ground_truth(body, random_pose(body.skeleton, np.random.default_rng(0)), np.random.default_rng(1))


def test_dev_set_characters_load_with_masks():
    from conftest import shared_glob
    from animatable.data.real import real_bodies
    folder = shared_glob("characters/humanoid/*.glb")[0].parent
    items = real_bodies(folder)
    assert len(items) >= 10
    for body, mask in items:
        assert np.allclose(body.weights.sum(1), 1, atol=1e-4) and mask[0]
        assert (body.weights[:, ~mask] == 0).all()                         # missing bones carry no weight
        check_ground_truth(body, random_pose(body.skeleton, np.random.default_rng(2)), np.random.default_rng(3))


def test_a_shipped_joint_map_overrides_names(capsule, tmp_path):
    import json
    from animatable.data.real import joint_map, standard_body
    from animatable.io.gltf_export import write_glb
    from animatable.io import read_character
    mesh, rig = capsule
    (tmp_path / "characters" / "humanoid").mkdir(parents=True)
    path = write_glb(tmp_path / "characters" / "humanoid" / "c.glb", mesh, rig)
    assert joint_map(path) is None
    named, _ = standard_body(read_character(path))
    hips, spine, spine1 = (rig.names.index(f"mixamorig:{n}") for n in ("Hips", "Spine", "Spine1"))
    (tmp_path / "meta").mkdir()                                             # the dev set's layout: data/meta/<name>.json
    (tmp_path / "meta" / "c.json").write_text(json.dumps({"mixamo_map": {"Hips": rig.names[hips], "Spine1": rig.names[spine]}}))
    assert joint_map(path) == {"Hips": rig.names[hips], "Spine1": rig.names[spine]}
    body, mask = standard_body(read_character(path))
    s = body.skeleton
    assert mask.sum() == 2 and mask[s.index("mixamorig:Hips")] and mask[s.index("mixamorig:Spine1")]
    assert np.allclose(body.heads[s.index("mixamorig:Spine1")], named.heads[s.index("mixamorig:Spine")])  # the map's joint
    assert np.allclose(body.weights.sum(1), 1, atol=1e-4) and (body.weights[:, ~mask] == 0).all()
    assert not np.isclose(body.heads[s.index("mixamorig:Spine1")], rig.heads[spine1]).all()
    (tmp_path / "meta" / "c.json").write_text("{not json")                    # a broken map: one clear error
    with pytest.raises(ValueError, match="c.json: not a joint map"):
        standard_body(read_character(path))


def test_dev_set_rigs_are_read_by_their_own_joint_maps():
    from conftest import shared_file
    from animatable.data.real import standard_body
    from animatable.io import read_character
    def joint_head(mesh, name):
        return mesh.rig.heads[mesh.rig.names.index(name)]
    cases = {"quaternius_knight": {"LeftHandThumb1": "Thumb.R"},             # the rig's swapped names
             "quaternius_modular_king": {"LeftHandIndex1": "Index2.L", "Spine2": "Chest"},  # numbered from 2
             "quaternius_space_alien": {"LeftHandIndex1": "Index2.L", "LeftHand": "Middle1.L"},  # Index1 a metacarpal
             "quaternius_mech_george": {"Hips": "Body", "LeftFoot": "FootBack.L"}}  # no name says hips
    for stem, bones in cases.items():
        mesh = read_character(shared_file("characters", "humanoid", f"{stem}.glb"))
        body, mask = standard_body(mesh)
        for bone, joint in bones.items():
            k = body.skeleton.index(f"mixamorig:{bone}")
            assert mask[k] and np.allclose(body.heads[k], joint_head(mesh, joint)), (stem, bone)


def test_accessories_keep_ground_truth_exact(body):
    from animatable.data.accessories import chain_tubes, clothing_shell, decimated, dressed, hat, prop, with_holes
    from animatable.skeleton import load_skeleton
    rng = np.random.default_rng(7)
    shirt = clothing_shell(body, "coat", 0.02)
    assert len(shirt.vertices) > len(body.vertices) and np.allclose(shirt.weights.sum(1), 1, atol=1e-5)
    extra = np.arange(len(body.vertices), len(shirt.vertices))
    gap = np.linalg.norm(shirt.vertices[extra][:, None] - body.vertices[None], axis=-1).min(1)
    assert gap.max() <= 0.02 + 1e-9 and np.median(gap) == pytest.approx(0.02, abs=1e-6)  # the shell floats 2 cm off the skin
    from animatable.data.accessories import teeth
    with_prop = prop(teeth(hat(body, rng), rng), rng)
    hand_bound = with_prop.weights[len(body.vertices):].max(1) == 1.0
    assert hand_bound.all()                                                     # rigid parts follow one bone
    mouth = teeth(body, rng).vertices[len(body.vertices):]
    head, top = (body.heads[body.skeleton.index("mixamorig:Head")], body.tails[body.skeleton.index("mixamorig:Head")])
    assert len(mouth) and (mouth[:, 1] < head[1] + 0.5 * (top[1] - head[1])).all() and (mouth[:, 2] > head[2]).all()
    grown = chain_tubes(dressed(body, rng, 1.0), load_skeleton("ears-tail"), 0.03)
    assert grown.skeleton.n_bones == 61 and grown.weights.shape[1] == 61
    assert (grown.weights[:, 52:].sum(0) > 0).all()                             # every ear and tail bone carries skin
    varied = chain_tubes(body, load_skeleton("ears-tail"), 0.03, rng)
    s = varied.skeleton
    left, right = (s.index(n) for n in ("LeftEar2", "RightEar2"))
    assert np.allclose(varied.tails[left] * [-1, 1, 1], varied.tails[right])    # varied ears still mirror each other
    assert not np.allclose(varied.tails[left], grown.tails[left])
    chained = [k for k in range(52, 61) if s.connected[k]]
    assert np.allclose(varied.heads[chained], varied.tails[s.parents[chained]])  # chains stay connected
    from animatable.data.accessories import remeshed
    new = remeshed(body, rng)
    assert 0.4 < len(new.vertices) / len(body.vertices) < 1.6 and not np.array_equal(new.faces, body.faces)
    for b in (shirt, with_prop, grown, varied, new, decimated(body, 0.5), with_holes(body, rng, 0.03)):
        check_ground_truth(b, random_pose(b.skeleton, rng), rng)
    assert len(decimated(body, 0.5).vertices) < len(body.vertices)


def test_animal_ears_and_tail_follow_the_head_and_hips_on_the_standard_skeleton(body):
    from animatable.data.accessories import animal_parts
    rng = np.random.default_rng(8)
    eared = animal_parts(body, rng)
    s = eared.skeleton
    assert s is body.skeleton and eared.weights.shape == (len(eared.vertices), 52)
    assert np.allclose(eared.heads, body.heads) and np.allclose(eared.tails, body.tails)
    added = eared.weights[len(body.vertices):]
    owners = set(np.unique(added.argmax(1)))
    assert len(added) > 100 and np.allclose(added.sum(1), 1, atol=1e-5)
    assert owners == {s.index("mixamorig:Head"), s.index("mixamorig:Hips")}   # two ears on the head, a tail on the hips
    check_ground_truth(eared, random_pose(s, rng), rng)


def test_ears_grow_with_a_big_head(body):
    """The same draw of ears on a head grown 4x is twice as long (the square root of the head's growth)."""
    from animatable.data.accessories import chain_tubes
    from animatable.skeleton import load_skeleton
    et = load_skeleton("ears-tail")
    scales = np.ones(body.skeleton.n_bones)
    scales[body.skeleton.index("mixamorig:Head")] = 4.0
    ear = et.index("LeftEar1")
    length = lambda b: np.linalg.norm(b.tails[ear] - b.heads[ear])
    plain, big = (chain_tubes(b, et, 0.03, np.random.default_rng(3)) for b in (body, stylised(body, scales)))
    assert length(big) == pytest.approx(2 * length(plain), rel=1e-6)


def test_robes_and_capes_bridge_the_body_with_transferred_weights(body):
    from animatable.data.accessories import draped
    rng = np.random.default_rng(2)
    s = body.skeleton
    for kind in ("robe", "cape"):
        dressed_body = draped(body, kind, rng)
        cloth = np.arange(len(body.vertices), len(dressed_body.vertices))
        v, W = dressed_body.vertices[cloth], dressed_body.weights[cloth]
        assert np.allclose(W.sum(1), 1, atol=1e-5) and (W >= 0).all()
        hips = body.heads[s.index("mixamorig:Hips")]
        if kind == "robe":                                                      # all round, below the hips
            assert v[:, 1].max() > hips[1] - 0.02 and v[:, 1].min() < body.heads[s.index("mixamorig:LeftLeg")][1]
            assert (v[:, 2] > hips[2]).any() and (v[:, 2] < hips[2]).any() and (np.abs(v[:, 0]) < 0.02).any()
        else:                                                                   # behind the back only
            assert (v[:, 2] < body.vertices[:, 2].max()).all() and np.median(v[:, 2]) < hips[2]
        left = [s.index(n) for n in s.names if "Left" in n]
        right = [s.index(n) for n in s.names if "Right" in n]
        side = W[:, left].sum(1) - W[:, right].sum(1)
        assert np.corrcoef(side, v[:, 0])[0, 1] > 0.5                            # left cloth follows the left side
        check_ground_truth(dressed_body, random_pose(s, rng), rng)


def test_motion_frames_pose_bodies(body):
    from animatable.data.motions import walk_cycle
    from animatable.data.poses import PoseLibrary
    from animatable.data.synthetic import random_sample
    from animatable.geometry import kinematics
    library = PoseLibrary([walk_cycle(body.skeleton)], body.skeleton, every=1)
    assert len(library) == 60
    # the template playing library frame t puts the joints where the walk puts them (up to the root path)
    motion = walk_cycle(body.skeleton)
    local = np.tile(np.eye(4), (body.skeleton.n_bones, 1, 1))
    local[:, :3, 3] = motion.offsets
    local[:, :3, :3] = library.rotations[7]
    got = kinematics.global_transforms(local, body.skeleton.parents)[:, :3, 3]
    want = motion.world()[7, :, :3, 3]
    assert np.allclose(got - got[0], want - want[0], atol=1e-6)
    sample = random_sample(body, np.random.default_rng(0), SampleConfig(n_points=64, n_queries=64, rest_fraction=0.0,
                                                                      motion_fraction=1.0), library=library)
    assert np.isfinite(sample["heads"]).all()


UNIT = ModelConfig(dim=64, n_heads=4, n_points=256, n_latents=32)     # the batch sizes the collate tests ask for


def test_batches_are_reproducible_and_in_the_unit_frame(body):
    from animatable.data.batches import collate
    rng = np.random.default_rng(0)
    samples = [posed_sample(body, random_pose(body.skeleton, rng), rng, SampleConfig(n_points=300, n_queries=50)) for _ in range(2)]
    a = collate(samples, UNIT, np.random.default_rng(5))
    b = collate(samples, UNIT, np.random.default_rng(5))
    assert all(torch_equal(a[k], b[k]) for k in a)
    assert float(a["points"].abs().max()) == pytest.approx(1.0, abs=1e-5)


def test_the_unit_frame_shrinks_by_the_models_frame_and_training_jitters_it(body):
    from animatable.data.batches import collate
    rng = np.random.default_rng(0)
    samples = [posed_sample(body, random_pose(body.skeleton, rng), rng, SampleConfig(n_points=300, n_queries=50)) for _ in range(16)]
    shrunk = replace(UNIT, frame=1.25)
    fixed = collate(samples, shrunk, np.random.default_rng(5), train=False, frame_jitter=0.2)
    assert np.allclose(fixed["points"].abs().amax((1, 2)).numpy(), 0.8, atol=1e-5)      # [-1/1.25, 1/1.25]
    for k in ("heads", "queries"):                                                     # every position maps back
        world = fixed[k].numpy() * fixed["scale"].numpy()[:, None, None] + fixed["centre"].numpy()[:, None]
        assert np.allclose(world, np.stack([s["heads" if k == "heads" else "query_points"] for s in samples]), atol=1e-4)
    drawn = 1 / collate(samples, shrunk, np.random.default_rng(5), frame_jitter=0.2)["points"].abs().amax((1, 2)).numpy()
    assert drawn.min() >= 1.05 - 1e-4 and drawn.max() <= 1.45 + 1e-4 and np.ptp(drawn) > 0.1  # frame ± jitter, drawn


def test_hand_samples_lie_in_balls_about_the_hands_and_their_latents_stay_among_them(body):
    from animatable.data.batches import collate, hand_balls
    rng = np.random.default_rng(0)
    config = SampleConfig(n_points=300, n_queries=50, pool=6000)
    samples = [posed_sample(body, random_pose(body.skeleton, rng), rng, config) for _ in range(2)]
    cfg = replace(UNIT, hand_points=40, hand_latents=8)
    b = collate(samples, cfg, np.random.default_rng(5), train=False, hands=body.skeleton.hands)
    assert b["points"].shape == (2, 256 + 80, 3) and b["normals"].shape == (2, 256 + 80, 3)
    assert b["latent_idx"].shape == (2, 32 + 16)
    for i in range(2):
        centres, radii = hand_balls(b["heads"][i].numpy(), b["tails"][i].numpy(), body.skeleton.hands)
        assert radii.max() < 0.3                                                   # a hand, not the whole body
        for h in range(2):
            rows = slice(256 + 40 * h, 256 + 40 * (h + 1))
            assert (np.linalg.norm(b["points"][i, rows].numpy() - centres[h], axis=1) < radii[h]).all()
            idx = b["latent_idx"][i, 32 + 8 * h: 32 + 8 * (h + 1)].numpy()
            assert ((idx >= rows.start) & (idx < rows.stop)).all() and len(set(idx)) == 8
        assert (b["latent_idx"][i, :32].numpy() < 256).all()
    assert collate(samples, cfg, np.random.default_rng(5), train=False)["points"].shape == (2, 256, 3)  # a uniform batch


def test_the_pool_leaves_every_other_field_and_later_draw_as_it_was(body):
    R = random_pose(body.skeleton, np.random.default_rng(1))
    a_rng, b_rng = np.random.default_rng(2), np.random.default_rng(2)
    a = posed_sample(body, R, a_rng, SampleConfig(n_points=100, n_queries=20))
    b = posed_sample(body, R, b_rng, SampleConfig(n_points=100, n_queries=20, pool=500))
    assert set(b) - set(a) == {"pool_points", "pool_normals"} and b["pool_points"].shape == (500, 3)
    assert all(np.array_equal(a[k], b[k]) for k in a) and a_rng.random() == b_rng.random()


def test_ball_rows_take_the_nearest_where_too_few_lie_inside():
    from animatable.data.batches import ball_rows
    points = np.arange(10.0)[:, None] * [1.0, 0.0, 0.0]
    inside = ball_rows(points, np.zeros(3), 4.5, 3, np.random.default_rng(0))
    assert len(set(inside)) == 3 and set(inside) <= {0, 1, 2, 3, 4}
    assert sorted(ball_rows(points, np.zeros(3), 1.5, 5, np.random.default_rng(0))) == [0, 1, 2, 3, 4]


def torch_equal(x, y):
    import torch
    return bool(torch.equal(x, y))


def test_mesh_variety_and_mittens_keep_ground_truth_exact(body):
    from animatable.data.accessories import mittens, subdivided, with_inner_faces, with_noise
    rng = np.random.default_rng(9)
    fine = subdivided(body)
    assert len(fine.faces) == 4 * len(body.faces) and np.allclose(fine.weights.sum(1), 1, atol=1e-5)
    mitt, mask = mittens(body)
    assert (mitt.weights[:, body.skeleton.fingers] == 0).all() and mask.sum() == 52 - 30
    assert np.allclose(mitt.weights.sum(1), 1, atol=1e-5)
    for b in (fine, with_noise(body, rng, 0.002), with_inner_faces(body, rng, 0.1), mitt):
        check_ground_truth(b, random_pose(b.skeleton, rng), rng)


def test_rigid_pieces_follow_one_bone_each_with_gaps_at_the_joints(body):
    from animatable.data.accessories import segmented
    rng = np.random.default_rng(10)
    cut = segmented(body, rng)
    own = body.weights.argmax(1)
    assert np.array_equal(cut.weights.argmax(1), own) and (cut.weights.max(1) == 1).all()   # rigid: one bone each
    assert (own[cut.faces] == own[cut.faces[:, :1]]).all()                  # no face bridges two pieces
    assert len(body.faces) > len(cut.faces) > 0.5 * len(body.faces)
    for k in np.unique(own):                                                # each piece shrunk about its own centre
        piece = own == k
        assert np.allclose(cut.vertices[piece].mean(0), body.vertices[piece].mean(0), atol=1e-9)
        spread = lambda v: np.linalg.norm(v - v.mean(0), axis=1).sum()
        assert 0.75 - 1e-9 <= spread(cut.vertices[piece]) / max(spread(body.vertices[piece]), 1e-12) <= 1 + 1e-9
    check_ground_truth(cut, random_pose(cut.skeleton, rng), rng)


def test_turning_a_sample_equals_generating_it_turned(body):
    """The coarse stage's cheap augmentation: turning a posed sample is generating it with that root rotation."""
    from animatable.data.synthetic import rotated_sample
    from animatable.geometry.rotations import random_rotation
    rng = np.random.default_rng(4)
    R = random_pose(body.skeleton, rng)
    turn = random_rotation(rng)
    cfg = SampleConfig(n_points=64, n_queries=64)
    plain = posed_sample(body, R, np.random.default_rng(1), cfg)
    R_root = R.copy()
    R_root[0] = turn @ R[0]
    generated = posed_sample(body, R_root, np.random.default_rng(1), cfg)
    # the root turns about its head: move the turned sample so that head stays put, then compare
    shift = body.heads[0] - body.heads[0] @ turn.T
    turned = rotated_sample(plain, turn)
    height = np.ptp(body.vertices[:, 1])
    for key in ("heads", "tails", "query_points", "points"):
        assert np.abs(turned[key] + shift - generated[key]).max() < 1e-5 * height, key
    assert np.abs(turned["normals"] - generated["normals"]).max() < 1e-4
    M_turned = dq_to_matrix(turned["pose_to_rest"].astype(np.float64))
    M_gen = dq_to_matrix(generated["pose_to_rest"].astype(np.float64))
    assert np.abs(M_turned[:, :3, :3] - M_gen[:, :3, :3]).max() < 1e-5
    back = transforms.apply(M_turned, turned["heads"][:, None].astype(np.float64))[:, 0]
    assert np.abs(back - body.heads).max() < 1e-5 * height


def test_shifted_joints_move_elbows_and_knees_along_a_kept_reach(body):
    """`shifted_joints` spreads the elbow over the shoulder-to-wrist reach (anny's rig: always 53 %) about as widely
    as the dev set's rigs place it (32-61 %), alike on both sides, while the reach and every scale across stay."""
    from animatable.data.bodies import shifted_joints

    rng = np.random.default_rng(9)
    s = body.skeleton
    arm = {side: [s.index(f"mixamorig:{side}{b}") for b in ("Arm", "ForeArm", "Hand")] for side in ("Left", "Right")}
    spine = [s.index(f"mixamorig:{b}") for b in ("Hips", "Spine", "Spine1", "Spine2")]
    def upper_share(b, side):
        upper, fore = np.linalg.norm(np.diff(b.heads[arm[side]], axis=0), axis=1)
        return upper / (upper + fore), upper + fore
    base_share, base_reach = upper_share(body, "Left")
    got = []
    for _ in range(40):
        plain = random_bone_scales(s, rng)
        shifted = shifted_joints(s, plain, rng)
        assert np.array_equal(shifted[:, 1], plain[:, 1])                       # across: untouched
        assert np.isclose(np.prod(shifted[spine, 0] / plain[spine, 0]), 1)      # the spine's length kept
        b = stylised(body, shifted)
        (left, reach), (right, _) = upper_share(b, "Left"), upper_share(b, "Right")
        _, plain_reach = upper_share(stylised(body, plain), "Left")
        assert np.isclose(left, right) and abs(reach / plain_reach - 1) < 0.25
        got.append(left)
    assert np.ptp(got) > 0.5 * base_share and min(got) < base_share - 0.1 < base_share + 0.05 < max(got)


def test_long_armed_grows_the_arms_and_the_whole_hand(body):
    """`long_armed` lengthens both arms alike and grows each hand with its fingers both ways; other bones keep
    their scales."""
    from animatable.data.bodies import BIG_HANDS, LONG_ARMS, long_armed

    rng = np.random.default_rng(10)
    s = body.skeleton
    plain = random_bone_scales(s, rng)
    grown = long_armed(s, plain, rng)
    ratio = grown / plain
    arms = [s.index(f"mixamorig:{side}{b}") for side in ("Left", "Right") for b in ("Arm", "ForeArm")]
    hands = np.concatenate(s.hands)
    assert np.allclose(ratio[arms, 0], ratio[arms[0], 0]) and LONG_ARMS[0] <= ratio[arms[0], 0] <= LONG_ARMS[1]
    assert np.allclose(ratio[arms, 1], 1)
    assert np.allclose(ratio[hands], ratio[hands[0], 0]) and BIG_HANDS[0] <= ratio[hands[0], 0] <= BIG_HANDS[1]
    rest = np.setdiff1d(np.arange(s.n_bones), np.concatenate([arms, hands]))
    assert np.allclose(ratio[rest], 1)
    wide = stylised(body, grown)
    assert np.ptp(wide.vertices[:, 0]) > np.ptp(stylised(body, plain).vertices[:, 0]) * 1.1
