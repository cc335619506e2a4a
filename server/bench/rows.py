"""A benchmark's rows: (what, value, unit, goal, ratio to a ceiling measured in the same
run), and the table they print as.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Row:
    part: str
    what: str
    value: float
    unit: str
    goal: str = ""
    ratio: float | None = None  # value / ceiling measured in the same run
    met: bool | None = None


def format_table(rows: list[Row]) -> str:
    lines = [f"{'part':<10} {'what':<40} {'value':>12} {'unit':<12} {'ratio':>6}  goal",
             "-" * 100]
    for row in rows:
        ratio = "" if row.ratio is None else f"{row.ratio:.2f}"
        verdict = "" if row.met is None else ("  met" if row.met else "  MISSED")
        lines.append(f"{row.part:<10} {row.what:<40} {row.value:>12.4g} {row.unit:<12} "
                     f"{ratio:>6}  {row.goal}{verdict}")
    return "\n".join(lines)
