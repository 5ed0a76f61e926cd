"""Writing a `Mesh` with its `Rig` and clips as a GLB: joint node tree, inverse bind matrices, normalised weights,
the input's materials and textures, and one glTF animation per clip. Encoding is pure (`glb_bytes`); writing is atomic."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pygltflib

from ..geometry import transforms
from ..rigs import Rig, decompose
from .files import write_atomic
from .mesh import Material, Mesh

FLOAT, UINT8, UINT16, UINT32 = 5126, 5121, 5123, 5125
ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
TEXTURE_SLOTS = ("baseColor", "metallicRoughness", "normal", "occlusion", "emissive")


class _Builder:
    """Accumulates one binary buffer with its bufferViews and accessors."""

    def __init__(self, gltf: pygltflib.GLTF2):
        self.gltf, self.chunks, self.size = gltf, [], 0

    def view(self, data: bytes, target: int | None = None) -> int:
        pad = -self.size % 4
        self.chunks.append(b"\x00" * pad)
        self.size += pad
        self.gltf.bufferViews.append(pygltflib.BufferView(buffer=0, byteOffset=self.size, byteLength=len(data), target=target))
        self.chunks.append(data)
        self.size += len(data)
        return len(self.gltf.bufferViews) - 1

    def accessor(self, array: np.ndarray, kind: str, component: int, target: int | None = None,
                 bounds: bool = False, normalized: bool = False) -> int:
        dtype = {FLOAT: np.float32, UINT8: np.uint8, UINT16: np.uint16, UINT32: np.uint32}[component]
        array = np.ascontiguousarray(array, dtype)
        flat = array.reshape(len(array), -1)
        acc = pygltflib.Accessor(bufferView=self.view(array.tobytes(), target), componentType=component,
                                 count=len(array), type=kind, normalized=normalized or None)
        if bounds:
            acc.min, acc.max = flat.min(0).tolist(), flat.max(0).tolist()
        self.gltf.accessors.append(acc)
        return len(self.gltf.accessors) - 1

    def blob(self) -> bytes:
        return b"".join(self.chunks)


def glb_bytes(mesh: Mesh, rig: Rig | None = None, max_influences: int = 4, bone_names: dict | None = None) -> bytes:
    """The GLB encoding of a mesh, rigged when ``rig`` is given (``rig.clips`` become animations).

    ``max_influences`` keeps the 4 (JOINTS_0/WEIGHTS_0) or 8 (plus _1) strongest joints per vertex;
    ``bone_names`` renames joints on export (e.g. to VRM or Unreal names).
    """
    if max_influences not in (4, 8):
        raise ValueError(f"max_influences must be 4 or 8, not {max_influences}")
    gltf = pygltflib.GLTF2(asset=pygltflib.Asset(version="2.0", generator="animatable"), scene=0,
                           scenes=[pygltflib.Scene(nodes=[0])], nodes=[pygltflib.Node(name="Character", mesh=0)],
                           meshes=[pygltflib.Mesh(name="Character", primitives=[])], buffers=[], bufferViews=[],
                           accessors=[], materials=[], textures=[], images=[], samplers=[])
    b = _Builder(gltf)
    _add_materials(b, mesh.materials)
    skin_attrs = None
    if rig is not None:
        joint_nodes = _add_skeleton(b, rig, bone_names or {})
        gltf.nodes[0].skin = 0
        skin_attrs = _skin_arrays(rig, max_influences)
        _add_clips(b, rig, joint_nodes)
    for part in mesh.parts:
        vs = slice(part.vertex_start, part.vertex_start + part.n_verts)
        attrs = pygltflib.Attributes(POSITION=b.accessor(mesh.vertices[vs], "VEC3", FLOAT, ARRAY_BUFFER, bounds=True))
        if mesh.normals is not None:
            attrs.NORMAL = b.accessor(mesh.normals[vs], "VEC3", FLOAT, ARRAY_BUFFER)
        if mesh.uvs is not None:
            attrs.TEXCOORD_0 = b.accessor(mesh.uvs[vs], "VEC2", FLOAT, ARRAY_BUFFER)
        if mesh.colors is not None:
            attrs.COLOR_0 = b.accessor(np.clip(mesh.colors[vs], 0, 1), "VEC4", FLOAT, ARRAY_BUFFER)
        if skin_attrs is not None:
            joints, weights, component = skin_attrs
            attrs.JOINTS_0 = b.accessor(joints[vs, :4], "VEC4", component, ARRAY_BUFFER)
            attrs.WEIGHTS_0 = b.accessor(weights[vs, :4], "VEC4", FLOAT, ARRAY_BUFFER)
            if max_influences == 8:
                attrs.JOINTS_1 = b.accessor(joints[vs, 4:], "VEC4", component, ARRAY_BUFFER)
                attrs.WEIGHTS_1 = b.accessor(weights[vs, 4:], "VEC4", FLOAT, ARRAY_BUFFER)
        prim = pygltflib.Primitive(attributes=attrs, material=part.material if part.material >= 0 else None)
        if part.n_faces:
            faces = mesh.faces[part.face_start: part.face_start + part.n_faces] - part.vertex_start
            component = UINT16 if part.n_verts < 65535 else UINT32
            prim.indices = b.accessor(faces.reshape(-1), "SCALAR", component, ELEMENT_ARRAY_BUFFER)
        else:
            prim.mode = 0  # points: splats and point clouds
        gltf.meshes[0].primitives.append(prim)
    blob = b.blob()
    gltf.buffers.append(pygltflib.Buffer(byteLength=len(blob)))
    for key in ("materials", "textures", "images", "samplers", "animations", "skins"):
        if not getattr(gltf, key):
            setattr(gltf, key, [])
    gltf.set_binary_blob(blob)
    return b"".join(gltf.save_to_bytes())


def write_glb(path: str | Path, mesh: Mesh, rig: Rig | None = None, **options) -> Path:
    """Encode and write atomically; see `glb_bytes` for the options."""
    return write_atomic(path, glb_bytes(mesh, rig, **options))


def _skin_arrays(rig: Rig, k: int):
    """JOINTS (V, k) and float32 WEIGHTS (V, k) summing to 1 within float32 precision; unweighted rows go to the root."""
    joints, weights = rig.top_influences(k)
    empty = weights.sum(1) == 0
    weights[empty, 0], joints[empty, 0] = 1.0, 0
    joints = np.where(weights > 0, joints, 0)
    w32 = weights.astype(np.float32)
    w32[:, 0] += (1.0 - w32.astype(np.float64).sum(1)).astype(np.float32)  # put the rounding residue on the strongest
    return joints, w32, UINT8 if rig.n_joints + len(_end_joints(rig)) < 256 else UINT16


def _end_joints(rig: Rig) -> list[tuple[int, str]]:
    return [(k, name) for k, name in enumerate(rig.end_names) if name]


def _add_skeleton(b: _Builder, rig: Rig, rename: dict) -> list[int]:
    """Joint nodes (one per rig joint, then end joints at leaf tails) and the skin; returns the rig joints' node ids."""
    gltf = b.gltf
    first = len(gltf.nodes)
    ends = _end_joints(rig)
    end_bind = [transforms.compose(rig.bind[k, :3, :3], rig.tails[k]) for k, _ in ends]
    bind = np.concatenate([rig.bind, np.reshape(end_bind, (-1, 4, 4))])
    parents = np.concatenate([rig.parents, [k for k, _ in ends]]).astype(int)
    names = list(rig.names) + [name for _, name in ends]
    local = np.concatenate([rig.default_local(), _end_locals(rig, ends, end_bind)])
    t, q, s = decompose(local)
    for j, name in enumerate(names):
        node = pygltflib.Node(name=rename.get(name, name), translation=t[j].tolist(), rotation=q[j, [1, 2, 3, 0]].tolist())
        if not np.allclose(s[j], 1, atol=1e-6):
            node.scale = s[j].tolist()
        node.extras = {"tail": rig.tails[j].tolist()} if j < rig.n_joints else {"end": True}
        gltf.nodes.append(node)
    for j, p in enumerate(parents):
        if p >= 0:
            parent = gltf.nodes[first + p]
            parent.children = (parent.children or []) + [first + j]
        else:
            gltf.scenes[0].nodes.append(first + j)
    ibm = np.linalg.inv(bind).transpose(0, 2, 1).reshape(-1, 16)           # column-major (J, 16)
    roots = [first + j for j, p in enumerate(parents) if p < 0]
    gltf.skins = [pygltflib.Skin(name="Armature", joints=list(range(first, first + len(names))), skeleton=roots[0] if len(roots) == 1 else None,
                                 inverseBindMatrices=b.accessor(ibm, "MAT4", FLOAT))]
    return list(range(first, first + rig.n_joints))


def _end_locals(rig: Rig, ends, end_bind) -> np.ndarray:
    """(E, 4, 4) local transforms of end joints: the tail relative to its bone in the bind pose."""
    if not ends:
        return np.zeros((0, 4, 4))
    return np.stack([np.linalg.inv(rig.bind[k]) @ m for (k, _), m in zip(ends, end_bind)])


def _add_clips(b: _Builder, rig: Rig, joint_nodes: list[int]):
    gltf = b.gltf
    rest_t = decompose(rig.rest_local())[0]
    for clip in rig.clips:
        anim = pygltflib.Animation(name=clip.name, channels=[], samplers=[])
        times = b.accessor(clip.times, "SCALAR", FLOAT, bounds=True)
        q = clip.rotations / np.linalg.norm(clip.rotations, axis=-1, keepdims=True)
        for k, node in enumerate(joint_nodes):
            anim.samplers.append(pygltflib.AnimationSampler(input=times, output=b.accessor(q[:, k][:, [1, 2, 3, 0]], "VEC4", FLOAT)))
            anim.channels.append(pygltflib.AnimationChannel(sampler=len(anim.samplers) - 1,
                                                            target=pygltflib.AnimationChannelTarget(node=node, path="rotation")))
            if np.abs(clip.translations[:, k] - rest_t[k]).max() > 1e-7:
                anim.samplers.append(pygltflib.AnimationSampler(input=times, output=b.accessor(clip.translations[:, k], "VEC3", FLOAT)))
                anim.channels.append(pygltflib.AnimationChannel(sampler=len(anim.samplers) - 1,
                                                                target=pygltflib.AnimationChannelTarget(node=node, path="translation")))
        gltf.animations.append(anim)


def _add_materials(b: _Builder, materials: tuple[Material, ...]):
    gltf = b.gltf
    image_ids = {}
    for m in materials:
        slots = {}
        for slot in TEXTURE_SLOTS:
            tex = m.textures.get(slot)
            if tex is None:
                continue
            key = id(tex.image)
            if key not in image_ids:
                gltf.images.append(pygltflib.Image(bufferView=b.view(tex.image), mimeType=tex.mime))
                image_ids[key] = len(gltf.images) - 1
            gltf.samplers.append(pygltflib.Sampler(**tex.sampler))
            gltf.textures.append(pygltflib.Texture(source=image_ids[key], sampler=len(gltf.samplers) - 1))
            slots[slot] = pygltflib.TextureInfo(index=len(gltf.textures) - 1, texCoord=tex.tex_coord or None)
        pbr = pygltflib.PbrMetallicRoughness(baseColorFactor=list(m.base_color), metallicFactor=m.metallic,
                                             roughnessFactor=m.roughness, baseColorTexture=slots.get("baseColor"),
                                             metallicRoughnessTexture=slots.get("metallicRoughness"))
        mat = pygltflib.Material(name=m.name or None, pbrMetallicRoughness=pbr, emissiveFactor=list(m.emissive),
                                 alphaMode=m.alpha_mode, alphaCutoff=m.alpha_cutoff, doubleSided=m.double_sided,
                                 emissiveTexture=slots.get("emissive"))
        if "normal" in slots:
            mat.normalTexture = pygltflib.NormalMaterialTexture(index=slots["normal"].index, texCoord=slots["normal"].texCoord)
        if "occlusion" in slots:
            mat.occlusionTexture = pygltflib.OcclusionTextureInfo(index=slots["occlusion"].index, texCoord=slots["occlusion"].texCoord)
        if m.unlit:
            mat.extensions = {"KHR_materials_unlit": {}}
            gltf.extensionsUsed = sorted(set(gltf.extensionsUsed or []) | {"KHR_materials_unlit"})
        gltf.materials.append(mat)
