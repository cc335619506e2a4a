"""Success on the graded worlds against their level and their layout's measures.

Each run's row carries its world's level and measures (sim/difficulty.py).  Here the
runs of each method are counted by level and by bins of each measure (fixed edges, so
that two evaluations' tables compare), with Wilson 95 % intervals: summary.json's
`graded`, the table under the evaluation's and the plot beside it (plots.py).
"""

from __future__ import annotations

from server.evaluation.stats import wilson_interval
from sim.graded import suite_level

# the bins of each measure: [low, high) edges, in the measure's unit
BINS = {
    "path_ratio": (1.0, 1.1, 1.3, 1.6, float("inf")),  # shortest free path / straight line
    "clearance_m": (0.0, 0.5, 0.8, 1.2, float("inf")),  # the way's bottleneck, m
    "visible": (0.0, 1.0, 2.0),  # 0 out of the start view or hidden, 1 seen from the start
    "sudden": (0.0, 1.0, 2.0, 3.0),  # obstacles events place
}


def graded_rows(rows: list[dict]) -> list[dict]:
    """The rows of graded worlds (a run that crashed has no level: its suite says it)."""
    return [r for r in rows if suite_level(r["suite"]) is not None]


def level_of(row: dict) -> int:
    return suite_level(row["suite"])


def _count(members: list[dict]) -> dict:
    reached = sum(1 for r in members if r["reached"])
    low, high = wilson_interval(reached, len(members))
    return {"runs": len(members), "reached": reached,
            "success_rate": round(reached / len(members), 4) if members else None,
            "success_95ci": [round(low, 4), round(high, 4)]}


def bin_label(edges: tuple[float, ...], i: int) -> str:
    low, high = edges[i], edges[i + 1]
    if high - low == 1.0 and float(low).is_integer():
        return f"{low:g}"
    return f">= {low:g}" if high == float("inf") else f"{low:g}-{high:g}"


def graded_success(rows: list[dict], methods: list[str]) -> dict:
    """Per method: its runs by level, and by each measure's bins (runs with measures)."""
    rows = graded_rows(rows)
    levels = sorted({level_of(r) for r in rows})
    table: dict = {"levels": levels, "bins": {k: [bin_label(e, i) for i in range(len(e) - 1)]
                                              for k, e in BINS.items()}, "methods": {}}
    for method in methods:
        mine = [r for r in rows if r["method"] == method]
        by_measure = {}
        for measure, edges in BINS.items():
            measured = [r for r in mine if r.get(measure) not in (None, "")]
            by_measure[measure] = [_count([r for r in measured
                                           if edges[i] <= float(r[measure]) < edges[i + 1]])
                                   for i in range(len(edges) - 1)]
        table["methods"][method] = {
            "by_level": {str(level): _count([r for r in mine if level_of(r) == level])
                         for level in levels},
            "by_measure": by_measure}
    return table


def format_graded_table(graded: dict) -> str:
    """Success by level, a Markdown table: reached/runs and the percentage with its CI."""
    levels = graded["levels"]
    lines = ["| method | " + " | ".join(f"level {level}" for level in levels) + " |",
             "|---" * (len(levels) + 1) + "|"]
    for method, counts in graded["methods"].items():
        cells = []
        for level in levels:
            c = counts["by_level"][str(level)]
            low, high = c["success_95ci"]
            cells.append(f"{c['reached']}/{c['runs']} {100 * c['success_rate']:.0f} % "
                         f"({100 * low:.0f}-{100 * high:.0f})" if c["runs"] else "-")
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def format_measure_table(graded: dict) -> str:
    """Success by each measure's bins, all levels together: reached/runs a cell."""
    lines = []
    for measure, labels in graded["bins"].items():
        lines += [f"| {measure} | " + " | ".join(labels) + " |", "|---" * (len(labels) + 1) + "|"]
        for method, counts in graded["methods"].items():
            cells = [f"{c['reached']}/{c['runs']}" if c["runs"] else "-"
                     for c in counts["by_measure"][measure]]
            lines.append(f"| {method} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines).rstrip()
