import json

import numpy as np
import pytest

from animatable.skeleton import (SpecError, ancestor_mask, load_skeleton, motion_standard_name, sides_from_ancestors,
                                 spec_dict, standard_name, topological_order, tree_levels, unreal_names, vrm_names)


def test_standard_has_the_52_mixamo_bones_and_tree(skeleton):
    assert skeleton.n_bones == 52
    assert all(n.startswith("mixamorig:") for n in skeleton.names)
    parent = lambda n: skeleton.names[skeleton.parents[skeleton.index(f"mixamorig:{n}")]]
    for child in ("LeftShoulder", "RightShoulder", "Neck"):
        assert parent(child) == "mixamorig:Spine2"
    for child in ("LeftUpLeg", "RightUpLeg", "Spine"):
        assert parent(child) == "mixamorig:Hips"
    for side in ("Left", "Right"):
        for f in ("Thumb", "Index", "Middle", "Ring", "Pinky"):
            assert parent(f"{side}Hand{f}1") == f"mixamorig:{side}Hand"
            assert parent(f"{side}Hand{f}3") == f"mixamorig:{side}Hand{f}2"
    assert skeleton.fingers.sum() == 30
    assert skeleton.parents[0] == -1 and (skeleton.parents[1:] < np.arange(1, 52)).all()
    names = lambda mask: {n.split(":")[-1] for n in np.array(skeleton.names)[mask]}
    leg = names(skeleton.subtree(skeleton.index("mixamorig:LeftUpLeg")))
    assert leg == {"LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToeBase"}       # the bone and all below it
    assert skeleton.subtree(0).all() and len(skeleton.hands[0]) == 16       # the hand and its 15 finger bones


def test_template_is_a_symmetric_t_pose(skeleton):
    mirror = skeleton.mirror_index()
    flipped = skeleton.heads[mirror] * [-1, 1, 1]
    assert np.allclose(flipped, skeleton.heads, atol=1e-5)
    left = [skeleton.index(f"mixamorig:Left{b}") for b in ("Arm", "ForeArm", "Hand")]
    assert (skeleton.heads[left, 0] > 0).all()                        # left is +X
    arm = skeleton.tails[left[0]] - skeleton.heads[left[0]]
    assert abs(arm[1]) / np.linalg.norm(arm) < 0.05                   # upper arm horizontal: a T-pose
    assert skeleton.heads[:, 1].min() >= 0                           # standing on y = 0


def test_connected_bones_start_at_their_parent_tail(skeleton):
    k = np.flatnonzero(skeleton.connected)
    assert len(k) > 20
    assert np.allclose(skeleton.heads[k], skeleton.tails[skeleton.parents[k]])


def test_levels_and_ancestor_mask_against_walking_the_tree(skeleton):
    for i in range(skeleton.n_bones):
        chain, j = set(), skeleton.parents[i]
        while j >= 0:
            chain.add(j)
            j = skeleton.parents[j]
        assert set(np.flatnonzero(skeleton.ancestor_mask[i])) == chain
        assert skeleton.levels[i] == len(chain)
    assert skeleton.levels[skeleton.index("mixamorig:LeftHandIndex3")] == 10  # Hips-Spine-Spine1-Spine2-Shoulder-Arm-ForeArm-Hand-1-2-3


def test_topological_order_puts_parents_first():
    parents = np.array([2, -1, 1, 0, 2])                               # root is 1
    order = topological_order(parents)
    pos = np.argsort(order)
    assert all(pos[p] < pos[c] for c, p in enumerate(parents) if p >= 0)
    with pytest.raises(ValueError):
        topological_order(np.array([1, 0]))


def test_tree_helpers_on_a_chain():
    parents = np.array([-1, 0, 1])
    assert tree_levels(parents).tolist() == [0, 1, 2]
    assert ancestor_mask(parents).astype(int).tolist() == [[0, 0, 0], [1, 0, 0], [1, 1, 0]]


def test_ears_tail_extends_the_standard(skeleton):
    extra = load_skeleton("ears-tail")
    assert extra.n_bones == 61 and extra.n_base == 52
    assert extra.names[:52] == skeleton.names
    assert extra.extra_mask.sum() == 9
    assert extra.names[extra.parents[extra.index("Tail1")]] == "mixamorig:Hips"
    assert extra.names[extra.parents[extra.index("LeftEar1")]] == "mixamorig:Head"
    assert extra.tails[extra.index("Tail5")][2] < extra.heads[extra.index("Tail1")][2]  # the tail points backwards


def test_user_spec_round_trips_and_bad_specs_are_rejected(tmp_path, skeleton):
    path = tmp_path / "mine.json"
    path.write_text(json.dumps(spec_dict(skeleton)))
    again = load_skeleton(path)
    assert again.names == skeleton.names and np.allclose(again.heads, skeleton.heads)
    assert [tuple(p) for p in again.symmetry] == [tuple(p) for p in skeleton.symmetry]
    bad = spec_dict(skeleton)
    bad["bones"][3]["parent"] = "nope"
    path.write_text(json.dumps(bad))
    with pytest.raises(SpecError, match="unknown parent"):
        load_skeleton(path)
    path.write_text("{not json")
    with pytest.raises(SpecError, match="not valid JSON"):
        load_skeleton(path)
    with pytest.raises(SpecError, match="not found"):
        load_skeleton(tmp_path / "missing.json")


def test_name_maps(skeleton):
    vrm, ue = vrm_names(), unreal_names()
    assert len(vrm) == len(ue) == 52 and set(vrm) == set(skeleton.names)
    assert vrm["mixamorig:Spine2"] == "upperChest" and vrm["mixamorig:LeftHandThumb1"] == "leftThumbMetacarpal"
    assert vrm_names(vrm0=True)["mixamorig:LeftHandThumb1"] == "leftThumbProximal"
    assert ue["mixamorig:RightForeArm"] == "lowerarm_r" and ue["mixamorig:LeftHandPinky3"] == "pinky_03_l"
    assert len(set(vrm.values())) == 52 and len(set(ue.values())) == 52
    for std, name in ue.items():
        assert standard_name(name) == std
    assert standard_name("mixamorig1:LeftArm") == "mixamorig:LeftArm"
    assert standard_name("leftUpperLeg") == "mixamorig:LeftUpLeg"
    assert standard_name("Body") is None
    assert standard_name("Palm.L") == "mixamorig:LeftHand"
    assert motion_standard_name("Character1_LeftForeArm") == "mixamorig:LeftForeArm"
    assert motion_standard_name("lhumerus") == "mixamorig:LeftArm"
    assert motion_standard_name("rShin") == "mixamorig:RightLeg"


def test_without_fingers_is_mixamos_small_rig(skeleton):
    small = skeleton.without_fingers()
    assert small.n_bones == 22 and not small.fingers.any()
    hand = small.index("mixamorig:LeftHand")
    assert small.end_names[hand] == "mixamorig:LeftHand_End"
    assert small.names[small.parents[hand]] == "mixamorig:LeftForeArm"


def test_a_finger_named_for_the_other_side_takes_its_hand_s_side():
    # a file whose left palm holds "Thumb2.R" (the dev set's knight), listed child before parent
    names = ["Thumb2.R", "Hips", "Spine", "UpperArm.L", "Palm.L", "UpperArm.R", "Palm.R", "Thumb2.L", "Head"]
    parents = np.array([4, -1, 1, 2, 3, 2, 5, 6, 2])
    roles = sides_from_ancestors([standard_name(n) for n in names], parents)
    assert roles[0] == "mixamorig:LeftHandThumb2" and roles[7] == "mixamorig:RightHandThumb2"
    assert roles[1:7] == [standard_name(n) for n in names[1:7]] and roles[8] == "mixamorig:Head"


def test_spine_and_fingers_are_numbered_by_their_order_in_the_chain():
    """A rig with no joint named for the hips (its pelvis is "Body"), three spine joints named Abdomen, Torso, Chest,
    a left hand of metacarpals at the wrist and no hand joint (the dev set's frog), and a right hand whose fingers
    are numbered from 2 (the king)."""
    from animatable.skeleton import chains_in_order
    joints = {  # name: (parent, head)
        "Root": (None, (0, 0, 0)), "Body": ("Root", (0, 1, 0)), "UpperLeg.L": ("Body", (0.1, 0.95, 0)),
        "UpperLeg.R": ("Body", (-0.1, 0.95, 0)), "Abdomen": ("Body", (0, 1.1, 0)), "Torso": ("Abdomen", (0, 1.2, 0)),
        "Chest": ("Torso", (0, 1.3, 0)), "Neck": ("Chest", (0, 1.45, 0)), "Head": ("Neck", (0, 1.55, 0)),
        "UpperArm.L": ("Chest", (0.2, 1.4, 0)), "LowerArm.L": ("UpperArm.L", (0.45, 1.4, 0)),
        "Middle1.L": ("LowerArm.L", (0.7, 1.4, 0)), "Middle2.L": ("Middle1.L", (0.8, 1.4, 0)),
        "Middle3.L": ("Middle2.L", (0.84, 1.4, 0)), "Index1.L": ("LowerArm.L", (0.7, 1.4, 0)),
        "Index2.L": ("Index1.L", (0.8, 1.4, 0.03)), "Index3.L": ("Index2.L", (0.84, 1.4, 0.03)),
        "Thumb1.L": ("LowerArm.L", (0.7, 1.4, 0)), "Thumb2.L": ("Thumb1.L", (0.74, 1.4, 0.05)),
        "UpperArm.R": ("Chest", (-0.2, 1.4, 0)), "LowerArm.R": ("UpperArm.R", (-0.45, 1.4, 0)),
        "Hand.R": ("LowerArm.R", (-0.7, 1.4, 0)), "Index2.R": ("Hand.R", (-0.8, 1.4, 0)),
        "Index3.R": ("Index2.R", (-0.84, 1.4, 0)), "Index4.R": ("Index3.R", (-0.87, 1.4, 0)),
        "Thumb2.R": ("Hand.R", (-0.73, 1.4, 0.04)), "Thumb3.R": ("Thumb2.R", (-0.76, 1.4, 0.06))}
    names = list(joints)
    parents = np.array([-1 if p is None else names.index(p) for p, _ in joints.values()])
    heads = np.array([h for _, h in joints.values()], float)
    roles = dict(zip(names, chains_in_order(sides_from_ancestors([standard_name(n) for n in names], parents),
                                            parents, heads)))
    expect = {"Root": None, "Body": "Hips", "Abdomen": "Spine", "Torso": "Spine1", "Chest": "Spine2",
              "Middle1.L": "LeftHand", "Middle2.L": "LeftHandMiddle1", "Middle3.L": "LeftHandMiddle2",
              "Index1.L": None, "Index2.L": "LeftHandIndex1", "Index3.L": "LeftHandIndex2",   # Index1.L: a metacarpal
              "Thumb1.L": "LeftHandThumb1", "Thumb2.L": "LeftHandThumb2",
              "Index2.R": "RightHandIndex1", "Index3.R": "RightHandIndex2", "Index4.R": "RightHandIndex3",
              "Thumb2.R": "RightHandThumb2", "Thumb3.R": "RightHandThumb3"}                  # thumbs keep numbers
    for name, role in expect.items():
        assert roles[name] == (role and f"mixamorig:{role}"), name


def test_names_alone_read_the_dev_set_as_its_own_joint_maps_do():
    """The dev set ships each rig's Mixamo map (meta/<name>.json); names alone (`Rig.standard_names`, what users'
    own rigs get) agree with it on every standard bone of ten of its twelve humanoids. Left apart: the knight's
    `MiddleHand` / `Fingers` and the mech's digitigrade legs and palm joints, which no naming rule reads."""
    from conftest import shared_glob
    from animatable.data.real import joint_map, joints_by_bone
    from animatable.io import read_character
    skeleton = load_skeleton("standard")
    for path in shared_glob("characters/humanoid/*.glb"):
        if path.stem in ("quaternius_knight", "quaternius_mech_george"):
            continue
        truth = {skeleton.index(f"mixamorig:{k}"): v for k, v in joint_map(path).items()
                 if f"mixamorig:{k}" in skeleton.names}
        rig = read_character(path).rig
        read = {k: rig.names[j] for k, j in joints_by_bone(rig.standard_names(), skeleton).items()}
        assert read == truth, path.stem


def test_bare_names_drop_the_namespace_and_keep_the_order():
    s = load_skeleton("standard")
    assert len(s.bare_names) == s.n_bones and s.bare_names[s.index("mixamorig:LeftHandIndex1")] == "LeftHandIndex1"
    assert all(":" not in n and full.endswith(n) for n, full in zip(s.bare_names, s.names))
