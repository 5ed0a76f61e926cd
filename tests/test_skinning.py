import numpy as np
import torch

from animatable.geometry import kinematics
from animatable.geometry.rotations import axis_angle_to_matrix, quat_to_matrix
from animatable.geometry.skinning import dual_quaternion_blend, linear_blend, posed_splats
from animatable.geometry.transforms import compose


def quarter_turn_z():
    return compose(axis_angle_to_matrix(np.array([0, 0, np.pi / 2])))


def test_linear_blend_quarter_turn():
    bones = np.stack([np.eye(4), quarter_turn_z()])
    x = np.array([[1.0, 0.0, 0.0]])
    assert np.allclose(linear_blend(x, np.array([[0.0, 1.0]]), bones), [[0, 1, 0]])
    assert np.allclose(linear_blend(x, np.array([[0.5, 0.5]]), bones), [[0.5, 0.5, 0]])
    t = linear_blend(torch.tensor(x, dtype=torch.float32), torch.tensor([[0.0, 1.0]]), torch.tensor(bones, dtype=torch.float32))
    assert t.dtype == torch.float32 and torch.allclose(t, torch.tensor([[0.0, 1.0, 0.0]]), atol=1e-6)


def test_dual_quaternion_blend_keeps_volume_where_lbs_collapses():
    twist = compose(axis_angle_to_matrix(np.array([np.pi, 0, 0])))              # 180 deg twist about the bone (x)
    bones = np.stack([np.eye(4), twist])
    ring = np.array([[0.0, np.cos(a), np.sin(a)] for a in np.linspace(0, 2 * np.pi, 8, endpoint=False)])
    w = np.full((8, 2), 0.5)
    lbs = linear_blend(ring, w, bones)
    dqs = dual_quaternion_blend(ring, w, bones)
    assert np.allclose(np.linalg.norm(lbs[:, 1:], axis=1), 0, atol=1e-9)      # the candy wrapper: all on the axis
    assert np.allclose(np.linalg.norm(dqs[:, 1:], axis=1), 1, atol=1e-9)      # DQS keeps the radius
    one = np.tile([0.0, 1.0], (8, 1))
    assert np.allclose(dual_quaternion_blend(ring, one, bones), linear_blend(ring, one, bones))


def test_splats_turn_with_their_bone():
    bones = np.stack([np.eye(4), compose(axis_angle_to_matrix(np.array([0, 0, np.pi / 2])), np.array([0, 0, 1.0]))])
    pts = np.array([[1.0, 0, 0], [2.0, 0, 0]])
    rot = np.tile([1.0, 0, 0, 0], (2, 1))
    w = np.array([[0.0, 1.0], [0.0, 1.0]])
    for method in ("dqs", "lbs"):
        moved, q = posed_splats(pts, rot, w, bones, method)
        assert np.allclose(moved, [[0, 1, 1], [0, 2, 1]])
        # covariance diag(4, 1, 1) along x must end up along y
        S = np.diag([4.0, 1, 1])
        R = quat_to_matrix(q[0])
        assert np.allclose(R @ S @ R.T, np.diag([1.0, 4, 1]), atol=1e-9)


def test_forward_kinematics_of_a_chain():
    parents = np.array([-1, 0, 1])
    local = np.stack([compose(axis_angle_to_matrix(np.array([0, 0, np.pi / 2]))),
                      compose(t=np.array([1.0, 0, 0])), compose(t=np.array([1.0, 0, 0]))])
    world = kinematics.global_transforms(local, parents)
    assert np.allclose(world[:, :3, 3], [[0, 0, 0], [0, 1, 0], [0, 2, 0]])
    assert np.allclose(kinematics.local_transforms(world, parents), local)
    batch = kinematics.global_transforms(np.stack([local, local]), parents)
    assert batch.shape == (2, 3, 4, 4) and np.allclose(batch[1], world)


def test_rig_deform_identity_and_rotation(capsule):
    mesh, rig = capsule
    assert np.allclose(rig.deform(mesh.vertices, rig.rest_local()), mesh.vertices)
    local = rig.rest_local().copy()
    hips = rig.index("mixamorig:Hips")
    local[hips, :3, :3] = axis_angle_to_matrix(np.array([0, np.pi / 2, 0]))    # whole body turns about the hips
    posed = rig.deform(mesh.vertices, local)
    centre = rig.heads[hips]
    expect = (mesh.vertices - centre) @ axis_angle_to_matrix(np.array([0, np.pi / 2, 0])).T + centre
    assert np.allclose(posed, expect, atol=1e-9)


def test_joints_from_weights_sit_at_the_centre_of_the_weight_boundary():
    from animatable.geometry.joints import joints_from_weights

    # a tube along x, bone 0 (root) from x=0 to 1, bone 1 from 1 to 2; weights hand over linearly around x = 1.2
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 2, 4000)
    angle = rng.uniform(0, 2 * np.pi, 4000)
    points = np.stack([x, 0.3 * np.cos(angle) + 0.5, 0.3 * np.sin(angle) - 0.2], 1)
    child = np.clip((x - 1.2) / 0.4 + 0.5, 0, 1)
    weights = np.stack([1 - child, child, np.zeros_like(x)], 1)                # bone 2 has no weight anywhere
    given = np.array([[9.0, 9, 9], [1.0, 0, 0], [5.0, 5, 5]])
    got = joints_from_weights(points, weights, np.array([-1, 0, 1]), given, np.ones(3, bool), np.ones(3))
    assert np.allclose(got[1], [1.2, 0.5, -0.2], atol=0.02)                 # on the axis, where the weights cross
    assert np.array_equal(got[[0, 2]], given[[0, 2]])                       # root and weightless bone keep theirs
    kept = joints_from_weights(points, weights, np.array([-1, 0, 1]), given, np.array([True, False, True]), np.ones(3))
    tight = joints_from_weights(points, weights, np.array([-1, 0, 1]), given, np.ones(3, bool), np.full(3, 0.2))
    assert np.array_equal(tight, given)                                     # a ring wider (0.3) than its reach: not a joint
    assert np.array_equal(kept, given)                                      # a bone not to read keeps its own


def test_nearest_blend_keeps_anchor_values_and_interpolates_between():
    from animatable.geometry.sampling import nearest_blend, spread_subset

    anchors = np.array([[0.0, 0, 0], [1, 0, 0], [5, 0, 0], [9, 0, 0]])
    values = np.eye(4, dtype=np.float32)                                   # one weight column per anchor
    points = np.array([[1.0, 0, 0], [0.5, 0, 0], [0.25, 0, 0]])
    out = nearest_blend(anchors, values, points, k=2)
    assert np.allclose(out[0], [0, 1, 0, 0])                               # on an anchor: its own value
    assert np.allclose(out[1], [0.5, 0.5, 0, 0])                           # halfway: the mean
    assert np.allclose(out[2], [0.75, 0.25, 0, 0])                         # inverse distance: 3x nearer, 3x weight
    assert np.allclose(out.sum(1), 1)
    pick = spread_subset(1000, 100)
    assert len(np.unique(pick)) == 100 and (np.diff(pick) > 0).all() and np.array_equal(pick, spread_subset(1000, 100))
    assert np.array_equal(spread_subset(50, 100), np.arange(50))


def test_proximity_weights_fall_with_distance_and_ignore_scale():
    from animatable.skinning.proximity import POWER, proximity_weights

    heads = np.array([[0.0, 0, 0], [0, 1, 0]])                          # two bones end to end up the y axis
    tails = np.array([[0.0, 1, 0], [0, 2, 0]])
    points = np.array([[0.5, 0.5, 0], [0.5, 1.5, 0], [1.0, 1.0, 0]])   # beside the first, the second, the joint
    W = proximity_weights(points, heads, tails)
    d = np.array([[0.5, np.hypot(0.5, 0.5)], [np.hypot(0.5, 0.5), 0.5], [1.0, 1.0]])
    want = d ** -POWER / (d ** -POWER).sum(1, keepdims=True)             # the closed form
    assert np.allclose(W, want, atol=1e-6)
    assert np.allclose(proximity_weights(100 * points, 100 * heads, 100 * tails), W, atol=1e-6)


def test_with_proximity_cuts_leaks_to_far_bones_but_keeps_a_sure_one():
    from animatable.skinning.proximity import with_proximity

    heads = np.array([[0.0, 0, 0], [0, 1, 0], [0, 5, 0]])
    tails = np.array([[0.0, 1, 0], [0, 2, 0], [0, 6, 0]])
    point = np.array([[0.1, 0.5, 0]])                                   # on the first bone, far from the third
    leaky = with_proximity(np.array([[0.6, 0.2, 0.2]]), point, heads, tails)
    assert leaky[0, 0] > 0.85 and leaky[0, 2] < 0.02 and np.isclose(leaky.sum(), 1)
    sure = with_proximity(np.array([[0.0, 0.0, 1.0]]), point, heads, tails)
    assert np.allclose(sure, [[0, 0, 1]])                              # the floor lets the network's only bone through


def test_segment_distances_match_the_closest_points_far_from_the_origin():
    from animatable.geometry.segments import closest_on_segments, segment_distances2

    rng = np.random.default_rng(0)
    heads = rng.uniform(-1, 1, (6, 3)) + 500.0                          # far out: float32 must keep its digits
    tails = heads + rng.uniform(-0.5, 0.5, (6, 3))
    tails[0] = heads[0]                                                 # a zero-length segment is its head
    points = rng.uniform(-2, 2, (200, 3)) + 500.0
    want = closest_on_segments(points, heads, tails)[1]
    assert np.allclose(np.sqrt(segment_distances2(points, heads, tails)), want, atol=1e-3)
