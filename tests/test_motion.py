import numpy as np
import pytest

from animatable.data.motions import walk_cycle
from animatable.geometry import kinematics
from animatable.geometry.rotations import axis_angle_to_matrix, matrix_to_quat
from animatable.io import InputError
from animatable.io.bvh import read_bvh, write_bvh
from animatable.motion import Motion, retarget
from animatable.rigs import rig_from_bones

from conftest import shared_glob

TINY = """HIERARCHY
ROOT Hips
{
  OFFSET 0 100 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT LeftUpLeg
  {
    OFFSET 10 0 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -50 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
0 100 0 0 0 0 0 0 0
5 100 0 90 0 0 0 0 0
"""


def test_tiny_bvh_known_answer(tmp_path):
    path = tmp_path / "tiny.bvh"
    path.write_text(TINY)
    m = read_bvh(path)
    assert m.names == ("Hips", "LeftUpLeg") and m.parents.tolist() == [-1, 0] and m.fps == 2.0
    assert np.allclose(m.end_offsets[1], [0, -50, 0])
    world = m.world()[..., :3, 3]
    assert np.allclose(world[0], [[0, 100, 0], [10, 100, 0]])
    assert np.allclose(world[1], [[5, 100, 0], [5, 110, 0]])                    # +90 deg about z turns +x onto +y


def test_bvh_write_read_round_trip(tmp_path):
    motion = walk_cycle()
    back = read_bvh(write_bvh(tmp_path / "walk.bvh", motion))
    assert back.names == motion.names and back.n_frames == motion.n_frames and back.fps == pytest.approx(motion.fps, rel=1e-5)
    assert np.allclose(back.world()[..., :3, 3], motion.world()[..., :3, 3], atol=1e-4)


@pytest.mark.parametrize("text, message", [("nothing here", "not a BVH"), (TINY.replace("Frames: 2", "Frames: 9"), "expected 9"),
                                            (TINY.replace("}\nMOTION", "MOTION"), "unbalanced"),
                                            (TINY.replace("0 100 0 0 0 0 0 0 0", "0 x 0 0 0 0 0 0 0"), "non-numeric")])
def test_malformed_bvh(tmp_path, text, message):
    path = tmp_path / "bad.bvh"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        read_bvh(path)


def motion_of(rig, rotations, root_shift):
    """A Motion on the rig's own skeleton: local rotations (T, K, 3, 3), root offset (T, 3)."""
    offsets = rig.rest_local()[:, :3, 3]
    T = len(rotations)
    trans = np.tile(offsets, (T, 1, 1))
    trans[:, 0] += root_shift
    return Motion(names=rig.names, parents=rig.parents, offsets=offsets, rotations=matrix_to_quat(rotations),
                  translations=trans, fps=30.0)


def upper_body_turns(rig, T=5):
    R = np.tile(np.eye(3), (T, rig.n_joints, 1, 1))
    for k, name in enumerate(rig.names):
        if "Arm" in name or "Spine" in name or "Head" in name:
            R[:, k] = axis_angle_to_matrix(np.linspace(0, 0.8, T)[:, None] * np.array([0.3, 0.5, -0.4]))
    return R


def test_retarget_onto_the_same_skeleton_reproduces_the_motion(capsule):
    _, rig = capsule
    T = 5
    shift = np.c_[np.linspace(0, 1, T), np.zeros(T), np.linspace(0, 0.5, T)]
    motion = motion_of(rig, upper_body_turns(rig, T), shift)
    clip = retarget(motion, rig)
    got = kinematics.global_transforms(clip.local_matrices(), rig.parents)[..., :3, 3]
    assert np.allclose(got, motion.world()[..., :3, 3], atol=1e-9)
    still = retarget(motion, rig, in_place=True)
    hips = kinematics.global_transforms(still.local_matrices(), rig.parents)[:, 0, :3, 3]
    assert np.allclose(hips, rig.heads[0], atol=1e-9)


def test_retarget_aligns_rest_poses(skeleton):
    """An A-pose rig playing a T-pose motion: every arm bone points where the motion's arm bone points."""
    heads, tails = skeleton.heads.copy(), skeleton.tails.copy()
    down = axis_angle_to_matrix(np.array([0, 0, -0.7]))
    sh = skeleton.index("mixamorig:LeftArm")
    arm = skeleton.subtree(sh)
    pivot = heads[sh]
    heads[arm] = (heads[arm] - pivot) @ down.T + pivot
    tails[arm] = (tails[arm] - pivot) @ down.T + pivot
    rig = rig_from_bones(skeleton, heads, tails, np.eye(skeleton.n_bones)[np.zeros(4, int)])
    motion = walk_cycle(skeleton)
    clip = retarget(motion, rig, in_place=True)
    rig_world = kinematics.global_transforms(clip.local_matrices(), rig.parents)[..., :3, 3]
    mot_world = motion.world()[..., :3, 3]
    for a, b in (("LeftArm", "LeftForeArm"), ("LeftForeArm", "LeftHand"), ("RightArm", "RightForeArm")):
        i, j = skeleton.index(f"mixamorig:{a}"), skeleton.index(f"mixamorig:{b}")
        d_rig = rig_world[:, j] - rig_world[:, i]
        d_mot = mot_world[:, j] - mot_world[:, i]
        cos = (d_rig * d_mot).sum(1) / np.linalg.norm(d_rig, axis=1) / np.linalg.norm(d_mot, axis=1)
        assert cos.min() > 0.9999, (a, cos.min())


def test_retarget_refuses_unrelated_skeletons(capsule):
    _, rig = capsule
    motion = Motion(names=("a", "b"), parents=np.array([-1, 0]), offsets=np.zeros((2, 3)),
                    rotations=np.tile([1.0, 0, 0, 0], (3, 2, 1)), translations=np.zeros((3, 2, 3)), fps=30)
    with pytest.raises(ValueError, match="share only 0"):
        retarget(motion, rig)


def test_every_dev_set_motion_retargets_onto_the_sample(capsule):
    _, rig = capsule
    for path in shared_glob("motions/*.bvh"):
        motion = read_bvh(path)
        clip = retarget(motion, rig)
        assert clip.n_frames == motion.n_frames and np.isfinite(clip.rotations).all(), path.name
        hips = kinematics.global_transforms(clip.local_matrices(), rig.parents)[:, 0, :3, 3]
        assert hips[:, 1].min() > 0.2 * rig.heads[0, 1] or "backflip" in path.name or "sitting" in path.name, path.name


def test_builtin_library_lists_and_plays_on_the_sample(capsys):
    from animatable.cli import main
    from animatable.data.motions import DESCRIPTIONS, builtin_motion
    from animatable.io import read_character
    from conftest import ROOT

    assert main(["motions"]) == 0
    listed = [line.split()[0] for line in capsys.readouterr().out.splitlines()]
    assert listed == list(DESCRIPTIONS) and {"walk", "run", "idle", "jump", "wave", "dance"} <= set(listed)
    rig = read_character(ROOT / "samples/mannequin.glb").rig
    for name in listed:
        clip = retarget(builtin_motion(name), rig)
        assert clip.n_frames > 5 and np.isfinite(clip.rotations).all(), name
        world = rig.skinning_transforms(clip.local_matrices())                # (T, K, 4, 4)
        assert np.ptp(world[:, :, :3, :3], axis=0).max() > 0.1, name          # something moves
