"""Reading glTF 2.0 (GLB, .gltf, VRM) into a `Mesh`, with its skin, default pose and animations as a `Rig`."""

from __future__ import annotations

import base64
import json
import struct
from pathlib import Path

import numpy as np

from ..geometry import kinematics, transforms
from ..geometry.rotations import matrix_to_quat, quat_slerp, quat_to_matrix
from ..rigs import Clip, Rig, decompose
from ..skeleton import chain_child_name, standard_name, topological_order, vrm_names
from .errors import InputError
from .mesh import Frame, Material, Mesh, Part, Texture, checked_vertices, unit_normals

COMPONENT_DTYPES = {5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16, 5125: np.uint32, 5126: np.float32}
TYPE_SIZES = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
UNSUPPORTED = {"EXT_meshopt_compression": "meshopt compression", "KHR_mesh_quantization": "quantised attributes"}
DRACO = "KHR_draco_mesh_compression"
GLB_MAGIC, JSON_CHUNK, BIN_CHUNK = b"glTF", 0x4E4F534A, 0x004E4942


class _Json:
    """Attribute access over the glTF JSON (missing keys read as None); far faster than decoding into dataclasses.
    ``extras`` and ``extensions`` stay plain dicts."""

    __slots__ = ("_d", "_cache")

    def __init__(self, d: dict):
        self._d, self._cache = d, {}

    def __getattr__(self, key):
        if key not in self._cache:
            value = self._d.get(key)
            self._cache[key] = value if key in ("extras", "extensions") else _wrap(value)
        return self._cache[key]


def _wrap(value):
    if isinstance(value, dict):
        return _Json(value)
    if isinstance(value, list) and value and isinstance(value[0], dict):
        return [_Json(v) for v in value]
    return value


def load_gltf(path: Path, data: bytes) -> tuple[_Json, bytes | None]:
    """The parsed document and its GLB binary chunk, with one-line errors for each way a file can be broken."""
    if data[:4] == GLB_MAGIC:
        if len(data) < 12:
            raise InputError(f"{path}: corrupt GLB (truncated header)")
        _, version, length = struct.unpack_from("<4sII", data)
        if version != 2:
            raise InputError(f"{path}: GLB version {version} is not supported (need glTF 2.0)")
        if length != len(data):
            raise InputError(f"{path}: corrupt GLB (header says {length} bytes, file has {len(data)})")
        chunks, offset = {}, 12
        while offset + 8 <= len(data):
            size, kind = struct.unpack_from("<II", data, offset)
            if offset + 8 + size > len(data):
                raise InputError(f"{path}: corrupt GLB (chunk runs past the end of the file)")
            chunks.setdefault(kind, data[offset + 8: offset + 8 + size])
            offset += 8 + size
        if JSON_CHUNK not in chunks:
            raise InputError(f"{path}: corrupt GLB (no JSON chunk)")
        text, blob = chunks[JSON_CHUNK], chunks.get(BIN_CHUNK)
    else:
        text, blob = data, None
    try:
        doc = json.loads(text.decode("utf-8").rstrip("\x00 "))
        if not isinstance(doc, dict):
            raise ValueError("top level is not an object")
        gltf = _Json(doc)
    except (UnicodeDecodeError, json.JSONDecodeError, TypeError, KeyError, ValueError) as err:
        raise InputError(f"{path}: corrupt glTF JSON ({type(err).__name__}: {str(err)[:100]})") from None
    if not str((gltf.asset and gltf.asset.version) or "").startswith("2"):
        raise InputError(f"{path}: not a glTF 2.0 asset (asset.version {gltf.asset and gltf.asset.version!r})")
    for ext, what in UNSUPPORTED.items():
        if ext in (gltf.extensionsRequired or []):
            raise InputError(f"{path}: uses {what} ({ext}), which is not supported; decode it first (e.g. gltf-transform copy)")
    return gltf, blob


class _Buffers:
    """Resolves buffers (GLB chunk, data URI or file next to the .gltf) and reads accessors as numpy arrays."""

    def __init__(self, path: Path, gltf: _Json, blob: bytes | None):
        self.path, self.gltf, self.blob, self._cache = path, gltf, blob, {}
        self._decoded: dict[int, np.ndarray] = {}                          # accessor -> its Draco-decoded data

    def buffer(self, index: int) -> bytes:
        if index not in self._cache:
            uri = self.gltf.buffers[index].uri
            if uri is None:
                if self.blob is None:
                    raise InputError(f"{self.path}: buffer {index} has no data")
                self._cache[index] = self.blob
            elif uri.startswith("data:"):
                self._cache[index] = base64.b64decode(uri.split(",", 1)[1])
            else:
                target = self.path.parent / uri
                if not target.is_file():
                    raise InputError(f"{self.path}: missing buffer file {uri}")
                self._cache[index] = target.read_bytes()
        return self._cache[index]

    def view_bytes(self, index: int) -> bytes:
        view = self.gltf.bufferViews[index]
        data = self.buffer(view.buffer)
        start = view.byteOffset or 0
        if start + view.byteLength > len(data):
            raise InputError(f"{self.path}: corrupt glTF (bufferView {index} runs past its buffer)")
        return data[start: start + view.byteLength]

    def decode_draco(self, prim, name: str) -> None:
        """Decode a KHR_draco_mesh_compression primitive: its attribute and index accessors then read the decoded
        data (vertex order as the file defines it)."""
        import DracoPy

        ext = prim.extensions[DRACO]
        try:
            mesh = DracoPy.decode(self.view_bytes(ext["bufferView"]))
        except (RuntimeError, ValueError, TypeError, KeyError, DracoPy.FileTypeException) as err:
            raise InputError(f"{self.path}: corrupt Draco data in primitive {name} ({str(err)[:80] or type(err).__name__})") from None
        by_id = {a["unique_id"]: np.asarray(a["data"]) for a in mesh.attributes}
        wanted = [(getattr(prim.attributes, semantic), uid) for semantic, uid in ext.get("attributes", {}).items()]
        if prim.indices is not None:
            wanted.append((prim.indices, "indices"))
            by_id["indices"] = np.asarray(getattr(mesh, "faces", np.zeros(0)), np.int64).reshape(-1)
        for index, uid in wanted:
            if index is None or uid not in by_id:
                continue
            acc = self.gltf.accessors[index]
            if by_id[uid].size != acc.count * TYPE_SIZES[acc.type]:
                raise InputError(f"{self.path}: corrupt Draco data in primitive {name} (accessor {index} wants "
                                 f"{acc.count} items, the decoded attribute has {len(by_id[uid])})")
            self._decoded[index] = by_id[uid]

    def accessor(self, index: int) -> np.ndarray:
        """Accessor `index` as an (count, n) or (count,) array, normalised integers mapped to [0, 1] / [-1, 1]."""
        acc = self.gltf.accessors[index]
        dtype, width = np.dtype(COMPONENT_DTYPES[acc.componentType]), TYPE_SIZES[acc.type]
        if index in self._decoded:
            out = self._decoded[index].reshape(acc.count, width)
        elif acc.bufferView is None:
            out = np.zeros((acc.count, width), dtype)
        else:
            raw = self.view_bytes(acc.bufferView)
            stride = self.gltf.bufferViews[acc.bufferView].byteStride or dtype.itemsize * width
            offset = acc.byteOffset or 0
            need = offset + stride * (acc.count - 1) + dtype.itemsize * width
            if acc.count and need > len(raw):
                raise InputError(f"{self.path}: corrupt glTF (accessor {index} runs past its bufferView)")
            out = np.lib.stride_tricks.as_strided(np.frombuffer(raw, np.uint8, offset=offset),
                                                  (acc.count, dtype.itemsize * width), (stride, 1)).copy()
            out = out.view(dtype).reshape(acc.count, width)
        if acc.sparse is not None:
            out = out.copy()
            s = acc.sparse
            idx = np.frombuffer(self.view_bytes(s.indices.bufferView), COMPONENT_DTYPES[s.indices.componentType],
                                s.count, s.indices.byteOffset or 0)
            vals = np.frombuffer(self.view_bytes(s.values.bufferView), dtype, s.count * width, s.values.byteOffset or 0)
            out[idx] = vals.reshape(s.count, width)
        if acc.normalized and dtype.kind in "iu":
            out = np.maximum(out / np.iinfo(dtype).max, -1.0)
        return out[:, 0] if width == 1 else out


def node_local(node) -> np.ndarray:
    """(4, 4) local transform of a node (matrix, or T * R * S)."""
    if node.matrix is not None:
        return np.asarray(node.matrix, np.float64).reshape(4, 4).T
    t = np.asarray(node.translation or [0, 0, 0], np.float64)
    x, y, z, w = node.rotation or [0, 0, 0, 1]
    s = np.asarray(node.scale or [1, 1, 1], np.float64)
    return transforms.trs_matrix(t, np.array([w, x, y, z], np.float64), s)


def scene_graph(gltf: _Json) -> tuple[dict[int, np.ndarray], dict[int, int]]:
    """World matrices of the default scene's nodes and each node's parent (-1 for scene roots)."""
    roots = gltf.scenes[gltf.scene or 0].nodes if gltf.scenes else range(len(gltf.nodes))
    world, parent, stack = {}, {}, [(int(r), -1, np.eye(4)) for r in roots]
    while stack:
        n, p, above = stack.pop()
        if n in world:
            continue
        world[n], parent[n] = above @ node_local(gltf.nodes[n]), p
        stack += [(int(c), n, world[n]) for c in gltf.nodes[n].children or []]
    return world, parent


def read_gltf(path: Path, data: bytes) -> Mesh:
    gltf, blob = load_gltf(path, data)
    buffers = _Buffers(path, gltf, blob)
    world, parent = scene_graph(gltf)
    joint_nodes = _joint_nodes(gltf, world)
    pieces = []  # (name, vertices, normals, uvs, colors, faces, material, joints (V, S) as joint-node ids, weights)
    for n in sorted(world):
        node = gltf.nodes[n]
        if node.mesh is None:
            continue
        skin = gltf.skins[node.skin] if node.skin is not None else None
        for p_idx, prim in enumerate(gltf.meshes[node.mesh].primitives):
            piece = _primitive(path, buffers, prim, world[n], f"{gltf.meshes[node.mesh].name or f'mesh{node.mesh}'}.{p_idx}")
            if piece is None:
                continue
            piece["joints"], piece["weights"] = _influences(buffers, prim, skin, len(piece["vertices"]))
            if skin is None and joint_nodes:
                holder = _joint_ancestor(n, parent, joint_nodes)
                if holder is not None:  # a rigid part parented to a joint: bind it to that joint
                    piece["rigid_joint"] = holder
            pieces.append(piece)
    if not pieces:
        raise InputError(f"{path}: mesh has no faces")
    rig = _rig(path, gltf, buffers, world, parent, joint_nodes, pieces) if joint_nodes else None
    return _assemble(path, gltf, buffers, pieces, rig)


def _primitive(path, buffers: _Buffers, prim, world: np.ndarray, name: str):
    mode = 4 if prim.mode is None else prim.mode
    attrs = prim.attributes
    if attrs.POSITION is None or mode in (1, 2, 3):  # lines carry no surface
        return None
    if prim.extensions and set(prim.extensions) & set(UNSUPPORTED):
        raise InputError(f"{path}: primitive {name} uses {', '.join(set(prim.extensions) & set(UNSUPPORTED))}, which is not supported")
    if prim.extensions and DRACO in prim.extensions:
        buffers.decode_draco(prim, name)
    v = buffers.accessor(attrs.POSITION).astype(np.float64)
    count = len(v)
    if mode == 0:
        faces = np.zeros((0, 3), np.int64)
    else:
        idx = buffers.accessor(prim.indices).astype(np.int64) if prim.indices is not None else np.arange(count)
        if len(idx) and (idx.max() >= count or idx.min() < 0):
            raise InputError(f"{path}: corrupt glTF (primitive {name} indexes past its {count} vertices)")
        faces = _triangles(idx, mode)
    linear = world[:3, :3]
    if np.linalg.det(linear) < 0:
        faces = faces[:, ::-1]
    normals = None
    if attrs.NORMAL is not None:
        normals = buffers.accessor(attrs.NORMAL).astype(np.float64) @ np.linalg.inv(linear)
    uv = buffers.accessor(attrs.TEXCOORD_0).astype(np.float64) if attrs.TEXCOORD_0 is not None else None
    colors = None
    if attrs.COLOR_0 is not None:
        c = buffers.accessor(attrs.COLOR_0).astype(np.float64)
        colors = np.c_[c, np.ones(len(c))] if c.shape[1] == 3 else c
    return {"name": name, "vertices": v @ linear.T + world[:3, 3], "normals": normals, "uvs": uv, "colors": colors,
            "faces": faces, "material": -1 if prim.material is None else prim.material}


def _triangles(idx: np.ndarray, mode: int) -> np.ndarray:
    """(F, 3) triangles from an index list in glTF mode 4 (list), 5 (strip) or 6 (fan)."""
    if mode == 4:
        return idx[: len(idx) // 3 * 3].reshape(-1, 3)
    i = np.arange(max(len(idx) - 2, 0))
    if mode == 5:
        odd = i % 2 == 1
        tri = np.stack([idx[i], idx[i + 1], idx[i + 2]], 1)
        tri[odd] = tri[odd][:, [1, 0, 2]]
        return tri
    return np.stack([np.full_like(i, idx[0]), idx[i + 1], idx[i + 2]], 1)


def _joint_nodes(gltf, world) -> list[int]:
    """Node ids of every skin's joints (union, in first-seen order) that are in the default scene."""
    seen = []
    for skin in gltf.skins or []:
        seen += [j for j in skin.joints if j not in seen and j in world]
    return seen


def _joint_ancestor(n, parent, joint_nodes) -> int | None:
    while n >= 0:
        n = parent.get(n, -1)
        if n in joint_nodes:
            return n
    return None


def _influences(buffers: _Buffers, prim, skin, count: int):
    """Per-vertex joint-node ids (V, S) and weights (V, S) of a skinned primitive, or (None, None)."""
    if skin is None or prim.attributes.JOINTS_0 is None or prim.attributes.WEIGHTS_0 is None:
        return None, None
    sets = [(prim.attributes.JOINTS_0, prim.attributes.WEIGHTS_0)]
    if getattr(prim.attributes, "JOINTS_1", None) is not None and getattr(prim.attributes, "WEIGHTS_1", None) is not None:
        sets.append((prim.attributes.JOINTS_1, prim.attributes.WEIGHTS_1))
    lookup = np.asarray(skin.joints)
    joints = np.concatenate([buffers.accessor(j).astype(np.int64) for j, _ in sets], 1)
    weights = np.concatenate([buffers.accessor(w).astype(np.float64) for _, w in sets], 1)
    weights = np.where(joints < len(lookup), weights, 0.0)
    return lookup[np.minimum(joints, len(lookup) - 1)], weights


def _rig(path, gltf, buffers, world, parent, joint_nodes, pieces) -> Rig:
    """The union of the file's skins as one Rig over all pieces' vertices (in piece order)."""
    bind = {}
    for n in sorted(world):
        node = gltf.nodes[n]
        if node.skin is None:
            continue
        skin = gltf.skins[node.skin]
        ibm = (buffers.accessor(skin.inverseBindMatrices).reshape(-1, 4, 4).transpose(0, 2, 1).astype(np.float64)
               if skin.inverseBindMatrices is not None else np.tile(np.eye(4), (len(skin.joints), 1, 1)))
        for j, m in zip(skin.joints, ibm):
            bind.setdefault(j, world[n] @ np.linalg.inv(m))
    for j in joint_nodes:  # joints without a skinned mesh: their default pose is their bind pose
        bind.setdefault(j, world[j])
    joint_parent = [_joint_ancestor(j, parent, joint_nodes) for j in joint_nodes]
    parents_local = np.array([-1 if p is None else joint_nodes.index(p) for p in joint_parent])
    order = topological_order(parents_local)
    nodes = [joint_nodes[i] for i in order]
    col = {node: k for k, node in enumerate(nodes)}
    parents = np.array([-1 if joint_parent[i] is None else col[joint_parent[i]] for i in order])
    B = np.stack([bind[n] for n in nodes])
    pose_world = np.stack([world[n] for n in nodes])
    V = sum(len(p["vertices"]) for p in pieces)
    W = np.zeros((V, len(nodes)), np.float32)
    start = 0
    for p in pieces:
        count = len(p["vertices"])
        rows = np.arange(start, start + count)
        if p["joints"] is not None:
            np.add.at(W, (rows[:, None].repeat(p["joints"].shape[1], 1), np.vectorize(col.get)(p["joints"])), p["weights"])
        elif "rigid_joint" in p:
            k = col[p["rigid_joint"]]
            W[rows, k] = 1.0
            to_bind = B[k] @ np.linalg.inv(pose_world[k])  # move the part from the default pose into the bind pose
            p["vertices"] = transforms.apply(to_bind, p["vertices"])
            if p["normals"] is not None:
                p["normals"] = p["normals"] @ to_bind[:3, :3].T
        start += count
    total = W.sum(1, keepdims=True)
    W = np.where(total > 0, W / np.where(total > 0, total, 1), 0).astype(np.float32)
    names = tuple(gltf.nodes[n].name or f"joint{n}" for n in nodes)
    tails = _tails(gltf, nodes, B, parents)
    pose = kinematics.local_transforms(pose_world, parents)
    clips = tuple(c for c in (_clip(gltf, buffers, a, nodes, world, parent) for a in gltf.animations or []) if c is not None)
    rig = Rig(names=names, parents=parents, bind=B, tails=tails, weights=W, pose=pose, clips=clips,
              humanoid=_vrm_humanoid(gltf, nodes))
    return _without_end_joints(rig, [bool((gltf.nodes[n].extras or {}).get("end")) for n in nodes])


def _vrm_humanoid(gltf, nodes) -> dict[str, str]:
    """Joint name -> standard bone from a VRM 1.0 (VRMC_vrm) or 0.x (VRM) humanoid declaration; {} for plain glTF."""
    ext = gltf.extensions or {}
    if "VRMC_vrm" in ext:
        bones = {name: b.get("node") for name, b in ext["VRMC_vrm"].get("humanoid", {}).get("humanBones", {}).items()}
        table = {v: k for k, v in vrm_names().items()}
    elif "VRM" in ext:
        bones = {b.get("bone"): b.get("node") for b in ext["VRM"].get("humanoid", {}).get("humanBones", [])}
        table = {v: k for k, v in vrm_names(vrm0=True).items()}
    else:
        return {}
    names = {n: gltf.nodes[n].name or f"joint{n}" for n in nodes}
    return {names[node]: table[bone] for bone, node in bones.items() if bone in table and node in names}


def _without_end_joints(rig: Rig, is_end: list[bool]) -> Rig:
    """The rig minus the end joints we write at leaf tails (marked ``extras.end``); their names become end_names."""
    end = np.array(is_end)
    if not end.any():
        return rig
    keep = np.flatnonzero(~end)
    remap = np.full(rig.n_joints, -1)
    remap[keep] = np.arange(len(keep))
    end_names = [""] * len(keep)
    for j in np.flatnonzero(end):
        end_names[remap[rig.parents[j]]] = rig.names[j]
    clips = tuple(Clip(c.name, c.times, c.rotations[:, keep], c.translations[:, keep]) for c in rig.clips)
    return Rig(names=tuple(rig.names[k] for k in keep), parents=np.where(rig.parents[keep] >= 0, remap[rig.parents[keep]], -1),
               bind=rig.bind[keep], tails=rig.tails[keep], weights=rig.weights[:, keep], pose=rig.pose[keep],
               clips=clips, end_names=tuple(end_names), humanoid=rig.humanoid)


def _tails(gltf, nodes, bind, parents) -> np.ndarray:
    """(K, 3) bone tails: from node extras when we wrote them, else the head of the child that continues the chain,
    else a stub along the parent's direction."""
    heads = bind[:, :3, 3]
    names = [gltf.nodes[n].name or "" for n in nodes]
    tails = heads.copy()
    for k, n in enumerate(nodes):
        extras = gltf.nodes[n].extras or {}
        kids = np.flatnonzero(parents == k)
        if isinstance(extras, dict) and "tail" in extras:
            tails[k] = extras["tail"]
        elif len(kids):
            tails[k] = heads[_chain_child(names, parents, k, kids)]
        elif parents[k] >= 0:
            tails[k] = heads[k] + 0.5 * (heads[k] - heads[parents[k]])
    return tails


def _chain_child(names, parents, k, kids) -> int:
    """The child a bone points at: the standard chain's next bone when names tell (Hips -> Spine, Spine2 -> Neck,
    Hand -> middle finger), else the child with the most descendants."""
    wanted = chain_child_name(standard_name(names[k]) or "")
    for c in kids:
        if wanted and standard_name(names[c]) == wanted:
            return c
    size = np.zeros(len(parents), int)
    for j in range(len(parents) - 1, -1, -1):                           # parents come first: sum up the tree
        size[j] += 1
        if parents[j] >= 0:
            size[parents[j]] += size[j]
    return kids[np.argmax(size[kids])]


def _clip(gltf, buffers: _Buffers, anim, nodes, world, parent) -> Clip | None:
    """An animation's joint channels resampled on the union of their key times (linear / slerp)."""
    col = {n: k for k, n in enumerate(nodes)}
    channels = [c for c in anim.channels if c.target.node in col and c.target.path in ("rotation", "translation")]
    if not channels:
        return None
    keyed = [(c, buffers.accessor(anim.samplers[c.sampler].input).astype(np.float64)) for c in channels]
    times = np.unique(np.concatenate([t for _, t in keyed]))
    rest = [node_local(gltf.nodes[n]) for n in nodes]
    T = len(times)
    trans = np.tile(np.stack([r[:3, 3] for r in rest]), (T, 1, 1))
    rots = np.tile(matrix_to_quat(np.stack([r[:3, :3] / np.linalg.norm(r[:3, :3], axis=0) for r in rest])), (T, 1, 1))
    for c, t in keyed:
        sampler = anim.samplers[c.sampler]
        values = buffers.accessor(sampler.output).astype(np.float64)
        if sampler.interpolation == "CUBICSPLINE":
            values = values.reshape(len(t), 3, -1)[:, 1]
        values = values.reshape(len(t), -1)
        k = col[c.target.node]
        if c.target.path == "translation":
            trans[:, k] = np.stack([np.interp(times, t, values[:, i]) for i in range(3)], 1)
        else:
            rots[:, k] = _sample_quats(t, values[:, [3, 0, 1, 2]], times, sampler.interpolation == "STEP")
    # Roots are local to their non-joint ancestors in the file; fold those in so the clip stands alone.
    for k, n in enumerate(nodes):
        p = parent.get(n, -1)
        if p >= 0 and p not in col:
            M = world[p] @ transforms.compose(quat_to_matrix(rots[:, k]), trans[:, k])
            trans[:, k], rots[:, k], _ = decompose(M)
    return Clip(name=anim.name or "clip", times=times - times[0], rotations=rots, translations=trans)


def _sample_quats(t: np.ndarray, q: np.ndarray, times: np.ndarray, step: bool) -> np.ndarray:
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    i = np.clip(np.searchsorted(t, times, side="right") - 1, 0, len(t) - 1)
    j = np.minimum(i + 1, len(t) - 1)
    span = np.where(j > i, t[j] - t[i], 1.0)
    frac = np.zeros_like(times) if step else np.clip((times - t[i]) / span, 0, 1)
    return quat_slerp(q[i], q[j], frac)


def _assemble(path, gltf, buffers, pieces, rig) -> Mesh:
    parts, nv, nf = [], 0, 0
    for p in pieces:
        parts.append(Part(p["name"], nv, len(p["vertices"]), nf, len(p["faces"]), p["material"]))
        nv, nf = nv + len(p["vertices"]), nf + len(p["faces"])
    vertices = checked_vertices(path, np.concatenate([p["vertices"] for p in pieces]))
    faces = np.concatenate([p["faces"] + part.vertex_start for p, part in zip(pieces, parts)])

    def stacked(key, width, fill):
        if all(p[key] is None for p in pieces):
            return None
        return np.concatenate([p[key] if p[key] is not None else np.full((len(p["vertices"]), width), fill) for p in pieces])

    normals = stacked("normals", 3, 0.0)
    fmt = "vrm" if path.suffix.lower() == ".vrm" else "glb" if path.suffix.lower() == ".glb" else "gltf"
    return Mesh(vertices=vertices, faces=faces, parts=tuple(parts), normals=unit_normals(normals),
                uvs=stacked("uvs", 2, 0.0), colors=stacked("colors", 4, 1.0),
                materials=tuple(_materials(gltf, buffers)), rig=rig,
                frame=Frame(str(path), fmt, up="Y", unit="m", facing=_facing(gltf)))


def _facing(gltf) -> str:
    """VRM 0.x avatars face -Z (the spec's convention, VRM 1.0 turned it to glTF's +Z); everything else +Z."""
    ext = gltf.extensions or {}
    return "-Z" if "VRM" in ext and "VRMC_vrm" not in ext else "+Z"


def _materials(gltf, buffers: _Buffers) -> list[Material]:
    out = []
    for m in gltf.materials or []:
        pbr = m.pbrMetallicRoughness or _Json({})
        slots = {"baseColor": pbr.baseColorTexture, "metallicRoughness": pbr.metallicRoughnessTexture,
                 "normal": m.normalTexture, "occlusion": m.occlusionTexture, "emissive": m.emissiveTexture}
        textures = {k: t for k, t in ((k, _texture(gltf, buffers, info)) for k, info in slots.items()) if t is not None}
        out.append(Material(name=m.name or "", base_color=tuple(pbr.baseColorFactor or (1, 1, 1, 1)),
                            metallic=1.0 if pbr.metallicFactor is None else pbr.metallicFactor,
                            roughness=1.0 if pbr.roughnessFactor is None else pbr.roughnessFactor,
                            emissive=tuple(m.emissiveFactor or (0, 0, 0)), alpha_mode=m.alphaMode or "OPAQUE",
                            alpha_cutoff=m.alphaCutoff if m.alphaMode == "MASK" else None,
                            double_sided=bool(m.doubleSided), unlit="KHR_materials_unlit" in (m.extensions or {}),
                            textures=textures))
    return out


def _texture(gltf, buffers: _Buffers, info) -> Texture | None:
    if info is None or info.index is None or info.index >= len(gltf.textures or []):
        return None
    tex = gltf.textures[info.index]
    if tex.source is None:
        return None
    image = gltf.images[tex.source]
    if image.bufferView is not None:
        data = buffers.view_bytes(image.bufferView)
    elif image.uri and image.uri.startswith("data:"):
        data = base64.b64decode(image.uri.split(",", 1)[1])
    elif image.uri and (buffers.path.parent / image.uri).is_file():
        data = (buffers.path.parent / image.uri).read_bytes()
    else:
        return None
    mime = image.mimeType or ("image/jpeg" if data[:2] == b"\xff\xd8" else "image/png")
    s = gltf.samplers[tex.sampler] if tex.sampler is not None and gltf.samplers else None
    sampler = {} if s is None else {k: getattr(s, k) for k in ("magFilter", "minFilter", "wrapS", "wrapT") if getattr(s, k) is not None}
    return Texture(data, mime, sampler, info.texCoord or 0)
