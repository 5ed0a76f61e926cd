"""A character standing on a base: the base is found (`geometry.pedestal`), left out of what the network reads, and
bound to a joint of its own in the written file, which no motion moves."""

import json
from pathlib import Path

import numpy as np
import pytest
import trimesh

from animatable.cli import main, stance_note
from animatable.geometry.pedestal import TOP_AREA, pedestal
from animatable.io import read_character
from conftest import SHARED, assert_valid_gltf, disc, sample_on_a_disc, shared_glob

SAMPLE = Path(__file__).resolve().parent.parent / "samples" / "mannequin.glb"


def box(size, centre) -> trimesh.Trimesh:
    return trimesh.creation.box(size).apply_translation(centre)


def joined(*meshes: trimesh.Trimesh) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Vertices, faces and each mesh's vertex rows of meshes put together as separate pieces."""
    v, f, rows, n = [], [], [], 0
    for m in meshes:
        v.append(m.vertices), f.append(m.faces + n), rows.append(np.arange(n, n + len(m.vertices)))
        n += len(m.vertices)
    return np.vstack(v), np.vstack(f), rows


def figure_boxes(foot=(0.12, 0.05, 0.25), apart: float = 0.3) -> list[trimesh.Trimesh]:
    """A box figure about 1.8 tall: two flat-topped feet (width, height, depth) ``apart``, legs, a torso, a head."""
    w, top, d = foot
    return [box([w, top, d], [x, top / 2, 0.04]) for x in (-apart / 2, apart / 2)] + \
           [box([0.1, 0.8, 0.1], [x, top + 0.4, 0]) for x in (-0.15, 0.15)] + \
           [box([0.45, 0.7, 0.25], [0, top + 1.15, 0]), box([0.25, 0.25, 0.25], [0, top + 1.63, 0])]


def test_a_disc_or_a_ground_quad_is_found_whole_and_nothing_of_the_figure_with_it():
    for base in (disc(0.6, 0.1, 0.0), disc(0.6, 0.1, 0.02),                 # on it, and with the feet sunk in
                 trimesh.Trimesh([[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]], [[0, 2, 1], [0, 3, 2]])):
        v, f, rows = joined(*figure_boxes(), base)
        found = pedestal(v, f)
        assert found[rows[-1]].all() and found.sum() == len(rows[-1])


def test_no_base_on_flat_topped_feet_or_a_plain_figure():
    v, f, _ = joined(*figure_boxes(foot=(0.25, 0.12, 0.45), apart=0.4))   # big flat-topped feet, a gap between them
    height = np.ptp(v[:, 1])
    assert 2 * 0.25 * 0.45 > TOP_AREA * height ** 2                          # wide enough for a base's top ...
    assert not pedestal(v, f).any()                                         # ... but not under the body's middle
    v, f, _ = joined(box([0.5, 1.0, 0.4], [0, 0.5, 0]))    # a plain box: its top is the top, not near the bottom
    assert not pedestal(v, f).any()


def test_a_base_fused_with_the_figure_gives_up_only_what_lies_at_or_under_its_top():
    slab = trimesh.creation.box([1.2, 0.1, 1.2]).subdivide().subdivide()     # its top has vertices 0.3 apart
    slab.apply_translation([0, -0.05, 0])
    post = box([0.6, 1.6, 0.6], [0, 0.8, 0])                               # its bottom corners on four of them
    v, f, rows = joined(slab, post)
    assert (np.abs(v[rows[1]][:, None] - slab.vertices[None]).sum(2) < 1e-12).any(1).sum() == 4  # one surface
    found = pedestal(v, f)
    assert found[rows[0]].all()
    assert not found[rows[1]].any()                                        # the post's own vertices stay its own


@pytest.fixture(scope="module")
def on_a_disc(tmp_path_factory):
    """The sample character on a disc, rigged by the CLI: input, output, report."""
    folder = tmp_path_factory.mktemp("pedestal")
    src = sample_on_a_disc(folder / "on_a_disc.glb")
    out = folder / "rigged.glb"
    assert main(["rig", str(src), "-o", str(out), "--report", str(folder / "report.json")]) == 0
    return src, out, json.loads((folder / "report.json").read_text())


def test_a_character_on_a_base_rigs_as_it_would_without_it(on_a_disc, tmp_path):
    src, out, report = on_a_disc
    assert_valid_gltf(out)
    plain = tmp_path / "plain.json"
    assert main(["rig", str(SAMPLE), "-o", str(tmp_path / "plain.glb"), "--report", str(plain)]) == 0
    heads = lambda r: np.array([b["head"] for b in r["bones"]])
    expected = json.loads(plain.read_text())
    height = np.ptp(read_character(SAMPLE).vertices[:, 1])
    assert np.abs(heads(report) - heads(expected)).max() < 1e-6 * height      # the network read the same samples
    got, given = read_character(out), read_character(src)
    base = pedestal(given.vertices, given.faces)
    assert report["pedestal"] == base.sum() > 0 and report["vertices"] == given.n_verts
    rig = got.rig
    assert np.allclose(rig.weights[base, -1], 1) and rig.names[-1] == "base" and rig.parents[-1] == -1
    assert not rig.weights[~base, -1].any() and rig.names[0] == "mixamorig:Hips"    # a joint of its own
    opened = rig.deform(got.vertices, rig.default_local())
    assert np.abs(opened - given.vertices).max() < 1e-5 * height              # the file opens as the input stood
    assert stance_note(report) == f'; its base ({base.sum()} vertices) bound to a joint of its own, "base", that no motion moves'
    walked = tmp_path / "walk.glb"
    assert main(["rig", str(src), "-o", str(walked), "--motion", "walk"]) == 0
    assert_valid_gltf(walked)
    moving = read_character(walked)
    clip = moving.rig.clips[0]
    frames = moving.rig.deform(moving.vertices, clip.local_matrices()[:: max(1, clip.n_frames // 8)])  # (T, V, 3)
    assert np.abs(frames[:, base] - given.vertices[base]).max() < 1e-5 * height    # it stays where it stood
    assert np.ptp(frames[:, ~base, 1], axis=0).max() > 0.02 * height                # while the character walks


def test_no_character_of_the_dev_set_has_a_base():
    paths = shared_glob("characters/*/*.glb")
    assert len(paths) == 19
    for path in paths:
        m = read_character(path)
        assert not pedestal(m.vertices, m.faces).any(), path.name


def test_splats_on_the_ground_rig_as_the_figure_alone_with_the_ground_on_a_joint_of_its_own():
    from animatable.geometry.sampling import sample_surface
    from animatable.io import Frame, Splats
    from animatable.predict import ORIENTERS, Predictor
    from animatable.rigging import rig_character

    rng = np.random.default_rng(0)
    sample = read_character(SAMPLE)
    figure, _, _ = sample_surface(sample.vertices, sample.faces, 6000, rng)
    height, floor = np.ptp(figure[:, 1]), figure[:, 1].min()
    ground = np.c_[rng.uniform(-1, 1, (3000, 2)) * height, rng.normal(floor, 0.004 * height, 3000)][:, [0, 2, 1]]
    rotations = rng.normal(size=(9000, 4))
    splats = Splats(np.vstack([figure, ground]), Frame("capture.ply", "splat-ply"),
                    rotations=rotations / np.linalg.norm(rotations, axis=1, keepdims=True))
    base = np.r_[np.zeros(6000, bool), np.ones(3000, bool)]
    predictor = Predictor.load(orienter=ORIENTERS["standard"])
    alone = rig_character(splats.subset(~base), predictor)
    rigged = rig_character(splats, predictor)
    found = rigged.weights[:, -1] == 1
    assert rigged.report["pedestal"] >= 0.9 * 3000 and not found[~base & (splats.positions[:, 1] > floor + 0.06 * height)].any()
    assert np.abs(rigged.posed_points() - splats.positions).max() < 1e-5 * height   # opens as the capture stood
    err = np.linalg.norm(rigged.posed_heads()[:-1] - alone.posed_heads(), axis=1)
    assert np.median(err) < 0.01 * height and err.max() < 0.04 * height            # as rigged without the ground


def test_a_floor_wider_than_the_figure_is_tall_does_not_turn_a_file_z_up(tmp_path):
    """STL and PLY carry no up axis, and the extents rule (taller along Z than Y: Z-up) reads a figure standing on a
    floor wider than it is tall as lying (and one in a Z-up file as standing in Y); the floor says which way is up."""
    from animatable.geometry.sampling import sample_surface
    from test_splats import write_splat_ply

    rng = np.random.default_rng(1)
    sample = read_character(SAMPLE)
    figure, _, _ = sample_surface(sample.vertices, sample.faces, 8000, rng)
    height, floor = np.ptp(figure[:, 1]), figure[:, 1].min()
    ground = np.c_[rng.uniform(-0.8, 0.8, 4000) * height, rng.normal(floor, 0.003 * height, 4000),
                   rng.uniform(-0.8, 0.8, 4000) * height]
    on_a_floor = np.vstack([figure, ground])
    assert read_character(write_splat_ply(tmp_path / "on_a_floor.ply", xyz=on_a_floor)).frame.up == "Y"
    assert read_character(write_splat_ply(tmp_path / "z.ply", xyz=on_a_floor, z_up=True)).frame.up == "Z"  # either way
    out = tmp_path / "rigged.ply"
    assert main(["rig", str(tmp_path / "on_a_floor.ply"), "-o", str(out), "--report", str(tmp_path / "r.json")]) == 0
    assert json.loads((tmp_path / "r.json").read_text())["pedestal"] >= 3800
    v, f, _ = joined(*figure_boxes(), trimesh.Trimesh([[-2, 0, -2], [2, 0, -2], [2, 0, 2], [-2, 0, 2]], [[0, 2, 1], [0, 3, 2]]))
    stl = tmp_path / "on_a_quad.stl"
    trimesh.Trimesh(v, f, process=False).export(stl)
    assert read_character(stl).frame.up == "Y"


def test_a_figure_lying_down_or_upside_down_has_no_base():
    """Its back, front or flat head-top must not read as a floor: none of the 23 other quarter turns of the sample
    (and of the dev set's humanoids, where present) has a base, as a mesh or as points."""
    from scipy.spatial.transform import Rotation

    from animatable.geometry.pedestal import point_pedestal
    from animatable.geometry.sampling import sample_surface

    paths = [SAMPLE] + sorted(SHARED.glob("characters/humanoid/*.glb"))     # none where the dev set is absent
    turns = [R for R in Rotation.create_group("O").as_matrix() if not np.allclose(R, np.eye(3))]
    for path in paths:
        m = read_character(path)
        points = sample_surface(m.vertices, m.faces, 20000, np.random.default_rng(0))[0]
        for R in turns:
            assert not pedestal(m.vertices @ R.T, m.faces).any(), (path.name, R.round())
            assert not point_pedestal(points @ R.T).any(), (path.name, R.round())
