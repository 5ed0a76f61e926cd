"""What the benchmarks share: where the dev set lies (`--data` defaults to it), and the ending every one has — its
markdown lines written to results/NAME.md, and printed."""

from __future__ import annotations

from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"
DEV_SET = Path(__file__).resolve().parent.parent.parent / "shared/data/characters/humanoid"  # ../shared beside the repo


def write_results(name: str, lines: list[str]) -> Path:
    """Write ``lines`` to results/``name``.md and print them; the path written."""
    out = RESULTS / f"{name}.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return out
