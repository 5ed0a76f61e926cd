"""Skeletons as data: a spec file names the bones, their tree and their rest-pose template; everything else is derived.

A spec (JSON) holds, per bone: ``name``, ``parent`` (null for the root), T-pose template ``head`` and ``tail``
(Y-up, metres, facing +Z, left at +X), ``connect`` (head must sit on the parent's tail), ``finger`` and an optional
``end`` (name of the end joint that carries a leaf bone's tail on export). At the top level: ``symmetry`` (left/right
name pairs) and ``parallel`` (groups of bones that share one direction at rest). A spec may ``extend`` another one
(a shipped name or a path) and only add bones.
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

SPEC_DIR = Path(__file__).parent / "skeletons"
SHIPPED = {"standard": SPEC_DIR / "standard.json", "ears-tail": SPEC_DIR / "ears_tail.json"}


class SpecError(ValueError):
    """A skeleton spec that is not well formed; the message names the file and the problem."""


@dataclass(frozen=True, eq=False)
class Skeleton:
    name: str
    names: tuple[str, ...]          # (K,)
    parents: np.ndarray             # (K,) int, -1 for the root; parents come before children
    heads: np.ndarray               # (K, 3) T-pose template bone heads
    tails: np.ndarray               # (K, 3) T-pose template bone tails
    connected: np.ndarray           # (K,) bool, head must coincide with the parent's tail
    fingers: np.ndarray             # (K,) bool
    end_names: tuple[str, ...]      # (K,) end-joint name for leaf bones, "" otherwise
    symmetry: np.ndarray            # (P, 2) int, left/right index pairs
    parallel: tuple[tuple[int, ...], ...]  # groups of bone indices sharing a rest direction
    n_base: int                     # bones of the spec this one extends (all bones if it extends none)

    @property
    def n_bones(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        return self._index[name]

    @cached_property
    def bare_names(self) -> tuple[str, ...]:
        """(K,) the bone names without their namespace ("mixamorig:Hips" -> "Hips")."""
        return tuple(n.split(":")[-1] for n in self.names)

    @cached_property
    def _index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}

    @cached_property
    def levels(self) -> np.ndarray:
        """(K,) int depth in the kinematic tree, root 0: bones of one level are decoded together."""
        return tree_levels(self.parents)

    @cached_property
    def ancestor_mask(self) -> np.ndarray:
        """(K, K) bool, M[i, j] iff bone j is a proper ancestor of bone i."""
        return ancestor_mask(self.parents)

    def subtree(self, root: int) -> np.ndarray:
        """(K,) bool: ``root`` and every bone below it."""
        return self.ancestor_mask[:, root] | (np.arange(self.n_bones) == root)

    @cached_property
    def children(self) -> tuple[tuple[int, ...], ...]:
        return tuple(tuple(np.flatnonzero(self.parents == k)) for k in range(self.n_bones))

    @cached_property
    def hands(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the left and the right hand bone with all their descendants (the fingers); empty for a
        skeleton without hands."""
        out = []
        for side in ("Left", "Right"):
            hand = [k for k, n in enumerate(self.names) if n.split(":")[-1] == f"{side}Hand"]
            out.append(np.flatnonzero(self.subtree(hand[0])) if hand else np.zeros(0, np.int64))
        return out[0], out[1]

    @property
    def extra_mask(self) -> np.ndarray:
        """(K,) bool, bones added by this spec on top of the one it extends (ears, tail)."""
        return np.arange(self.n_bones) >= self.n_base

    def mirror_index(self) -> np.ndarray:
        """(K,) int, the symmetric partner of each bone (itself on the midline)."""
        mirror = np.arange(self.n_bones)
        mirror[self.symmetry[:, 0]] = self.symmetry[:, 1]
        mirror[self.symmetry[:, 1]] = self.symmetry[:, 0]
        return mirror

    def kept_ancestor(self, keep: np.ndarray) -> np.ndarray:
        """(K,) index of each bone's nearest ancestor-or-self that ``keep`` (K,) bool marks (-1 if none)."""
        owner = np.where(keep, np.arange(self.n_bones), -1)
        for k, p in enumerate(self.parents):                                # parents first, so one pass
            if owner[k] < 0 and p >= 0:
                owner[k] = owner[p]
        return owner

    def without_fingers(self) -> "Skeleton":
        """The same skeleton minus finger bones (Mixamo's 22+ bone layout); hands become leaves."""
        keep = np.flatnonzero(~self.fingers)
        remap = np.full(self.n_bones, -1)
        remap[keep] = np.arange(len(keep))
        pairs = remap[self.symmetry]
        groups = tuple(g for g in (tuple(int(remap[i]) for i in grp if remap[i] >= 0) for grp in self.parallel) if len(g) > 1)
        leaf = ~np.isin(keep, self.parents[keep])
        ends = tuple(self.end_names[i] or (f"{self.names[i]}_End" if is_leaf else "") for i, is_leaf in zip(keep, leaf))
        return Skeleton(
            name=f"{self.name}-no-fingers", names=tuple(self.names[i] for i in keep),
            parents=np.where(self.parents[keep] >= 0, remap[self.parents[keep]], -1),
            heads=self.heads[keep], tails=self.tails[keep], connected=self.connected[keep],
            fingers=np.zeros(len(keep), bool), end_names=ends, symmetry=pairs[(pairs >= 0).all(1)],
            parallel=groups, n_base=int((keep < self.n_base).sum()),
        )


def tree_levels(parents: np.ndarray) -> np.ndarray:
    """Depth of every node (K,) from a parents array (K,) whose parents precede their children."""
    levels = np.zeros(len(parents), int)
    for k, p in enumerate(parents):
        levels[k] = 0 if p < 0 else levels[p] + 1
    return levels


def ancestor_mask(parents: np.ndarray) -> np.ndarray:
    """(K, K) bool with M[i, j] true iff j is a proper ancestor of i."""
    K = len(parents)
    mask = np.zeros((K, K), bool)
    for k, p in enumerate(parents):
        if p >= 0:
            mask[k] = mask[p]
            mask[k, p] = True
    return mask


def topological_order(parents: np.ndarray) -> np.ndarray:
    """(K,) indices ordering any parents array so that each parent comes before its children: the identity when it
    already does, else stable by depth."""
    parents = np.asarray(parents)
    if (parents < np.arange(len(parents))).all():
        return np.arange(len(parents))
    depth = np.full(len(parents), -1)
    for k in range(len(parents)):
        chain, j = [], k
        while j >= 0 and depth[j] < 0:
            chain.append(j)
            j = parents[j]
            if len(chain) > len(parents):
                raise ValueError("parents array has a cycle")
        base = -1 if j < 0 else depth[j]
        for i, node in enumerate(reversed(chain)):
            depth[node] = base + 1 + i
    return np.argsort(depth, kind="stable")


def load_skeleton(spec: str | Path = "standard") -> Skeleton:
    """A Skeleton from a shipped name ("standard", "ears-tail") or a path to a JSON spec."""
    path = SHIPPED.get(str(spec), Path(spec))
    try:
        data = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise SpecError(f"{path}: skeleton spec not found (shipped: {', '.join(SHIPPED)})") from None
    except json.JSONDecodeError as err:
        raise SpecError(f"{path}: skeleton spec is not valid JSON ({err})") from None
    base = None
    if "extends" in data:
        parent_spec = data["extends"]
        base = load_skeleton(parent_spec if parent_spec in SHIPPED else Path(path).parent / parent_spec)
    return _skeleton_from_spec(data, base, path)


def _skeleton_from_spec(data: dict, base: Skeleton | None, path) -> Skeleton:
    bones = list(data.get("bones", []))
    if base is not None:
        bones = [_bone_record(base, k) for k in range(base.n_bones)] + bones
    if not bones:
        raise SpecError(f"{path}: skeleton spec has no bones")
    names = tuple(b["name"] for b in bones)
    index = {n: i for i, n in enumerate(names)}
    if len(index) != len(names):
        raise SpecError(f"{path}: duplicate bone names")
    try:
        parents = np.array([-1 if b.get("parent") is None else index[b["parent"]] for b in bones])
    except KeyError as err:
        raise SpecError(f"{path}: unknown parent bone {err}") from None
    if (parents >= np.arange(len(parents))).any() or (parents < 0).sum() != 1:
        raise SpecError(f"{path}: bones must list parents before children and have exactly one root")
    try:
        heads = np.array([b["head"] for b in bones], float).reshape(-1, 3)
        tails = np.array([b["tail"] for b in bones], float).reshape(-1, 3)
        pairs = [(index[a], index[b]) for a, b in (base_pairs(base) + data.get("symmetry", []))]
        parallel = tuple(tuple(index[n] for n in g) for g in base_groups(base) + data.get("parallel", []))
    except (KeyError, ValueError) as err:
        raise SpecError(f"{path}: bad bone entry ({err})") from None
    return Skeleton(
        name=data.get("name", Path(path).stem), names=names, parents=parents, heads=heads, tails=tails,
        connected=np.array([bool(b.get("connect", False)) for b in bones]),
        fingers=np.array([bool(b.get("finger", False)) for b in bones]),
        end_names=tuple(b.get("end") or "" for b in bones),
        symmetry=np.array(pairs, int).reshape(-1, 2), parallel=parallel,
        n_base=base.n_bones if base is not None else len(names),
    )


def _bone_record(s: Skeleton, k: int) -> dict:
    return {"name": s.names[k], "parent": None if s.parents[k] < 0 else s.names[s.parents[k]],
            "head": s.heads[k].tolist(), "tail": s.tails[k].tolist(), "connect": bool(s.connected[k]),
            "finger": bool(s.fingers[k]), "end": s.end_names[k] or None}


def base_pairs(s: Skeleton | None) -> list:
    return [] if s is None else [[s.names[a], s.names[b]] for a, b in s.symmetry]


def base_groups(s: Skeleton | None) -> list:
    return [] if s is None else [[s.names[i] for i in g] for g in s.parallel]


def spec_dict(s: Skeleton) -> dict:
    """The JSON-ready spec of a skeleton (inverse of load_skeleton, extensions flattened)."""
    return {"name": s.name, "bones": [_bone_record(s, k) for k in range(s.n_bones)],
            "symmetry": base_pairs(s), "parallel": base_groups(s)}


# ---------------------------------------------------------------------------------------------------------------
# Name maps between the standard (Mixamo) names and other conventions.

SIDES = (("Left", "left", "l", "L"), ("Right", "right", "r", "R"))
FINGERS = ("Thumb", "Index", "Middle", "Ring", "Pinky")
_VRM_BODY = {"Hips": "hips", "Spine": "spine", "Spine1": "chest", "Spine2": "upperChest", "Neck": "neck", "Head": "head"}
_VRM_LIMB = {"Shoulder": "Shoulder", "Arm": "UpperArm", "ForeArm": "LowerArm", "Hand": "Hand",
             "UpLeg": "UpperLeg", "Leg": "LowerLeg", "Foot": "Foot", "ToeBase": "Toes"}
_UE_BODY = {"Hips": "pelvis", "Spine": "spine_01", "Spine1": "spine_02", "Spine2": "spine_03", "Neck": "neck_01", "Head": "head"}
_UE_LIMB = {"Shoulder": "clavicle", "Arm": "upperarm", "ForeArm": "lowerarm", "Hand": "hand",
            "UpLeg": "thigh", "Leg": "calf", "Foot": "foot", "ToeBase": "ball"}


def vrm_names(vrm0: bool = False) -> dict[str, str]:
    """Standard bone name -> VRM humanoid bone name (VRM 1.0, or 0.x thumb naming with ``vrm0``)."""
    out = {f"mixamorig:{k}": v for k, v in _VRM_BODY.items()}
    for side, low, _, _ in SIDES:
        out.update({f"mixamorig:{side}{k}": f"{low}{v}" for k, v in _VRM_LIMB.items()})
        for finger in FINGERS:
            if finger == "Thumb":
                seg = ("Proximal", "Intermediate", "Distal") if vrm0 else ("Metacarpal", "Proximal", "Distal")
            else:
                seg = ("Proximal", "Intermediate", "Distal")
            out.update({f"mixamorig:{side}Hand{finger}{i + 1}": f"{low}{finger}{s}" for i, s in enumerate(seg)})
    return out


def unreal_names() -> dict[str, str]:
    """Standard bone name -> Unreal mannequin bone name."""
    out = {f"mixamorig:{k}": v for k, v in _UE_BODY.items()}
    for side, _, short, _ in SIDES:
        out.update({f"mixamorig:{side}{k}": f"{v}_{short}" for k, v in _UE_LIMB.items()})
        for finger in FINGERS:
            out.update({f"mixamorig:{side}Hand{finger}{i}": f"{finger.lower()}_0{i}_{short}" for i in (1, 2, 3)})
    return out


def standard_name(name: str) -> str | None:
    """The standard bone name for a joint named in Mixamo (any prefix), VRM, Unreal or a common generic convention
    (``UpperArm.L``, ``LowerLegL``, ``thigh_r``, ``Left_Hand``); None if unknown."""
    short = name.split(":")[-1].split("|")[-1]
    return _ALIASES.get(short.lower()) or _generic_name(short)


def sides_from_ancestors(roles: list[str | None], parents: np.ndarray) -> list[str | None]:
    """Standard names (K,) of a rig's joints with each left/right name put on its nearest sided ancestor's side: the
    hierarchy says which hand a finger is on where a file's names do not (a left palm's thumb named "Thumb.R")."""
    side = lambda role: None if role is None else ("Left" if role.startswith("mixamorig:Left") else
                                                   "Right" if role.startswith("mixamorig:Right") else None)
    out = list(roles)
    for j in topological_order(parents):                                    # ancestors settled first
        if (mine := side(out[j])) is None:
            continue
        a = parents[j]
        while a >= 0 and side(out[a]) is None:
            a = parents[a]
        if a >= 0 and side(out[a]) != mine:
            out[j] = out[j].replace(f"mixamorig:{mine}", f"mixamorig:{side(out[a])}", 1)
    return out


METACARPAL = 0.2   # a finger's first joint whose head lies nearer its hand's than this share of its own length is
                   # a metacarpal from the wrist (the dev set's frog and alien: `Index1.L`), not the first phalanx


def chains_in_order(roles: list[str | None], parents: np.ndarray, heads: np.ndarray) -> list[str | None]:
    """Standard names (J,) of a rig's joints with the spine and the fingers numbered by their order in the chain,
    not by their names: rigs count differently (Quaternius: ``Abdomen``, ``Torso``, ``Chest``; fingers numbered
    from 2, or from a metacarpal at the wrist). Where names found no hips, the joint both thighs hang from plays
    them; where they found no hand, the forearm's child most fingers hang from. heads: (J, 3) joint positions."""
    out = list(roles)
    _hips_where_the_thighs_meet(out, parents)
    _spine_in_order(out, parents)
    for side in ("Left", "Right"):
        _fingers_in_order(out, parents, heads, side)
    return out


def ancestry(j: int, parents: np.ndarray) -> list[int]:
    """Joint j and its ancestors, upward."""
    up = []
    while j >= 0:
        up.append(j)
        j = parents[j]
    return up


def _role_index(out: list[str | None], bone: str) -> int:
    return out.index(f"mixamorig:{bone}") if f"mixamorig:{bone}" in out else -1


def _hips_where_the_thighs_meet(out: list[str | None], parents: np.ndarray) -> None:
    """No joint named for the hips: the nearest joint both thighs hang from plays them (in ``out``, in place)."""
    legs = [_role_index(out, f"{side}UpLeg") for side in ("Left", "Right")]
    if _role_index(out, "Hips") < 0 and min(legs) >= 0:
        common = [a for a in ancestry(legs[0], parents) if a in ancestry(legs[1], parents)]
        if common and out[common[0]] is None:
            out[common[0]] = "mixamorig:Hips"


def _spine_in_order(out: list[str | None], parents: np.ndarray) -> None:
    """The 1-3 joints between the hips and the neck are Spine, Spine1, Spine2 in that order (in ``out``, in place)."""
    hips, neck = _role_index(out, "Hips"), _role_index(out, "Neck")
    up = ancestry(neck, parents) if neck >= 0 else []
    if hips in up:
        between = up[1: up.index(hips)][::-1]                                   # hips to neck, exclusive
        if 1 <= len(between) <= 3 and all(out[j] is None or out[j].startswith("mixamorig:Spine") for j in between):
            for j, name in zip(between, ("Spine", "Spine1", "Spine2")):
                out[j] = f"mixamorig:{name}"


def _fingers_in_order(out: list[str | None], parents: np.ndarray, heads: np.ndarray, side: str) -> None:
    """One side's hand found (by name, else as the forearm's child most finger joints hang from; ties: the middle
    finger's metacarpal) and each finger but the thumb numbered 1-3 from the hand outwards, a first joint at the
    wrist (METACARPAL) dropped; the thumb keeps its names' numbers, as Mixamo's Thumb1 is its metacarpal. In place."""
    finger_of = lambda j: next((f for f in FINGERS if (out[j] or "").startswith(f"mixamorig:{side}Hand{f}")), None)
    fingers = [j for j in range(len(out)) if finger_of(j)]
    hand, forearm = _role_index(out, f"{side}Hand"), _role_index(out, f"{side}ForeArm")
    if hand < 0 and forearm >= 0:
        holds = {c: (sum(c in ancestry(j, parents) for j in fingers), finger_of(c) == "Middle")
                 for c in np.flatnonzero(parents == forearm)}
        if holds and max(holds.values())[0] > 0:
            hand = max(holds, key=holds.get)
            out[hand] = f"mixamorig:{side}Hand"
    if hand < 0:
        return
    root = forearm if forearm >= 0 else hand                                   # metacarpals may hang from the forearm
    for finger in FINGERS[1:]:
        joints = sorted((j for j in fingers if finger_of(j) == finger and root in ancestry(j, parents)),
                        key=lambda j: len(ancestry(j, parents)))                # from the hand outwards
        if len(joints) >= 2 and (np.linalg.norm(heads[joints[0]] - heads[hand])
                                 < METACARPAL * np.linalg.norm(heads[joints[1]] - heads[joints[0]])):
            out[joints[0]], joints = None, joints[1:]
        for i, j in enumerate(joints):
            out[j] = f"mixamorig:{side}Hand{finger}{i + 1}" if i < 3 else None


_GENERIC_BODY = {"hips": "Hips", "hip": "Hips", "pelvis": "Hips", "abdomen": "Spine", "spine": "Spine", "torso": "Spine1",
                 "chest": "Spine2", "upperchest": "Spine2", "neck": "Neck", "head": "Head"}
_GENERIC_LIMB = {"shoulder": "Shoulder", "clavicle": "Shoulder", "collar": "Shoulder", "upperarm": "Arm", "arm": "Arm",
                 "lowerarm": "ForeArm", "forearm": "ForeArm", "hand": "Hand", "wrist": "Hand", "palm": "Hand", "fist": "Hand",
                 "upperleg": "UpLeg", "upleg": "UpLeg", "thigh": "UpLeg", "lowerleg": "Leg", "leg": "Leg", "calf": "Leg",
                 "shin": "Leg", "foot": "Foot", "ankle": "Foot", "toe": "ToeBase", "toes": "ToeBase", "toebase": "ToeBase",
                 "ball": "ToeBase"}                  # fingers: `_FINGER`
_SIDE = re.compile(r"^(?:(?P<pre>left|right)[._\- ]?|(?P<p1>[lr])[._\- ])?(?P<body>.+?)"
                   r"(?:[._\- ](?P<s1>[lr])|(?<=[a-z0-9])(?P<s2>[LR])|[._\- ]?(?P<post>left|right))?$", re.IGNORECASE)


_FINGER = re.compile(r"^(?P<finger>thumb|index|middle|ring|pinky)(?P<n>\d?)$")


def _generic_name(short: str) -> str | None:
    m = _SIDE.match(short)
    if m is None:
        return None
    side = (m["pre"] or m["p1"] or m["s1"] or m["s2"] or m["post"] or "").lower()[:1]
    body = re.sub(r"[._\- ]|_\d+$", "", re.sub(r"_\d+$", "", m["body"])).lower()
    if not side:
        return f"mixamorig:{_GENERIC_BODY[body]}" if body in _GENERIC_BODY else None
    side = "Left" if side == "l" else "Right"
    if body in _GENERIC_LIMB:
        return f"mixamorig:{side}{_GENERIC_LIMB[body]}"
    if finger := _FINGER.match(body):       # any number or none (``Index4.L``, ``ThumbL``): `chains_in_order` renumbers
        return f"mixamorig:{side}Hand{finger['finger'].title()}{min(max(int(finger['n'] or 1), 1), 3)}"
    return f"mixamorig:{side}Hand" if re.fullmatch(r"palm\d+", body) else None


def _aliases() -> dict[str, str]:
    table: dict[str, str] = {}
    for mapping in (vrm_names(vrm0=True), vrm_names(), unreal_names()):
        table.update({v.lower(): k for k, v in mapping.items()})
    for std in unreal_names():  # Mixamo names with any or no prefix
        table[std.split(":")[1].lower()] = std
    return table


_ALIASES = _aliases()


# Motion-capture conventions (BVH): CMU ASF names and Daz/Poser names, per side prefix l/r.
_MOCAP_BODY = {"hip": "Hips", "hips": "Hips", "pelvis": "Hips", "root": "Hips", "abdomen": "Spine", "lowerback": "Spine",
               "chest": "Spine1", "upperback": "Spine1", "chest2": "Spine2", "thorax": "Spine2", "neck": "Neck",
               "lowerneck": "Neck", "neck1": "Neck", "head": "Head"}
_MOCAP_LIMB = {"collar": "Shoulder", "clavicle": "Shoulder", "shldr": "Arm", "humerus": "Arm", "forearm": "ForeArm",
               "radius": "ForeArm", "hand": "Hand", "wrist": "Hand", "thigh": "UpLeg", "femur": "UpLeg", "shin": "Leg",
               "tibia": "Leg", "foot": "Foot", "toes": "ToeBase", "toe": "ToeBase", "thumb": "HandThumb1", "fingers": "HandMiddle1",
               **{f"{f}{i}": f"Hand{F}{i}" for f, F in (("thumb", "Thumb"), ("index", "Index"), ("mid", "Middle"),
                                                          ("ring", "Ring"), ("pinky", "Pinky")) for i in (1, 2, 3)}}


def motion_standard_name(name: str) -> str | None:
    """The standard bone for a BVH joint: Mixamo/MASS (``Character1_LeftArm``), CMU ASF (``lhumerus``) or Daz (``lShldr``)."""
    key = name.lower().split(":")[-1]
    if key in _MOCAP_BODY:
        return f"mixamorig:{_MOCAP_BODY[key]}"
    if key[:1] in "lr" and key[1:] in _MOCAP_LIMB:
        return f"mixamorig:{'Left' if key[0] == 'l' else 'Right'}{_MOCAP_LIMB[key[1:]]}"
    return standard_name(name) or standard_name(key.split("_", 1)[-1])


_MIRROR = [("Left", "Right"), ("left", "right"), (".L", ".R"), ("_L", "_R"), (".l", ".r"), ("_l", "_r"), ("L_", "R_")]


def mirror_names(names) -> list[str]:
    """Each joint's left/right partner by name (``LeftArm``/``RightArm``, ``Arm.L``/``Arm.R``, ``arm_l``/``arm_r``,
    ``ArmL``/``ArmR``); a joint without a partner in ``names`` is its own."""
    present = set(names)
    out = []
    for n in names:
        partner = n
        for a, b in _MIRROR:
            for x, y in ((a, b), (b, a)):
                if x in n and n.replace(x, y, 1) in present and n.replace(x, y, 1) != n:
                    partner = n.replace(x, y, 1)
                    break
            if partner != n:
                break
        if partner == n and n[-1:] in "LR" and n[:-1] + {"L": "R", "R": "L"}[n[-1]] in present:
            partner = n[:-1] + {"L": "R", "R": "L"}[n[-1]]
        out.append(partner)
    return out


# Which standard bone each standard bone points at in the rest pose.
_CHAIN = {"Hips": "Spine", "Spine": "Spine1", "Spine1": "Spine2", "Spine2": "Neck", "Neck": "Head",
          "Shoulder": "Arm", "Arm": "ForeArm", "ForeArm": "Hand", "Hand": "HandMiddle1",
          "UpLeg": "Leg", "Leg": "Foot", "Foot": "ToeBase"}


def chain_child_name(std: str) -> str | None:
    """The standard bone that ``std`` points at (``mixamorig:Hips`` -> ``mixamorig:Spine``); None for leaves."""
    bare = std.split(":")[-1]
    side = "Left" if bare.startswith("Left") else "Right" if bare.startswith("Right") else ""
    base = bare[len(side):]
    if base.startswith("Hand") and base[-1:] in "12" and len(base) > 4:
        nxt = base[:-1] + str(int(base[-1]) + 1)
    else:
        nxt = _CHAIN.get(base)
    if nxt is None:
        return None
    return f"mixamorig:{'' if nxt in _GENERIC_BODY.values() else side}{nxt}"
