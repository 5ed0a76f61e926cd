"""Means of `animatable eval`'s rows over a chosen group of characters (the page gives every character, the ones
trained on and the ones never trained on): body and finger joint errors, F1, CD-J2J, weight and deformation
errors and rest recovery, per input kind, from the eval's JSON.

    .venv/bin/python benchmarks/eval_groups.py docs/evaluation.json --group NAME [NAME ...]

The table is written to results/eval_groups.md only for the committed eval (docs/evaluation.json); the means of any
other eval's JSON (a candidate's, a scratch run's) are printed alone, so they never overwrite the cited table.
"""

import argparse
import json
from pathlib import Path

import numpy as np

from tables import write_results

COMMITTED = Path(__file__).resolve().parent.parent / "docs" / "evaluation.json"

COLUMNS = {"ours_joint_err_pct": "body joint err %", "ours_finger_err_pct": "finger joint err %", "ours_f1": "F1",
           "ours_cd_j2j": "CD-J2J %", "ours_weight_err": "weight err", "ours_deform_pct": "deformation %",
           "rest_recovery_pct": "rest recovery %"}
FINE = {"ours_f1", "ours_weight_err"}   # shown to three decimals, the percentages to two


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("eval_json", type=Path)
    parser.add_argument("--group", nargs="+", required=True, help="character names (file stems)")
    args = parser.parse_args()
    try:
        rows = json.loads(args.eval_json.read_text())["rows"]
    except (OSError, ValueError, KeyError) as err:
        raise SystemExit(f"{args.eval_json}: not an `animatable eval` JSON ({err})")
    missing = set(args.group) - {r["character"] for r in rows}
    if missing:
        raise SystemExit(f"{args.eval_json}: no rows for {sorted(missing)}")
    lines = [f"Command: `.venv/bin/python benchmarks/eval_groups.py {args.eval_json} --group {' '.join(args.group)}` "
             f"(the eval's machine: 2 CPU cores, no GPU). Means over {len(args.group)} characters.", "",
             "| input | " + " | ".join(COLUMNS.values()) + " |", "|---|" + "---|" * len(COLUMNS)]
    for kind in ("rest", "posed", "turned", "A-pose"):
        sel = [r for r in rows if r["input"] == kind and r["character"] in args.group]
        cells = [np.nanmean([r.get(k, np.nan) for r in sel]) if any(k in r for r in sel) else np.nan for k in COLUMNS]
        lines.append(f"| {kind} | " + " | ".join("" if np.isnan(c) else f"{c:.{3 if k in FINE else 2}f}"
                                                   for k, c in zip(COLUMNS, cells)) + " |")
    if args.eval_json.resolve() == COMMITTED:
        write_results("eval_groups", lines)
    else:
        print("\n".join(lines))


if __name__ == "__main__":
    main()
