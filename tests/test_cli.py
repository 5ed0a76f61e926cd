import json

import numpy as np

from animatable.cli import main
from animatable.io import read_character
from animatable.io.gltf_export import write_glb

from conftest import ROOT, assert_valid_gltf, shared_file


def test_demo_writes_a_valid_walking_character(tmp_path, capsys):
    out = tmp_path / "demo.glb"
    assert main(["demo", "-o", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    assert_valid_gltf(out)
    rig = read_character(out).rig
    assert rig.n_joints == 52 and [c.name for c in rig.clips] == ["walk"]
    hips = rig.clips[0].translations[:, 0]
    assert np.ptp(hips[:, 2]) > 1.0                                            # it walks forward about 2 m


def test_info_describes_a_file(capsys):
    assert main(["info", str(ROOT / "samples/mannequin.glb"), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["vertices"] == 13380 and info["joints"] == 52 and info["standard_joints"] == 52
    assert info["kind"] == "mesh" and info["animations"] == []


def test_animate_in_place_with_a_bvh(tmp_path, capsule):
    mesh, rig = capsule
    src = write_glb(tmp_path / "rigged.glb", mesh, rig)
    out = tmp_path / "kick.glb"
    motion = shared_file("motions", "mass_kick.bvh")
    assert main(["animate", str(src), "--motion", str(motion), "-o", str(out), "--in-place"]) == 0
    assert_valid_gltf(out)
    clip = read_character(out).rig.clips[0]
    assert clip.name == "mass_kick" and np.allclose(clip.translations[:, 0, [0, 2]], rig.heads[0, [0, 2]], atol=1e-6)


def test_animate_a_real_character_with_its_own_rig(tmp_path):
    src = shared_file("characters", "humanoid", "m2m_human_male.glb")
    out = tmp_path / "male_walk.glb"
    assert main(["animate", str(src), "--motion", "walk", "-o", str(out)]) == 0
    assert_valid_gltf(out)
    back = read_character(out)
    assert back.n_verts == read_character(src).n_verts and len(back.rig.clips) == 1


def test_preview_png(tmp_path):
    out = tmp_path / "p.png"
    assert main(["preview", str(ROOT / "samples/mannequin.glb"), "-o", str(out), "--motion", "walk", "--frames", "3"]) == 0
    from PIL import Image
    image = np.asarray(Image.open(out).convert("L"))
    assert image.shape[1] > 3 * 150 and (image < 200).mean() > 0.02             # three figures were drawn


def test_rig_shows_its_stages_unless_quiet(tmp_path, capsys):
    sample = ROOT / "samples" / "mannequin.glb"
    assert main(["rig", str(sample), "-o", str(tmp_path / "a.glb")]) == 0
    err = capsys.readouterr().err
    assert "7/7" in err and all(stage in err for stage in ("read", "network", "unpose", "write", "done"))
    assert main(["rig", str(sample), "-o", str(tmp_path / "b.glb"), "-q"]) == 0
    assert "stage" not in capsys.readouterr().err
