import numpy as np
import torch
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from animatable.geometry.dual_quaternions import dq_apply, dq_from_matrix, dq_multiply, dq_normalize, dq_to_matrix
from animatable.geometry.rotations import (axis_angle_to_matrix, euler_to_matrix, matrix_to_axis_angle, matrix_to_quat,
                                           matrix_to_sixd, nearest_rotation, quat_multiply, quat_rotate, quat_slerp,
                                           quat_to_matrix, rotation_between, sixd_to_matrix)
from animatable.geometry.transforms import apply, compose, rigid_inverse

vec3 = arrays(np.float64, (6, 3), elements=st.floats(-3, 3, allow_nan=False))
quats = arrays(np.float64, (6, 4), elements=st.floats(-1, 1, allow_nan=False)).filter(lambda q: (np.linalg.norm(q, axis=1) > 0.1).all())


def is_rotation(R):
    return np.allclose(R @ np.swapaxes(R, -1, -2), np.eye(3), atol=1e-9) and np.allclose(np.linalg.det(R), 1)


def test_known_answers():
    quarter_z = np.array([np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)])          # +90 deg about z
    assert np.allclose(quat_to_matrix(quarter_z) @ [1, 0, 0], [0, 1, 0])
    assert np.allclose(axis_angle_to_matrix(np.array([0, 0, np.pi / 2])), quat_to_matrix(quarter_z))
    # BVH "Zrotation Xrotation Yrotation" 90, 0, 0 turns x onto y; intrinsic order: R = Rz Rx Ry
    R = euler_to_matrix(np.radians([90.0, 90.0, 0.0]), "ZXY")
    assert np.allclose(R, quat_to_matrix(quarter_z) @ axis_angle_to_matrix(np.array([np.pi / 2, 0, 0])))
    assert np.allclose(rotation_between(np.array([0, 0, 2.0]), np.array([0, 3.0, 0])) @ [0, 0, 1], [0, 1, 0])
    assert np.allclose(rotation_between(np.array([1.0, 0, 0]), np.array([-1.0, 0, 0])) @ [1, 0, 0], [-1, 0, 0])


@settings(max_examples=60, deadline=None)
@given(quats)
def test_quaternion_matrix_round_trip(q):
    R = quat_to_matrix(q)
    assert is_rotation(R)
    back = matrix_to_quat(R)
    assert np.allclose(np.abs((back * q / np.linalg.norm(q, axis=1, keepdims=True)).sum(1)), 1, atol=1e-9)  # q ~ +-back
    assert np.allclose(quat_to_matrix(back), R, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(vec3)
def test_axis_angle_sixd_round_trips(aa):
    aa = aa * np.minimum(1, 3.1 / np.maximum(np.linalg.norm(aa, axis=1, keepdims=True), 1e-12))  # angles below pi
    R = axis_angle_to_matrix(aa)
    assert is_rotation(R)
    assert np.allclose(matrix_to_axis_angle(R), aa, atol=1e-7)
    assert np.allclose(sixd_to_matrix(matrix_to_sixd(R)), R, atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(quats, quats, vec3)
def test_quaternion_product_is_matrix_product(a, b, v):
    a, b = a / np.linalg.norm(a, axis=1, keepdims=True), b / np.linalg.norm(b, axis=1, keepdims=True)
    assert np.allclose(quat_to_matrix(quat_multiply(a, b)), quat_to_matrix(a) @ quat_to_matrix(b), atol=1e-9)
    assert np.allclose(quat_rotate(a, v), (quat_to_matrix(a) @ v[..., None])[..., 0], atol=1e-9)


@settings(max_examples=40, deadline=None)
@given(quats, vec3, quats, vec3, vec3)
def test_dual_quaternions_compose_like_matrices(qa, ta, qb, tb, p):
    A, B = compose(quat_to_matrix(qa), ta), compose(quat_to_matrix(qb), tb)
    assert np.allclose(dq_to_matrix(dq_from_matrix(A)), A, atol=1e-9)
    assert np.allclose(dq_to_matrix(dq_multiply(dq_from_matrix(A), dq_from_matrix(B))), A @ B, atol=1e-8)
    assert np.allclose(dq_apply(dq_from_matrix(A), p), apply(A, p[:, None])[:, 0], atol=1e-9)
    assert np.allclose(dq_normalize(2.5 * dq_from_matrix(A)), dq_from_matrix(A), atol=1e-9)
    assert np.allclose(rigid_inverse(A) @ A, np.eye(4), atol=1e-9)


def test_torch_and_numpy_agree_and_keep_dtype():
    aa = np.random.default_rng(0).normal(size=(4, 3))
    R_np = axis_angle_to_matrix(aa)
    R_t = axis_angle_to_matrix(torch.tensor(aa, dtype=torch.float32))
    assert isinstance(R_np, np.ndarray) and R_t.dtype == torch.float32
    assert np.allclose(R_t.numpy(), R_np, atol=1e-6)


def test_slerp_and_nearest_rotation():
    a = np.array([1.0, 0, 0, 0])
    b = np.array([np.cos(np.pi / 4), 0, np.sin(np.pi / 4), 0])                  # 90 deg about y
    mid = quat_slerp(a, b, np.array(0.5))
    assert np.allclose(matrix_to_axis_angle(quat_to_matrix(mid)), [0, np.pi / 4, 0])
    assert np.allclose(quat_slerp(a, -b, np.array(1.0)), -b) or np.allclose(quat_slerp(a, -b, np.array(1.0)), b)
    R = axis_angle_to_matrix(np.array([0.3, -0.2, 0.5]))
    assert np.allclose(nearest_rotation(R * 2.0), R)
