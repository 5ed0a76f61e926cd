"""Runs inside Blender: import a rigged GLB, replace its weights by Blender's "With Automatic Weights", save them.

    blender -b --factory-startup --python animatable/eval/blender_auto_weights.py -- IN.glb OUT.npz BONES.json

BONES.json lists the joint names that may deform (the others get use_deform = False). OUT.npz holds `positions`
(N, 3, glTF Y-up frame, world space), `weights` (N, J) over the BONES.json order, and `seconds` (the weighting only).
"""

import json
import sys
import time

import numpy

if not hasattr(numpy, "bool"):  # Blender 3.x add-ons use numpy.bool
    numpy.bool = numpy.bool_

import bpy

src, out, bones_file = sys.argv[sys.argv.index("--") + 1:]
deform = json.load(open(bones_file))
bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.import_scene.gltf(filepath=src)
arm = next(o for o in bpy.data.objects if o.type == "ARMATURE")
for bone in arm.data.bones:
    bone.use_deform = bone.name in deform
arm.data.pose_position = "REST"  # weight against the bind pose, as we do (the file's default pose may differ)
meshes = [o for o in bpy.data.objects if o.type == "MESH"]
seconds = 0.0
for obj in meshes:
    obj.vertex_groups.clear()
    for mod in list(obj.modifiers):
        if mod.type == "ARMATURE":
            obj.modifiers.remove(mod)
    world = obj.matrix_world.copy()
    obj.parent = None
    obj.matrix_world = world
    bpy.ops.object.select_all(action="DESELECT")
    obj.select_set(True)
    arm.select_set(True)
    bpy.context.view_layer.objects.active = arm
    start = time.perf_counter()
    bpy.ops.object.parent_set(type="ARMATURE_AUTO")
    seconds += time.perf_counter() - start
positions, weights = [], []
col = {name: j for j, name in enumerate(deform)}
for obj in meshes:
    names = {g.index: g.name for g in obj.vertex_groups}
    mw = obj.matrix_world
    for v in obj.data.vertices:
        p = mw @ v.co
        positions.append((p.x, p.z, -p.y))                                 # Blender Z-up -> glTF Y-up
        row = numpy.zeros(len(deform))
        for g in v.groups:
            name = names.get(g.group)
            if name in col:
                row[col[name]] = g.weight
        weights.append(row)
numpy.savez(out, positions=numpy.array(positions), weights=numpy.array(weights), seconds=seconds)
