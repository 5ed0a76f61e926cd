"""OBJ/STL/VRM/FBX inputs: vertex order, textures, up axis, humanoid metadata, and the Blender bridge."""

import shutil

import numpy as np
import pygltflib
import pytest
import trimesh
from PIL import Image

from animatable.cli import main
from animatable.io import Mesh, read_character
from animatable.io.gltf_export import write_glb
from animatable.motion import retarget
from animatable.data.motions import walk_cycle
from animatable.geometry.rotations import quat_to_matrix

from conftest import assert_valid_gltf

needs_blender = pytest.mark.skipif(shutil.which("blender") is None, reason="Blender not installed")


def test_textured_obj_keeps_its_texture_through_glb(tmp_path):
    box = trimesh.creation.box()
    uv = np.random.default_rng(0).random((len(box.vertices), 2))
    image = Image.new("RGB", (4, 4), (10, 200, 30))
    box.visual = trimesh.visual.TextureVisuals(uv=uv, image=image)
    box.export(tmp_path / "box.obj")
    mesh = read_character(tmp_path / "box.obj")
    assert mesh.uvs is not None and "baseColor" in mesh.materials[0].textures
    out = write_glb(tmp_path / "box.glb", mesh)
    assert_valid_gltf(out)
    again = read_character(out)
    pixel = Image.open(__import__("io").BytesIO(again.materials[0].textures["baseColor"].image)).convert("RGB").getpixel((1, 1))
    assert pixel == (10, 200, 30)
    assert np.allclose(again.vertices, mesh.vertices, atol=1e-6)


def test_stl_standing_along_z_comes_in_y_up(tmp_path):
    tall = trimesh.creation.box(extents=[0.4, 0.3, 1.8])
    tall.apply_translation([5, 2, 0.9])
    tall.export(tmp_path / "figure.stl")
    mesh = read_character(tmp_path / "figure.stl")
    assert mesh.frame.up == "Z" and mesh.frame.unit == "m"
    assert np.allclose(np.ptp(mesh.vertices, axis=0), [0.4, 1.8, 0.3])
    assert np.allclose(mesh.vertices.mean(0), [5, 0.9, -2])                     # +Z up -> +Y up, position kept
    assert np.allclose((mesh.frame.to_file[:3, :3] @ mesh.vertices.T).T.mean(0), [5, 2, 0.9])


def test_vrm_humanoid_names_drive_retargeting(tmp_path, capsule):
    mesh, rig = capsule
    from animatable.skeleton import vrm_names
    vrm = vrm_names()
    odd = {n: f"J_Bip_{i:02d}" for i, n in enumerate(rig.names)}             # names no heuristic understands
    src = write_glb(tmp_path / "plain.glb", mesh, rig, bone_names=odd)
    doc = pygltflib.GLTF2.load(src)
    node_of = {doc.nodes[j].name: j for j in doc.skins[0].joints}
    doc.extensionsUsed = ["VRMC_vrm"]
    doc.extensions = {"VRMC_vrm": {"specVersion": "1.0", "humanoid": {"humanBones": {vrm[n]: {"node": node_of[odd[n]]} for n in rig.names}}}}
    doc.save_binary(str(tmp_path / "avatar.vrm"))
    back = read_character(tmp_path / "avatar.vrm")
    assert back.frame.format == "vrm" and back.rig.names[0] == "J_Bip_00"
    assert back.rig.standard_names() == list(rig.names)
    got, want = retarget(walk_cycle(), back.rig), retarget(walk_cycle(), rig)
    assert np.allclose(quat_to_matrix(got.rotations), quat_to_matrix(want.rotations), atol=1e-5)


@needs_blender
def test_fbx_export_reimports_in_blender(tmp_path):
    from conftest import ROOT
    out = tmp_path / "walk.fbx"
    assert main(["animate", str(ROOT / "samples/mannequin.glb"), "--motion", "walk", "-o", str(out)]) == 0
    back = read_character(out)                                                  # FBX -> GLB by Blender, then our reader
    assert isinstance(back, Mesh) and back.n_verts == 13380
    assert back.rig is not None and len(back.rig.clips) == 1
    std = [s for s in back.rig.standard_names() if s]
    assert len(set(std)) == 52
    assert np.allclose(back.vertices.max(0), read_character(ROOT / "samples/mannequin.glb").vertices.max(0), atol=1e-3)


@needs_blender
def test_rig_writes_fbx_that_reimports_in_blender(tmp_path):
    from conftest import ROOT
    out = tmp_path / "rigged.fbx"
    src = ROOT / "samples/mannequin.glb"
    assert main(["rig", str(src), "-o", str(out), "--motion", "idle", "--pose", "rest"]) == 0
    back = read_character(out)                                                  # FBX -> GLB by Blender, then our reader
    glb = tmp_path / "rigged.glb"
    assert main(["rig", str(src), "-o", str(glb), "--pose", "rest"]) == 0
    rest = read_character(glb)
    assert isinstance(back, Mesh) and back.n_verts == rest.n_verts
    assert len({s for s in back.rig.standard_names() if s}) == 52 and len(back.rig.clips) == 1
    assert np.allclose(back.vertices.min(0), rest.vertices.min(0), atol=1e-3)  # the T-pose rest, same place and size
    assert np.allclose(back.vertices.max(0), rest.vertices.max(0), atol=1e-3)
