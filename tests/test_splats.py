import numpy as np
import pytest
from plyfile import PlyData, PlyElement

from animatable.geometry.rotations import axis_angle_to_matrix, quat_to_matrix
from animatable.geometry.transforms import compose
from animatable.io import InputError, Mesh, Splats, read_character
from animatable.io.splats import posed, write_rigged_splats
from animatable.rigs import Rig


def write_splat_ply(path, n=200, seed=0, z_up=False, xyz=None):
    """A seeded random 3DGS PLY with every standard property; a tall thin cloud (a standing figure) unless
    centres ``xyz`` (n, 3) are given."""
    rng = np.random.default_rng(seed)
    xyz = rng.normal(size=(n, 3)) * [0.2, 0.8, 0.1] if xyz is None else np.asarray(xyz)
    n = len(xyz)
    if z_up:
        xyz = xyz[:, [0, 2, 1]] * [1, -1, 1]
    fields = ["x", "y", "z", "nx", "ny", "nz", "f_dc_0", "f_dc_1", "f_dc_2"] + [f"f_rest_{i}" for i in range(9)] + \
             ["opacity", "scale_0", "scale_1", "scale_2", "rot_0", "rot_1", "rot_2", "rot_3"]
    data = np.zeros(n, [(f, "f4") for f in fields])
    data["x"], data["y"], data["z"] = xyz.T
    data["opacity"] = np.linspace(-4, 4, n)                                      # sigmoid spans 0.018 .. 0.982
    for i in range(3):
        data[f"scale_{i}"] = np.log(0.01 * (i + 1))
    q = rng.normal(size=(n, 4))
    for i in range(4):
        data[f"rot_{i}"] = q[:, i]
    PlyData([PlyElement.describe(data, "vertex")]).write(str(path))
    return path


def test_splat_ply_is_told_apart_and_read(tmp_path):
    s = read_character(write_splat_ply(tmp_path / "s.ply"))
    assert isinstance(s, Splats) and s.is_gaussian and s.n_splats == 200 and s.frame.format == "splat-ply"
    assert np.allclose(np.linalg.norm(s.rotations, axis=1), 1)
    assert np.allclose(s.scales[0], [0.01, 0.02, 0.03], rtol=1e-5)
    assert np.allclose(s.opacities[[0, -1]], [1 / (1 + np.exp(4)), 1 / (1 + np.exp(-4))], rtol=1e-5)
    kept = read_character(tmp_path / "s.ply", min_opacity=0.5)
    assert kept.n_splats == 100


def test_z_up_splats_come_in_y_up_and_go_back(tmp_path):
    src = write_splat_ply(tmp_path / "z.ply", z_up=True)
    s = read_character(src)
    assert s.frame.up == "Z" and np.ptp(s.positions[:, 1]) > np.ptp(s.positions[:, 2])
    from dataclasses import replace
    rig = Rig(names=("root",), parents=np.array([-1]), bind=np.eye(4)[None], tails=np.array([[0, 1.0, 0]]),
              weights=np.ones((s.n_splats, 1), np.float32))
    ply, sidecar = write_rigged_splats(tmp_path / "out.ply", replace(s, rig=rig))
    raw = PlyData.read(str(src))["vertex"].data
    out = PlyData.read(str(ply))["vertex"].data
    for f in ("x", "y", "z", "opacity", "f_rest_3"):
        assert np.allclose(out[f], raw[f], atol=1e-6), f
    q_in = np.stack([raw[f"rot_{i}"] for i in range(4)], 1)
    q_out = np.stack([out[f"rot_{i}"] for i in range(4)], 1)
    q_in /= np.linalg.norm(q_in, axis=1, keepdims=True)
    assert np.allclose(np.abs((q_in * q_out).sum(1)), 1, atol=1e-5)
    assert (out["joint_0"] == 0).all() and np.allclose(out["weight_0"], 1)
    back = read_character(ply)
    assert back.rig is not None and back.rig.names == ("root",) and np.allclose(back.rig.tails, [[0, 1, 0]], atol=1e-6)


def test_posed_splats_follow_their_bone(tmp_path):
    s = read_character(write_splat_ply(tmp_path / "s.ply", n=20))
    rig = Rig(names=("root", "arm"), parents=np.array([-1, 0]), bind=np.stack([np.eye(4), np.eye(4)]),
              tails=np.array([[0, 1.0, 0], [1, 0, 0]]), weights=np.tile([0, 1.0], (20, 1)).astype(np.float32))
    local = np.stack([np.eye(4), compose(axis_angle_to_matrix(np.array([0, 0, np.pi / 2])))])
    moved = posed(s, rig, local)
    turn = axis_angle_to_matrix(np.array([0, 0, np.pi / 2]))
    assert np.allclose(moved.positions, s.positions @ turn.T, atol=1e-9)
    assert np.allclose(quat_to_matrix(moved.rotations), turn @ quat_to_matrix(s.rotations), atol=1e-9)


def test_plain_point_clouds(tmp_path):
    pts = np.random.default_rng(0).normal(size=(30, 3))
    data = np.zeros(30, [("x", "f4"), ("y", "f4"), ("z", "f4"), ("red", "u1"), ("green", "u1"), ("blue", "u1")])
    data["x"], data["y"], data["z"] = pts.T
    data["red"] = 255
    PlyData([PlyElement.describe(data, "vertex")]).write(str(tmp_path / "cloud.ply"))
    cloud = read_character(tmp_path / "cloud.ply")
    assert isinstance(cloud, Splats) and not cloud.is_gaussian and np.allclose(cloud.colors[:, 0], 1)
    np.savetxt(tmp_path / "cloud.xyz", pts)
    assert np.allclose(read_character(tmp_path / "cloud.xyz").positions, pts)


def test_mesh_ply_is_a_mesh(tmp_path):
    import trimesh
    trimesh.creation.box().export(tmp_path / "box.ply")
    assert isinstance(read_character(tmp_path / "box.ply"), Mesh)


def test_corrupt_splat_ply(tmp_path):
    good = write_splat_ply(tmp_path / "s.ply").read_bytes()
    (tmp_path / "cut.ply").write_bytes(good[: len(good) // 2])
    with pytest.raises(InputError, match="cut.ply: corrupt PLY"):
        read_character(tmp_path / "cut.ply")
