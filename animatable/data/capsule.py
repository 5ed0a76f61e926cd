"""A capsule humanoid made in code: one tube per bone, weights blended across joints. Fixtures and smoke tests."""

from __future__ import annotations

import numpy as np
import trimesh

from ..io.mesh import Frame, Material, Mesh, Part
from ..rigs import Rig, rig_from_bones
from ..skeleton import Skeleton, load_skeleton


def capsule_humanoid(skeleton: Skeleton | None = None, radius: float = 0.035, sections: int = 8) -> tuple[Mesh, Rig]:
    """A multi-part mesh (one Part per bone) in the skeleton's T-pose template, and its rig.

    Each tube's vertices belong to its bone; the quarter nearest the head shares weight with the parent bone
    (linear ramp, 0.5/0.5 at the head), so joints bend smoothly.
    """
    skeleton = skeleton or load_skeleton("standard")
    K = skeleton.n_bones
    verts, faces, weights, parts = [], [], [], []
    nv = nf = 0
    for k in range(K):
        head, tail = skeleton.heads[k], skeleton.tails[k]
        r = radius * (0.3 if skeleton.fingers[k] else 1.0)
        tube = trimesh.creation.cylinder(radius=r, segment=[head, tail], sections=sections)
        v = np.asarray(tube.vertices, np.float64)
        along = np.clip((v - head) @ (tail - head) / max(np.dot(tail - head, tail - head), 1e-12), 0, 1)  # (V,)
        w = np.zeros((len(v), K))
        p = skeleton.parents[k]
        share = np.where(along < 0.25, 0.5 * (1 - along / 0.25), 0.0) if p >= 0 else np.zeros(len(v))
        w[:, k] = 1 - share
        if p >= 0:
            w[:, p] = share
        verts.append(v)
        faces.append(np.asarray(tube.faces) + nv)
        weights.append(w)
        parts.append(Part(skeleton.names[k], nv, len(v), nf, len(tube.faces), 0))
        nv, nf = nv + len(v), nf + len(tube.faces)
    vertices = np.concatenate(verts)
    faces = np.concatenate(faces)
    normals = trimesh.Trimesh(vertices, faces, process=False).vertex_normals.copy()
    mesh = Mesh(vertices=vertices, faces=faces, parts=tuple(parts), normals=normals,
                materials=(Material(name="capsule", base_color=(0.6, 0.7, 0.9, 1.0)),),
                frame=Frame("capsule_humanoid", "glb", unit="m"))
    return mesh, rig_from_bones(skeleton, skeleton.heads, skeleton.tails, np.concatenate(weights))
