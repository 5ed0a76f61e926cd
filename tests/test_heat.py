import numpy as np
import trimesh

from animatable.cli import main
from animatable.io import read_character
from animatable.io.gltf_export import write_glb
from animatable.skinning.heat import HeatOptions, heat_weights, pruned

from conftest import assert_valid_gltf, shared_glob

HEADS = np.array([[0.0, 0, 0], [1.0, 0, 0]])
TAILS = np.array([[1.0, 0, 0], [2.0, 0, 0]])


def tube(radius=0.2, x0=0.0, x1=2.0, sections=16, rings=41):
    """An open cylinder along +X: ``rings`` rings of ``sections`` vertices, exactly mirror-symmetric."""
    x = np.linspace(x0, x1, rings)
    a = np.linspace(0, 2 * np.pi, sections, endpoint=False)
    v = np.stack(np.broadcast_arrays(x[:, None], radius * np.cos(a)[None], radius * np.sin(a)[None]), -1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(rings - 1), np.arange(sections), indexing="ij")
    p, q = i * sections + j, i * sections + (j + 1) % sections
    f = np.concatenate([np.stack([p, q, p + sections], -1), np.stack([q, q + sections, p + sections], -1)]).reshape(-1, 3)
    return v, f


def check_weights(W, K):
    assert W.shape[1] == K and np.isfinite(W).all() and (W >= 0).all()
    assert np.allclose(W.sum(1), 1, atol=1e-5)


def test_two_bone_cylinder_blends_smoothly_and_symmetrically():
    v, f = tube()
    W = heat_weights(v, f, HEADS, TAILS).weights
    check_weights(W, 2)
    x = v[:, 0]
    assert W[x < 0.3, 0].min() > 0.95 and W[x > 1.7, 1].min() > 0.95         # each end belongs to its bone
    mid = np.abs(x - 1) < 0.03
    assert np.allclose(W[mid, 0], 0.5, atol=0.08)                              # the joint is shared evenly
    ring_mean = np.array([W[np.abs(x - c) < 0.03, 1].mean() for c in np.linspace(0.1, 1.9, 19)])
    assert (np.diff(ring_mean) >= -1e-6).all()                                 # monotone along the limb: smooth, no bumps
    again = heat_weights(v, f, HEADS, TAILS).weights
    assert np.array_equal(W, again)                                            # deterministic


def test_symmetric_option_gives_mirror_weights():
    v, f = tube(x0=-1.0, x1=1.0)
    heads, tails = np.array([[0.0, 0, 0], [0.0, 0, 0]]), np.array([[-1.0, 0, 0], [1.0, 0, 0]])
    W = heat_weights(v, f, heads, tails, mirror=np.array([1, 0]), options=HeatOptions(symmetric=True)).weights
    from scipy.spatial import cKDTree
    dist, mirror = cKDTree(v).query(v * [-1, 1, 1])
    assert dist.max() < 1e-9
    assert np.allclose(W[mirror][:, ::-1], W, atol=1e-5)


def test_separate_shell_takes_weights_from_the_body_beneath():
    body_v, body_f = tube()
    shell_v, shell_f = tube(radius=0.25, x0=0.6, x1=1.4)                       # a sleeve over the elbow, not connected
    v = np.vstack([body_v, shell_v])
    f = np.vstack([body_f, shell_f + len(body_v)])
    W = heat_weights(v, f, HEADS, TAILS).weights
    check_weights(W, 2)
    shell = np.arange(len(body_v), len(v))
    x = v[shell, 0]
    assert W[shell][x < 0.7, 0].mean() > 0.8 and W[shell][x > 1.3, 1].mean() > 0.8
    assert np.allclose(W[shell][np.abs(x - 1) < 0.03, 0], 0.5, atol=0.15)


def test_point_cloud_weights_match_the_mesh_solution():
    v, f = tube()
    mesh_W = heat_weights(v, f, HEADS, TAILS).weights
    cloud_W = heat_weights(v, None, HEADS, TAILS).weights
    check_weights(cloud_W, 2)
    assert np.abs(cloud_W - mesh_W).mean() < 0.05


def test_large_inputs_are_solved_on_samples_and_transferred():
    v, f = tube()
    direct = heat_weights(v, f, HEADS, TAILS).weights
    proxy = heat_weights(v, f, HEADS, TAILS, options=HeatOptions(max_points=400)).weights
    check_weights(proxy, 2)
    assert np.abs(proxy - direct).mean() < 0.05


def test_bad_skeletons_warn_but_never_give_nan():
    v, f = tube()
    far = heat_weights(v, f, HEADS + [0, 5, 0], TAILS + [0, 5, 0])             # skeleton above the mesh
    check_weights(far.weights, 2)
    assert any("outside the surface" in w for w in far.warnings)
    zero = heat_weights(v, f, np.array([[0.0, 0, 0], [1.0, 0, 0]]), np.array([[1.0, 0, 0], [1.0, 0, 0]]))
    check_weights(zero.weights, 2)
    assert any("zero length" in w for w in zero.warnings)
    box = trimesh.creation.box(extents=[0.1, 0.1, 0.1])
    vv = np.vstack([v, box.vertices + [1, 3, 0]])                              # a floating part nothing reaches
    ff = np.vstack([f, box.faces + len(v)])
    lonely = heat_weights(vv, ff, HEADS, TAILS)
    check_weights(lonely.weights, 2)
    assert lonely.warnings


def test_inactive_bones_get_no_weight_and_prune_keeps_k():
    v, f = tube()
    W = heat_weights(v, f, np.vstack([HEADS, [[2.0, 0, 0]]]), np.vstack([TAILS, [[2.2, 0, 0]]]),
                     active=np.array([True, True, False])).weights
    assert (W[:, 2] == 0).all()
    P = pruned(np.array([[0.1, 0.2, 0.3, 0.15, 0.25]]), 2)
    assert np.allclose(P, [[0, 0, 0.3 / 0.55, 0, 0.25 / 0.55]])


def test_skin_cli_on_mesh_multipart_and_splats(tmp_path, capsule):
    mesh, rig = capsule                                                        # 52 separate tubes, one per bone
    src = write_glb(tmp_path / "capsule.glb", mesh)
    out = tmp_path / "skinned.glb"
    assert main(["skin", str(src), "--skeleton", "standard", "-o", str(out)]) == 0
    assert_valid_gltf(out)
    got = read_character(out).rig
    part = np.concatenate([[k] * p.n_verts for k, p in enumerate(mesh.parts)])  # tube k surrounds bone k
    dominant = got.weights.argmax(1)
    near = (dominant == part) | (dominant == rig.parents[part]) | (rig.parents[dominant] == part)
    assert near.mean() > 0.9                                   # tube vertices (all at tube ends) follow their bone or its neighbour
    from test_splats import write_splat_ply
    splats = write_splat_ply(tmp_path / "s.ply")
    bones = write_glb(tmp_path / "bones.glb", mesh, rig)
    assert main(["skin", str(splats), "--skeleton", str(bones), "-o", str(tmp_path / "rigged.ply"), "--influences", "4"]) == 0
    back = read_character(tmp_path / "rigged.ply")
    assert back.rig is not None and back.rig.n_joints == 52
    assert np.allclose(back.rig.weights.sum(1), 1, atol=1e-5)
    assert main(["skin", str(src), "--skeleton", "standard", "--off", "nope", "-o", str(tmp_path / "x.glb")]) == 2


def test_real_characters_skin_without_nan():
    for path in shared_glob("characters/humanoid/*.glb"):
        mesh = read_character(path)
        rig = mesh.rig
        active = rig.weights.sum(0) > 0
        W = heat_weights(mesh.vertices, mesh.faces, rig.heads, rig.tails, active=active).weights
        check_weights(W, rig.n_joints)
        from animatable.eval.metrics import weight_error
        assert weight_error(W, rig.weights) < 0.6, path.name


def test_facing_distances_lengthen_bones_the_surface_turns_from():
    from animatable.skinning.heat import facing_distances

    points = np.array([[0.0, 1.0, 0.0]])
    closest = np.zeros((1, 3, 3))                                           # three bones, all nearest at the origin
    normals = np.array([[0.0, 1.0, 0.0]])                                   # facing straight away from them
    dist = np.array([[1.0, 1.0, np.inf]])
    closest[0, 1] = [1.0, 1.0, 0.0]                                         # bone 1 lies beside the point
    dist[0, 1] = 1.0
    got = facing_distances(points, normals, closest, dist)
    assert np.allclose(got[0, :2], [1 / (0.5 * 2.001), 1 / (0.5 * 1.001)]) and np.isinf(got[0, 2])


def test_a_point_outside_a_finger_moves_to_its_middle():
    from animatable.geometry.inside import centred_inside

    finger = trimesh.creation.box((1.0, 0.1, 0.1))                        # along x, 0.1 thick
    probes = np.array([[0.2, 0.08, 0.0], [-0.3, 0.0, -0.2], [0.1, 0.01, 0.02]])
    moved, out = centred_inside(finger.vertices, finger.faces, probes, depth=0.3, steps=300)
    assert out.tolist() == [True, True, False]
    assert np.allclose(moved[0], [0.2, 0.0, 0.0], atol=1e-3) and np.allclose(moved[1], [-0.3, 0.0, 0.0], atol=1e-3)
    assert np.array_equal(moved[2], probes[2])                             # inside already: left alone


def test_inside_mesh_agrees_with_a_sphere():
    from animatable.geometry.inside import inside_mesh

    sphere = trimesh.creation.icosphere(3)
    rng = np.random.default_rng(0)
    probes = rng.normal(size=(400, 3))
    probes *= (rng.uniform(0, 0.9, 400) + (rng.random(400) < 0.5) * 1.15)[:, None] / np.linalg.norm(probes, axis=1, keepdims=True)
    assert (inside_mesh(sphere.vertices, sphere.faces, probes) == (np.linalg.norm(probes, axis=1) < 1)).all()
    # overlapping parts (ray parity reads their shared volume as outside) and faces pointing inwards
    both = trimesh.util.concatenate([sphere, sphere.copy().apply_translation([1.0, 0, 0])])
    assert inside_mesh(both.vertices, both.faces, np.array([[0.5, 0, 0], [-0.5, 0, 0], [2.5, 0, 0]])).tolist() == [True, True, False]
    assert (inside_mesh(sphere.vertices, sphere.faces[:, ::-1], probes) == (np.linalg.norm(probes, axis=1) < 1)).all()


def test_inside_tests_take_a_mesh_without_faces():
    from animatable.geometry.inside import centred_inside, inside_mesh

    probes = np.zeros((2, 3))
    assert not inside_mesh(np.zeros((0, 3)), np.zeros((0, 3), int), probes).any()
    moved, out = centred_inside(np.zeros((0, 3)), np.zeros((0, 3), int), probes, depth=0.1)
    assert np.array_equal(moved, probes) and not out.any()


def test_a_clustered_stand_in_keeps_the_mesh_inside():
    from animatable.geometry.clusters import clustered
    from animatable.geometry.inside import inside_mesh

    sphere = trimesh.creation.icosphere(5)                                 # 20,480 faces
    points, faces = clustered(sphere.vertices, sphere.faces, 2_000)
    assert 1_000 < len(faces) <= 2_000
    rng = np.random.default_rng(1)
    probes = rng.normal(size=(300, 3))
    probes *= (rng.uniform(0, 0.85, 300) + (rng.random(300) < 0.5) * 1.3)[:, None] / np.linalg.norm(probes, axis=1, keepdims=True)
    assert (inside_mesh(points, faces, probes) == (np.linalg.norm(probes, axis=1) < 1)).all()
