"""Evaluation results as people read them: a Markdown page of tables (means, the paper's numbers beside ours,
per character) and PNG figures (per-character bars; a sheet of predicted vs true skeletons and weight maps)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..skeleton import load_skeleton
from .evaluate import A_POSE, VISUAL_BONES
from .skeleton_metrics import MATCH_TOLERANCE

PAPER_SKELETON = {"iou": 82.50, "precision": 81.07, "recall": 90.31, "cd_j2j": 4.49, "cd_j2b": 3.32, "cd_b2b": 1.58}
PAPER_ERRORS = {"weights": 4.70, "joints": 2.11, "poses": 13.6}


def _mean(rows, key):
    vals = [r[key] for r in rows if key in r and not (isinstance(r[key], float) and math.isnan(r[key]))]
    return float(np.mean(vals)) if vals else float("nan")


def markdown(rows: list[dict], synthetic: list[dict], meta: dict, figures: dict[str, str]) -> str:
    rest = [r for r in rows if r["input"] == "rest"]
    posed = [r for r in rows if r["input"] == "posed"]
    turned = [r for r in rows if r["input"] == "turned"]
    a_pose = [r for r in rows if r["input"] == "A-pose"]
    f = lambda x, d=2: "–" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{d}f}"
    L = ["# Evaluation", "",
         f"Command: `{meta['command']}`. Machine: {meta['machine']}. Weights: `{meta['weights']}`. "
         f"Data: {meta['data']} ({len(rest)} characters with a hips joint), each rigged from a rest input (its bind "
         f"pose, rig stripped), a posed input (seeded random pose at half the joint limits, its own per character, standing on the rest input's floor) and that posed input turned "
         f"the way files come (each character its own seeded one of the 24 quarter-turn orientations — Z-up, facing away, upside down, lying "
         f"— jittered up to 20°) and an A-pose input (the rest input with its upper arms hung {A_POSE:g}° below horizontal, as "
         f"characters are mostly modelled and generated); plus {len(synthetic)} "
         "held-out synthetic samples. Compared on the standard skeleton's bones each character has.", "",
         "Definitions: CD-J2J, CD-J2B, CD-B2B are symmetric Chamfer distances between joints and bone segments, in % of "
         "the longest side of the character's bounding box (as RigNet and the paper); bone matching pairs joints one to one "
         f"(Hungarian) and counts a pair within {100 * MATCH_TOLERANCE:.0f} % of that side; joint error is the mean "
         "distance of predicted to true bone heads in % of the character's height (body bones; fingers apart); weight "
         "error is the mean over vertices of ½·Σ|w−w_gt| (0 identical, 1 disjoint); deformation error is the mean vertex "
         "distance, % of height, between the rig under test and the true rig posed by the same 3 seeded joint rotations "
         "(up to 35°); rest recovery is the mean distance between the T-pose character recovered from the posed input and "
         "the one from the rest input, % of height.", "",
         "## Skeleton", "",
         "| method | input | IoU % | precision % | recall % | F1 | CD-J2J % | CD-J2B % | CD-B2B % | body joint err % | finger joint err % |",
         "|---|---|---|---|---|---|---|---|---|---|---|"]
    trained = set(meta.get("trained_on", ()))
    unseen = lambda sel: [r for r in sel if r["character"] not in trained] if trained else []
    n_unseen = len(unseen(rest))
    if trained:
        L[2] += (f" The weights were trained on {len(trained & {r['character'] for r in rest})} of these characters "
                 f"(marked † below); the rows \"never trained on\" score the other {n_unseen} alone.")
    for name, prefix, sel, kind in (("animatable", "ours", rest, "rest"), ("animatable", "ours", posed, "posed"),
                                    ("animatable", "ours", unseen(rest), f"rest, never trained on ({n_unseen})"),
                                    ("animatable", "ours", unseen(posed), f"posed, never trained on ({n_unseen})"),
                                    ("animatable", "ours", turned, "posed, turned"),
                                    ("animatable", "ours", a_pose, "A-pose"),
                                    ("animatable", "ours", unseen(a_pose), f"A-pose, never trained on ({n_unseen})"),
                                    ("animatable", "ours", synthetic, "synthetic held-out"),
                                    ("template scaled to the bbox (floor)", "template", rest, "rest")):
        if sel:
            m = lambda k: _mean(sel, f"{prefix}_{k}")
            L.append(f"| {name} | {kind} | {f(100 * m('iou'), 1)} | {f(100 * m('precision'), 1)} | {f(100 * m('recall'), 1)} | "
                     f"{f(m('f1'))} | {f(m('cd_j2j'))} | {f(m('cd_j2b'))} | {f(m('cd_b2b'))} | {f(m('joint_err_pct'))} | {f(m('finger_err_pct'))} |")
    p = PAPER_SKELETON
    L.append(f"| *paper (Make-It-Animatable), RigNet's humanoid test set — different data* | | {p['iou']} | {p['precision']} | "
             f"{p['recall']} | | {p['cd_j2j']} | {p['cd_j2b']} | {p['cd_b2b']} | *{PAPER_ERRORS['joints']} (Mixamo test split)* | |")
    L += ["", "## Skinning (rest inputs)", "",
          "| method | skeleton | weight error | deformation error % |", "|---|---|---|---|",
          f"| animatable, learned weights (default) | predicted | {f(_mean(rest, 'ours_weight_err'), 3)} | {f(_mean(rest, 'ours_deform_pct'))} |",
          *([f"| animatable, learned weights, never trained on ({n_unseen}) | predicted | "
             f"{f(_mean(unseen(rest), 'ours_weight_err'), 3)} | {f(_mean(unseen(rest), 'ours_deform_pct'))} |"] if trained else []),
          f"| animatable, `--weights heat` | predicted | {f(_mean(rest, 'ours_heat_weight_err'), 3)} | {f(_mean(rest, 'ours_heat_deform_pct'))} |",
          f"| animatable, `--weights blend` | predicted | {f(_mean(rest, 'ours_blend_weight_err'), 3)} | {f(_mean(rest, 'ours_blend_deform_pct'))} |",
          f"| bone heat (`animatable skin`) | true | {f(_mean(rest, 'heat_weight_err'), 3)} | {f(_mean(rest, 'heat_deform_pct'))} |"]
    if any("blender_weight_err" in r for r in rest):
        L.append(f"| Blender 3.4 automatic weights | true | {f(_mean(rest, 'blender_weight_err'), 3)} | {f(_mean(rest, 'blender_deform_pct'))} |")
    L += [f"| template skeleton + bone heat | template | {f(_mean(rest, 'template_weight_err'), 3)} | {f(_mean(rest, 'template_deform_pct'))} |",
          f"| animatable, learned | synthetic held-out | {f(_mean(synthetic, 'ours_weight_err'), 3)} | |",
          f"| *paper, Mixamo test split — different data and weight metric* | | *{PAPER_ERRORS['weights']} %* | |", "",
          "The baselines with the true skeleton score weights only; ours has to find the skeleton too, so its deformation "
          "error includes the skeleton's.", "",
          "## Pose-to-rest and speed", "",
          f"Posed inputs: body joint error {f(_mean(posed, 'ours_joint_err_pct'))} % of height (rest inputs "
          f"{f(_mean(rest, 'ours_joint_err_pct'))} %, posed and turned any way {f(_mean(turned, 'ours_joint_err_pct'))} %: "
          f"the turn search stood up {sum(r.get('turned_deg', 0) > 0 for r in turned)} of {len(turned)} turned inputs); rest recovery {f(_mean(posed, 'rest_recovery_pct'))} % of height "
          f"(paper's pose error on Mixamo: {PAPER_ERRORS['poses']} %, a different measure). A-posed inputs: body joint error "
          f"{f(_mean(a_pose, 'ours_joint_err_pct'))} %, rest recovery {f(_mean(a_pose, 'rest_recovery_pct'))} %. Rig time per character: "
          f"{f(_mean(rows, 'seconds'))} s mean, {f(max((r['seconds'] for r in rows), default=float('nan')))} s max "
          "(in process, model loaded once).", "",
          "## Per character", "",
          "| character | verts | bones | joint err rest | joint err posed | joint err A-pose | template | F1 rest | weight err | heat (true skel.) | "
          + ("Blender (true skel.) | " if any("blender_weight_err" in r for r in rest) else "") + "deform % | rest recovery % | s |",
          "|---|---|---|---|---|---|---|---|---|---|" + ("---|" if any("blender_weight_err" in r for r in rest) else "") + "---|---|---|"]
    for r in rest:
        q = next((x for x in posed if x["character"] == r["character"]), {})
        a = next((x for x in a_pose if x["character"] == r["character"]), {})
        line = (f"| {r['character']}{' †' if r['character'] in trained else ''} | {r['vertices']} | {r['bones']} | {f(r['ours_joint_err_pct'], 1)} | {f(q.get('ours_joint_err_pct'), 1)} | {f(a.get('ours_joint_err_pct'), 1)} | "
                f"{f(r['template_joint_err_pct'], 1)} | {f(r['ours_f1'])} | {f(r['ours_weight_err'], 3)} | {f(r['heat_weight_err'], 3)} | ")
        if "blender_weight_err" in r:
            line += f"{f(r['blender_weight_err'], 3)} | "
        line += f"{f(r['ours_deform_pct'])} | {f(q.get('rest_recovery_pct'))} | {f(r['seconds'])} |"
        L.append(line)
    L += ["", "## Per bone (rest inputs, mean over the characters that have the bone)", "",
          "| bone | characters | animatable % of height | template % of height |", "|---|---|---|---|"]
    names = load_skeleton("standard").names
    for k, name in enumerate(names):
        have = [r for r in rest if k in r["ours_bone_err_pct"]]
        if have:
            ours, floor = (np.mean([r[f"{p}_bone_err_pct"][k] for r in have]) for p in ("ours", "template"))
            L.append(f"| {name.split(':')[-1]} | {len(have)} | {f(ours, 1)} | {f(floor, 1)} |")
    L.append("")
    for title, path in figures.items():
        L += [f"![{title}]({path})", ""]
    return "\n".join(L)


def bars_png(path: Path, rows: list[dict]) -> Path:
    """Per-character bars: body joint error (rest, posed, template) and weight error (ours, heat, Blender)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rest = [r for r in rows if r["input"] == "rest"]
    posed = {r["character"]: r for r in rows if r["input"] == "posed"}
    names = [r["character"].replace("quaternius_", "q_").replace("m2m_human_", "m2m_") for r in rest]
    x = np.arange(len(rest))
    fig, axes = plt.subplots(2, 1, figsize=(11, 7), constrained_layout=True)
    series = [("animatable, rest", [r["ours_joint_err_pct"] for r in rest]),
              ("animatable, posed", [posed.get(r["character"], {}).get("ours_joint_err_pct", np.nan) for r in rest]),
              ("template (floor)", [r["template_joint_err_pct"] for r in rest])]
    for i, (label, vals) in enumerate(series):
        axes[0].bar(x + (i - 1) * 0.27, vals, 0.27, label=label)
    axes[0].axhline(3, color="k", lw=0.8, ls="--", label="target 3 %")
    axes[0].set_ylabel("body joint error, % of height")
    weights = [("animatable (predicted skeleton)", "ours_weight_err"), ("bone heat (true skeleton)", "heat_weight_err"),
               ("Blender (true skeleton)", "blender_weight_err")]
    weights = [w for w in weights if any(w[1] in r for r in rest)]
    for i, (label, key) in enumerate(weights):
        axes[1].bar(x + (i - (len(weights) - 1) / 2) * 0.27, [r.get(key, np.nan) for r in rest], 0.27, label=label)
    axes[1].set_ylabel("weight error (½·Σ|w−w_gt|)")
    for ax in axes:
        ax.set_xticks(x, names, rotation=25, ha="right", fontsize=8)
        ax.legend(fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def sheet_png(path: Path, rows: list[dict], n: int = 4) -> Path:
    """For ``n`` characters (rest inputs): predicted (red) vs true (green) skeleton, and for two bones the predicted and
    true weights as heat maps, front view."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    parents = load_skeleton("standard").parents
    picks = [r for r in rows if "_visual" in r][:n]
    cols = 1 + 2 * len(VISUAL_BONES)
    fig, axes = plt.subplots(len(picks), cols, figsize=(2.2 * cols, 2.8 * len(picks)), squeeze=False)
    for i, r in enumerate(picks):
        v = r["_visual"]
        pts, mask = v["vertices"], v["mask"]
        sub = np.random.default_rng(0).choice(len(pts), min(len(pts), 6000), replace=False)
        for j in range(cols):
            ax = axes[i, j]
            ax.set_aspect("equal")
            ax.axis("off")
            if j == 0:
                ax.scatter(pts[sub, 0], pts[sub, 1], s=0.3, c="0.8")
                for heads, colour in ((v["truth_heads"], "g"), (v["heads"], "r")):
                    for k, p in enumerate(parents):
                        if p >= 0 and mask[k] and mask[p]:
                            ax.plot(heads[[p, k], 0], heads[[p, k], 1], colour, lw=1)
                ax.set_title(r["character"][:22], fontsize=7)
            else:
                b, truth = (j - 1) // 2, (j - 1) % 2 == 1
                w = (v["truth_weights"] if truth else v["weights"])[:, b]
                ax.scatter(pts[sub, 0], pts[sub, 1], s=0.3, c=w[sub], cmap="inferno", vmin=0, vmax=1)
                ax.set_title(f"{VISUAL_BONES[b].split(':')[1]} {'true' if truth else 'predicted'}", fontsize=7)
    fig.suptitle("red: predicted skeleton, green: the character's own; weight maps: predicted vs true", fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
