"""What every benchmark ends with: its markdown lines written to results/NAME.md, and printed."""

from __future__ import annotations

from pathlib import Path

RESULTS = Path(__file__).resolve().parent / "results"


def write_results(name: str, lines: list[str]) -> Path:
    """Write ``lines`` to results/``name``.md and print them; the path written."""
    out = RESULTS / f"{name}.md"
    out.write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return out
