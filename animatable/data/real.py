"""Real rigged characters (GLB/VRM/FBX with skins) as `Body` values on the standard skeleton, so they train and
validate like synthetic ones.

Joints are matched to standard bones by the character's own joint map where its data ships one (`joint_map`: the dev
set's `meta/<name>.json` -> `mixamo_map`, ../shared/data/README.md), else by name (`Rig.standard_names`: VRM metadata,
Mixamo, Unreal and common names). Names alone misread rigs whose numbering differs from Mixamo's: a metacarpal called
`Index1.L` read as the first phalanx, `Index2.L` of a rig that numbers from 2 read as the second, a chest bone called
`Chest` or a pelvis called `Body` not read at all (the dev set's frog, alien, king, cyberpunk character and mech).
Weights of unmatched joints roll up to their nearest matched ancestor (helpers above the hips go to the hips).
Standard bones the rig lacks are masked (paper S3.1) and placed on their parent so the tree stays whole.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

import numpy as np

from ..io import Mesh, read_character
from ..skeleton import Skeleton, chain_child_name, load_skeleton
from .bodies import Body


MAP_DEPTH = 3   # folders at and above a character's file searched for `meta/<name>.json` (the dev set: data/meta and
                # data/characters/humanoid/<name>.glb)


def joint_map(path: str | Path) -> dict[str, str] | None:
    """The joint map its data ships for a character file — `mixamo_map` (Mixamo bone name, no prefix -> joint name)
    of `meta/<stem>.json` in a folder at or up to MAP_DEPTH above the file's — else None."""
    path = Path(path).resolve()
    for folder in path.parents[:MAP_DEPTH]:
        meta = folder / "meta" / f"{path.stem}.json"
        if meta.is_file():
            try:
                found = json.loads(meta.read_text()).get("mixamo_map")
            except (ValueError, AttributeError) as err:                      # not JSON, or not an object
                raise ValueError(f"{meta}: not a joint map ({err})") from None
            if found is not None and not (isinstance(found, dict) and all(isinstance(v, str) for v in found.values())):
                raise ValueError(f"{meta}: mixamo_map must map Mixamo bone names to joint names")
            return found
    return None


def joint_roles(rig, mixamo_map: dict[str, str] | None) -> list[str | None]:
    """(J,) the standard bone each joint of ``rig`` plays: from the map where one is given (joints it leaves out play
    none), else guessed from the names (`Rig.standard_names`)."""
    if mixamo_map is None:
        return rig.standard_names()
    role = {joint: f"mixamorig:{bone}" for bone, joint in mixamo_map.items()}
    return [role.get(name) for name in rig.names]


def joints_by_bone(roles: list[str | None], skeleton: Skeleton) -> dict[int, int]:
    """Standard bone index -> the first joint (index into ``roles``, (J,) standard names) that plays it."""
    first: dict[int, int] = {}
    for j, role in enumerate(roles):
        if role in skeleton.names:
            first.setdefault(skeleton.index(role), j)
    return first


def standard_body(mesh: Mesh, skeleton: Skeleton | None = None) -> tuple[Body, np.ndarray]:
    """A Body on the standard skeleton from a rigged mesh, and the (K,) mask of bones the rig really has; its joints
    matched by the map its data ships (`joint_map` of the file it was read from), else by name."""
    skeleton = skeleton or load_skeleton("standard")
    rig = mesh.rig
    if rig is None:
        raise ValueError(f"{mesh.frame.path}: has no skin")
    roles = joint_roles(rig, joint_map(mesh.frame.path) if mesh.frame.path else None)
    K = skeleton.n_bones
    column = {j: skeleton.index(role) for j, role in enumerate(roles) if role in skeleton.names}  # every joint that
    joint_of = joints_by_bone(roles, skeleton)                              # plays a bone gives it its weight; the
    if skeleton.index("mixamorig:Hips") not in joint_of:                    # first of them places it
        raise ValueError(f"{mesh.frame.path}: no joint plays the hips")
    hips = skeleton.index("mixamorig:Hips")
    owner = np.full(rig.n_joints, hips)                                     # standard bone that takes each joint's weight
    for j in range(rig.n_joints):
        a = j
        while a >= 0 and a not in column:
            a = rig.parents[a]
        if a >= 0:
            owner[j] = column[a]
    W = np.zeros((mesh.n_verts, K), np.float32)
    np.add.at(W.T, owner, rig.weights.T)
    mask = np.zeros(K, bool)
    mapped_heads = np.zeros((K, 3))
    for k, j in joint_of.items():
        mask[k], mapped_heads[k] = True, rig.heads[j]
    scale = _scale(mapped_heads, skeleton, mask)
    heads, tails = np.zeros((K, 3)), np.zeros((K, 3))
    for k in range(K):                                                      # parents come first
        p = skeleton.parents[k]
        heads[k] = mapped_heads[k] if mask[k] else (tails[p] if p >= 0 else skeleton.heads[k] * scale)
        child = chain_child_name(skeleton.names[k])
        if child is not None and mask[skeleton.index(child)]:
            tails[k] = mapped_heads[skeleton.index(child)]
        elif k in joint_of:
            tails[k] = rig.tails[joint_of[k]]
        else:                                                               # missing: the template's bone, to scale
            tails[k] = heads[k] + (skeleton.tails[k] - skeleton.heads[k]) * scale
    body = Body(vertices=mesh.vertices, faces=mesh.faces, weights=W, heads=heads, tails=tails, skeleton=skeleton,
                info={"source": mesh.frame.path, "mapped_bones": int(mask.sum())})
    return body, mask


def _scale(heads, skeleton, mask) -> float:
    """Size of the character relative to the template, from the hips-to-head distance where both exist."""
    h, top = skeleton.index("mixamorig:Hips"), skeleton.index("mixamorig:Head")
    if mask[h] and mask[top]:
        return np.linalg.norm(heads[top] - heads[h]) / np.linalg.norm(skeleton.heads[top] - skeleton.heads[h])
    return 1.0


def rigged_characters(folder: str | Path, skeleton: Skeleton | None = None):
    """(path, mesh as read, Body, mask) of every rigged GLB/glTF/VRM in a folder, in name order; files without a
    usable rig are skipped with a message."""
    for path in sorted(p for p in Path(folder).iterdir() if p.suffix.lower() in (".glb", ".gltf", ".vrm")):
        try:
            mesh = read_character(path)
            body, mask = standard_body(mesh, skeleton)
        except ValueError as err:
            logging.getLogger(__name__).warning("skipping %s", err)
            continue
        yield path, mesh, body, mask


def real_bodies(folder: str | Path, skeleton: Skeleton | None = None) -> list[tuple[Body, np.ndarray]]:
    """Every rigged GLB/glTF/VRM in a folder as (Body, mask) (`rigged_characters`)."""
    return [(body, mask) for _, _, body, mask in rigged_characters(folder, skeleton)]
