"""Writes animatable/skeletons/{standard,ears_tail}.json from the CC0 MPFB2 `mixamo` rig shipped in `anny`.

    .venv/bin/python tools/make_skeleton_specs.py

The template is the MPFB2 base body's T-pose, turned from Blender's Z-up/-Y-forward into glTF's Y-up/+Z-forward,
mirrored so left and right agree exactly, with the hips on the vertical axis.
"""

import json
from pathlib import Path

import numpy as np

import anny

OUT = Path(__file__).resolve().parents[1] / "animatable" / "skeletons"
RIG = Path(anny.__file__).parent / "data/mpfb2/rigs/standard/rig.mixamo.json"
SIDED = ["Shoulder", "Arm", "ForeArm", "Hand"] + [f"Hand{f}{i}" for f in ("Thumb", "Index", "Middle", "Ring", "Pinky") for i in (1, 2, 3)]
LEGS = ["UpLeg", "Leg", "Foot", "ToeBase"]
ORDER = (["Hips", "Spine", "Spine1", "Spine2", "Neck", "Head"] + [f"Left{b}" for b in SIDED] + [f"Right{b}" for b in SIDED]
         + [f"Left{b}" for b in LEGS] + [f"Right{b}" for b in LEGS])
CONNECTED = {"Spine", "Spine1", "Spine2", "Neck", "Head", "Arm", "ForeArm", "Hand", "Leg", "Foot", "ToeBase"}


def y_up(p):
    x, y, z = p
    return np.array([x, z, -y])


def standard_spec() -> dict:
    rig = json.loads(RIG.read_text())["bones"]
    get = lambda n, end: y_up(rig[f"mixamorig:{n}"][end]["default_position"])
    heads = {n: get(n, "head") for n in ORDER}
    tails = {n: get(n, "tail") for n in ORDER}
    for table in (heads, tails):  # mirror-average the sides and centre the midline
        for n in ORDER:
            if n.startswith("Left"):
                r = "Right" + n[4:]
                avg = (table[n] + table[r] * [-1, 1, 1]) / 2
                table[n], table[r] = avg, avg * [-1, 1, 1]
            elif not n.startswith("Right"):
                table[n] = table[n] * [0, 1, 1]
    lift = -min(t[1] for t in list(heads.values()) + list(tails.values()))  # soles on y = 0
    bones = []
    for n in ORDER:
        base = n.removeprefix("Left").removeprefix("Right")
        parent = rig[f"mixamorig:{n}"]["parent"] or None
        finger = base.startswith("Hand") and base != "Hand"
        conn = base in CONNECTED or (finger and base[-1] in "23")
        child_of_me = [m for m in ORDER if rig[f"mixamorig:{m}"]["parent"] == f"mixamorig:{n}"]
        if conn and parent:  # connected bones start exactly where the parent ends
            heads[n] = tails[parent.split(":")[1]]
        end = None
        if not child_of_me:
            side = n[: len(n) - len(base)]
            end = {"Head": "HeadTop_End", "ToeBase": f"{side}Toe_End"}.get(base) or f"{n[:-1]}4"
            end = f"mixamorig:{end}"
        bones.append({"name": f"mixamorig:{n}", "parent": parent,
                      "head": np.round(heads[n] + [0, lift, 0], 5).tolist(),
                      "tail": np.round(tails[n] + [0, lift, 0], 5).tolist(),
                      "connect": conn, "finger": finger, "end": end})
    sym = [[f"mixamorig:Left{b}", f"mixamorig:Right{b}"] for b in SIDED + LEGS]
    par = []
    for side in ("Left", "Right"):
        par.append([f"mixamorig:{side}{b}" for b in ("Arm", "ForeArm", "Hand")])
        par.append([f"mixamorig:{side}{b}" for b in ("UpLeg", "Leg")])
        par += [[f"mixamorig:{side}Hand{f}{i}" for i in (1, 2, 3)] for f in ("Index", "Middle", "Ring", "Pinky")]
        par.append([f"mixamorig:{side}HandThumb{i}" for i in (2, 3)])
    return {"name": "mixamo-52", "bones": bones, "symmetry": sym, "parallel": par}


def ears_tail_spec(standard: dict) -> dict:
    by = {b["name"]: np.array(b["head"]) for b in standard["bones"]}
    tail_of = {b["name"]: np.array(b["tail"]) for b in standard["bones"]}
    top, hips = tail_of["mixamorig:Head"], by["mixamorig:Hips"]
    bones = []
    for side, sx in (("Left", 1), ("Right", -1)):
        root = top + [sx * 0.05, -0.04, 0.0]
        step = np.array([sx * 0.03, 0.09, -0.01])
        for i in (1, 2):
            bones.append({"name": f"{side}Ear{i}", "parent": "mixamorig:Head" if i == 1 else f"{side}Ear1",
                          "head": np.round(root + (i - 1) * step, 5).tolist(), "tail": np.round(root + i * step, 5).tolist(),
                          "connect": i > 1, "end": f"{side}Ear_End" if i == 2 else None})
    root, step = hips + [0, -0.05, -0.12], np.array([0.0, -0.04, -0.1])
    for i in range(1, 6):
        bones.append({"name": f"Tail{i}", "parent": "mixamorig:Hips" if i == 1 else f"Tail{i - 1}",
                      "head": np.round(root + (i - 1) * step, 5).tolist(), "tail": np.round(root + i * step, 5).tolist(),
                      "connect": i > 1, "end": "Tail_End" if i == 5 else None})
    return {"name": "mixamo-52-ears-tail", "extends": "standard", "bones": bones,
            "symmetry": [["LeftEar1", "RightEar1"], ["LeftEar2", "RightEar2"]],
            "parallel": [["LeftEar1", "LeftEar2"], ["RightEar1", "RightEar2"]]}


if __name__ == "__main__":
    std = standard_spec()
    OUT.mkdir(exist_ok=True)
    (OUT / "standard.json").write_text(json.dumps(std, indent=1) + "\n")
    (OUT / "ears_tail.json").write_text(json.dumps(ears_tail_spec(std), indent=1) + "\n")
    print(f"wrote {OUT / 'standard.json'} ({len(std['bones'])} bones) and {OUT / 'ears_tail.json'}")
