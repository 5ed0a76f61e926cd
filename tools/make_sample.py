"""Writes samples/mannequin.glb (the CC0 MPFB2 base body from `anny`, turned from its A-pose into a T-pose and rigged
with the standard skeleton, joints and weights from MPFB2's `mixamo` rig) and samples/walk.bvh (the built-in walk).

    .venv/bin/python tools/make_sample.py
"""

import json
from pathlib import Path

import numpy as np

import anny
import trimesh
from animatable.data.motions import walk_cycle
from animatable.geometry import kinematics, skinning, transforms
from animatable.geometry.rotations import rotation_between
from animatable.io.bvh import write_bvh
from animatable.io.gltf_export import write_glb
from animatable.io.mesh import Frame, Material, Mesh, Part
from animatable.rigs import rig_from_bones
from animatable.skeleton import load_skeleton

ROOT = Path(__file__).resolve().parents[1]
MPFB = Path(anny.__file__).parent / "data/mpfb2"


def base_obj():
    """Vertices (decimetres, Y-up), triangulated 'body' faces and the vertex ids of every group of base.obj."""
    verts, faces, groups, group = [], [], {}, None
    for line in (MPFB / "3dobjs/base.obj").read_text().splitlines():
        if line.startswith("v "):
            verts.append([float(x) for x in line.split()[1:4]])
        elif line.startswith("g "):
            group = line.split()[1]
        elif line.startswith("f "):
            idx = [int(t.split("/")[0]) - 1 for t in line.split()[1:]]
            groups.setdefault(group, set()).update(idx)
            if group == "body":
                faces += [[idx[0], idx[i], idx[i + 1]] for i in range(1, len(idx) - 1)]
    return np.array(verts) * 0.1, np.array(faces), {g: sorted(v) for g, v in groups.items()}


def rig_point(spec, verts, groups):
    """A joint position of the MPFB2 rig on the base mesh: the mean of a joint cube or of listed vertices."""
    ids = groups[spec["cube_name"]] if spec["strategy"] == "CUBE" else spec["vertex_indices"]
    return verts[ids].mean(0)


def t_pose(skeleton, heads, tails, weights, verts):
    """The A-pose base body turned into a T-pose: each upper arm rotated (with its subtree) onto the template's
    arm direction, vertices moved by linear blend skinning. Returns vertices, heads and tails."""
    local = np.tile(np.eye(4), (skeleton.n_bones, 1, 1))
    rest = transforms.compose(t=heads)
    local_rest = kinematics.local_transforms(rest, skeleton.parents)
    local[:] = local_rest
    for side in ("Left", "Right"):
        k = skeleton.index(f"mixamorig:{side}Arm")
        turn = rotation_between(tails[k] - heads[k], skeleton.tails[k] - skeleton.heads[k])
        local[k, :3, :3] = turn
    world = kinematics.global_transforms(local, skeleton.parents)
    M = world @ np.linalg.inv(rest)
    moved = skinning.linear_blend(verts, weights, M)
    new_heads = world[:, :3, 3]
    new_tails = transforms.apply(M, tails[:, None, :])[:, 0]
    return moved, new_heads, new_tails


def main():
    skeleton = load_skeleton("standard")
    verts, faces, groups = base_obj()
    rig = json.loads((MPFB / "rigs/standard/rig.mixamo.json").read_text())["bones"]
    heads = np.array([rig_point(rig[n]["head"], verts, groups) for n in skeleton.names])
    tails = np.array([rig_point(rig[n]["tail"], verts, groups) for n in skeleton.names])
    weights = np.zeros((len(verts), skeleton.n_bones))
    for bone, pairs in json.loads((MPFB / "rigs/standard/weights.mixamo.json").read_text())["weights"].items():
        pairs = np.array(pairs)
        weights[pairs[:, 0].astype(int), skeleton.index(bone)] = pairs[:, 1]
    used = np.unique(faces)
    remap = np.full(len(verts), -1)
    remap[used] = np.arange(len(used))
    weights = weights[used] / weights[used].sum(1, keepdims=True)
    vertices, heads, tails = t_pose(skeleton, heads, tails, weights, verts[used])
    lift = np.array([0.0, -min(vertices[:, 1].min(), heads[:, 1].min()), 0.0])  # soles on the floor
    vertices, heads, tails = vertices + lift, heads + lift, tails + lift
    faces = remap[faces]
    normals = trimesh.Trimesh(vertices, faces, process=False).vertex_normals.copy()
    mesh = Mesh(vertices=vertices, faces=faces, normals=normals, frame=Frame("samples/mannequin.glb", "glb", unit="m"),
                parts=(Part("body", 0, len(vertices), 0, len(faces), 0),),
                materials=(Material(name="skin", base_color=(0.8, 0.62, 0.52, 1.0), roughness=0.7),))
    out = write_glb(ROOT / "samples/mannequin.glb", mesh, rig_from_bones(skeleton, heads, tails, weights))
    bvh = write_bvh(ROOT / "samples/walk.bvh", walk_cycle(skeleton))
    print(f"wrote {out} ({len(vertices)} vertices) and {bvh}")


if __name__ == "__main__":
    main()
