import io
from pathlib import Path

import numpy as np
import pygltflib
import pytest
import trimesh
from PIL import Image

from animatable.data.motions import walk_cycle
from animatable.io import read_character
from animatable.io.gltf_export import glb_bytes, write_glb
from animatable.io.mesh import Material, Texture
from animatable.motion import retarget
from animatable.skeleton import unreal_names

from conftest import assert_valid_gltf, shared_glob

ROOT = Path(__file__).resolve().parent.parent


def png_bytes(color=(200, 30, 30)) -> bytes:
    buf = io.BytesIO()
    Image.new("RGB", (8, 8), color).save(buf, format="PNG")
    return buf.getvalue()


def test_rigged_capsule_round_trips_through_the_validator(tmp_path, capsule):
    mesh, rig = capsule
    path = write_glb(tmp_path / "capsule.glb", mesh, rig)
    assert_valid_gltf(path)
    back = read_character(path)
    assert back.n_verts == mesh.n_verts and [p.n_verts for p in back.parts] == [p.n_verts for p in mesh.parts]
    assert np.allclose(back.vertices, mesh.vertices, atol=1e-6)
    assert back.rig.names == rig.names
    assert np.abs(back.rig.weights - rig.weights).max() <= 1e-6
    assert np.allclose(back.rig.heads, rig.heads, atol=1e-6) and np.allclose(back.rig.tails, rig.tails, atol=1e-6)
    assert back.rig.end_names == rig.end_names


def test_trimesh_and_pygltflib_see_the_same_file(tmp_path, capsule):
    mesh, rig = capsule
    path = write_glb(tmp_path / "capsule.glb", mesh, rig)
    scene = trimesh.load(path, force="scene")
    assert sum(len(g.vertices) for g in scene.geometry.values()) == mesh.n_verts
    doc = pygltflib.GLTF2.load(path)
    names = [doc.nodes[j].name for j in doc.skins[0].joints]
    assert names[:52] == list(rig.names)
    assert {"mixamorig:HeadTop_End", "mixamorig:LeftHandThumb4", "mixamorig:LeftToe_End"} <= set(names)
    assert len(names) == 52 + 13                                                # 13 leaf bones get end joints


def test_eight_influences_write_a_second_set(tmp_path, capsule):
    mesh, rig = capsule
    rng = np.random.default_rng(1)
    dense = rng.dirichlet(np.ones(rig.n_joints), mesh.n_verts).astype(np.float32)
    from dataclasses import replace
    rig8 = replace(rig, weights=dense)
    path = tmp_path / "eight.glb"
    path.write_bytes(glb_bytes(mesh, rig8, max_influences=8))
    assert_valid_gltf(path)
    prim = pygltflib.GLTF2.load(path).meshes[0].primitives[0]
    assert prim.attributes.JOINTS_1 is not None and prim.attributes.WEIGHTS_1 is not None
    back = read_character(path).rig.weights
    top8 = np.sort(dense, 1)[:, -8:].sum(1)
    expect_max = np.sort(dense, 1)[:, -1] / top8
    assert np.allclose(back.max(1), expect_max, atol=1e-6)


def test_materials_and_textures_survive(tmp_path, capsule):
    mesh, rig = capsule
    texture = Texture(png_bytes(), "image/png", {"magFilter": 9729})
    from dataclasses import replace
    mesh = replace(mesh, uvs=np.random.default_rng(0).random((mesh.n_verts, 2)),
                   materials=(Material(name="painted", base_color=(1, 0.5, 0.25, 1), metallic=0.2, roughness=0.4,
                                       double_sided=True, textures={"baseColor": texture}),))
    path = write_glb(tmp_path / "textured.glb", mesh, rig)
    assert_valid_gltf(path)
    back = read_character(path)
    m = back.materials[0]
    assert m.name == "painted" and m.base_color == (1, 0.5, 0.25, 1) and m.double_sided
    assert m.textures["baseColor"].image == texture.image and m.textures["baseColor"].sampler["magFilter"] == 9729
    assert np.allclose(back.uvs, mesh.uvs, atol=1e-6)


def test_animated_export_is_valid_and_plays_the_clip(tmp_path, capsule):
    mesh, rig = capsule
    clip = retarget(walk_cycle(), rig)
    path = write_glb(tmp_path / "walk.glb", mesh, rig.with_clips([clip]))
    assert_valid_gltf(path)
    back = read_character(path).rig
    assert len(back.clips) == 1 and back.clips[0].n_frames == clip.n_frames
    assert np.allclose(back.clips[0].times, clip.times, atol=1e-6)
    got = back.clips[0].rotations * np.sign((back.clips[0].rotations * clip.rotations).sum(-1, keepdims=True))
    assert np.allclose(got, clip.rotations, atol=1e-6)
    assert np.allclose(back.clips[0].translations[:, 0], clip.translations[:, 0], atol=1e-6)


def test_export_renames_bones(tmp_path, capsule):
    mesh, rig = capsule
    path = write_glb(tmp_path / "ue.glb", mesh, rig, bone_names=unreal_names())
    assert_valid_gltf(path)
    names = read_character(path).rig.names
    assert names[0] == "pelvis" and "upperarm_l" in names


def test_point_primitive_for_splats(tmp_path):
    from animatable.io.mesh import Frame, Mesh
    pts = np.random.default_rng(0).normal(size=(50, 3))
    mesh = Mesh.one_part(pts, np.zeros((0, 3), np.int64), Frame("x", "glb"), "pts")
    path = write_glb(tmp_path / "points.glb", mesh)
    assert_valid_gltf(path)
    assert pygltflib.GLTF2.load(path).meshes[0].primitives[0].mode == 0


def test_node_transforms_are_applied_on_read(tmp_path):
    box = trimesh.creation.box()
    scene = trimesh.Scene()
    scene.add_geometry(box, transform=trimesh.transformations.translation_matrix([0, 5, 0]) @ np.diag([2.0, 2, 2, 1]))
    path = tmp_path / "moved.glb"
    scene.export(path)
    mesh = read_character(path)
    assert np.allclose(mesh.vertices.min(0), [-1, 4, -1]) and np.allclose(mesh.vertices.max(0), [1, 6, 1])


def test_real_characters_round_trip(tmp_path):
    files = shared_glob("characters/*/*.glb")
    assert files
    for src in files:
        mesh = read_character(src)
        out = write_glb(tmp_path / src.name, mesh, mesh.rig)
        back = read_character(out)
        assert back.n_verts == mesh.n_verts, src.name
        assert np.abs(back.rig.weights - mesh.rig.weights).max() <= 1e-6, src.name
        assert np.allclose(back.rig.heads, mesh.rig.heads, atol=1e-5), src.name
    assert_valid_gltf(*[tmp_path / f.name for f in files])


def test_real_bind_positions_match_the_dev_set_meta():
    import json
    for src in shared_glob("characters/humanoid/*.glb"):
        meta = json.loads((src.parents[2] / "meta" / f"{src.stem}.json").read_text())
        rig = read_character(src).rig
        for joint in meta["joints"]:
            if joint["name"] in rig.names:
                got = rig.heads[rig.names.index(joint["name"])]
                assert np.allclose(got, joint["bind_position"], atol=1e-4 * meta["height"]), (src.name, joint["name"])


def draco_glb(path, vertices, faces, uvs):
    """A GLB whose one primitive is Draco-compressed (KHR_draco_mesh_compression), vertex order preserved."""
    import DracoPy

    blob = DracoPy.encode(vertices, faces.astype(np.uint32), quantization_bits=16, tex_coord=uvs, preserve_order=True)
    ids = {a["attribute_type"]: a["unique_id"] for a in DracoPy.decode(blob).attributes}  # 0 position, 3 tex coord
    blob += b"\0" * (-len(blob) % 4)
    acc = lambda kind, n, **kw: pygltflib.Accessor(componentType=5126, count=n, type=kind, byteOffset=None, **kw)
    doc = pygltflib.GLTF2(
        asset=pygltflib.Asset(version="2.0"), scene=0, scenes=[pygltflib.Scene(nodes=[0])], nodes=[pygltflib.Node(mesh=0)],
        extensionsUsed=["KHR_draco_mesh_compression"], extensionsRequired=["KHR_draco_mesh_compression"],
        buffers=[pygltflib.Buffer(byteLength=len(blob))], bufferViews=[pygltflib.BufferView(buffer=0, byteLength=len(blob))],
        accessors=[acc("VEC3", len(vertices), min=vertices.min(0).tolist(), max=vertices.max(0).tolist()),
                   acc("VEC2", len(vertices)), pygltflib.Accessor(componentType=5125, count=faces.size, type="SCALAR", byteOffset=None)],
        meshes=[pygltflib.Mesh(primitives=[pygltflib.Primitive(
            attributes=pygltflib.Attributes(POSITION=0, TEXCOORD_0=1), indices=2,
            extensions={"KHR_draco_mesh_compression": {"bufferView": 0, "attributes": {"POSITION": ids[0], "TEXCOORD_0": ids[3]}}})])])
    doc.set_binary_blob(blob)
    doc.save_binary(str(path))
    return path


def test_draco_compressed_glb_reads_and_rigs(tmp_path):
    from animatable.cli import main

    sample = read_character(ROOT / "samples" / "mannequin.glb")
    uvs = np.random.default_rng(0).random((sample.n_verts, 2))
    src = draco_glb(tmp_path / "draco.glb", sample.vertices, sample.faces, uvs)
    assert_valid_gltf(src)                                                   # the validator agrees it is a Draco glTF
    mesh = read_character(src)
    span = np.ptp(sample.vertices, axis=0).max()
    assert mesh.n_verts == sample.n_verts and np.array_equal(mesh.faces, sample.faces)
    assert np.abs(mesh.vertices - sample.vertices).max() < 1e-4 * span      # 16-bit quantisation
    assert np.abs(mesh.uvs - uvs).max() < 1e-3
    out = tmp_path / "rigged.glb"
    assert main(["rig", str(src), "-o", str(out), "-q"]) == 0
    assert_valid_gltf(out)
    assert read_character(out).n_verts == sample.n_verts


def test_corrupt_draco_data_is_one_line_error(tmp_path):
    from animatable.io import InputError

    sample = read_character(ROOT / "samples" / "mannequin.glb")
    src = draco_glb(tmp_path / "draco.glb", sample.vertices, sample.faces, np.zeros((sample.n_verts, 2)))
    doc = pygltflib.GLTF2().load_binary(str(src))
    blob = bytearray(doc.binary_blob())
    blob[8:] = bytes(len(blob) - 8)                                          # keep the header, zero the rest
    doc.set_binary_blob(bytes(blob))
    doc.save_binary(str(tmp_path / "broken.glb"))
    with pytest.raises(InputError, match="broken.glb: corrupt Draco data"):
        read_character(tmp_path / "broken.glb")
