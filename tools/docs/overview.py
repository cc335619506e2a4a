"""docs/results/overview.md, "Results at a glance": one row per result, from its file.

Each row reads a committed file (a golden transcript, a `qbo eval` summary, a `qbo bench`
record) and says which; a row whose file is absent, or whose benchmark row is not in it,
is left out rather than typed.  tools/docs/pages.py writes the page and the tests check
it is what the files generate.
"""

from __future__ import annotations

import json
from collections.abc import Callable, Iterator

from tools.docs.blocks import DOCS, REPO

GOLDEN = REPO / "tests" / "golden"


def _summary(name: str) -> dict | None:
    path = DOCS / name
    return json.loads(path.read_text()) if path.exists() else None


def _rows(summary: dict, **match) -> list[dict]:
    return [row for row in summary["table"]
            if all(row[key] == value for key, value in match.items())]


def _rate(row: dict) -> str:
    return f"{row['reached']}/{row['runs']} ({row['success_rate']:.0%})"


def _per_suite(summary: dict, method: str) -> str:
    return ", ".join(f"{row['suite']} {_rate(row)}" + (f" at noise {row['noise']:g}"
                                                        if len(summary["plan"]["noises"]) > 1
                                                        else "")
                     for row in _rows(summary, method=method))


def _transcript(name: str) -> tuple[int, float, str]:
    """A golden transcript's decisions (operators answered with a sensor block: every
    client line but looking_Qbo, as summary.json counts them), robot time at its end and
    end status."""
    lines = [line.split("\t") for line in (GOLDEN / name).read_text().splitlines()]
    decisions = sum(1 for _, side, text in lines
                    if side == "client" and not text.startswith("looking_Qbo"))
    time_s, _, status = lines[-1]
    return decisions, float(time_s), status


def _experiments() -> Iterator[tuple[str, str, str]]:
    for experiment in ("experiment1", "experiment2"):
        said = []
        for program, suffix in (("paper", ""), ("beliefs", "_beliefs")):
            name = f"{experiment}_seed1{suffix}.transcript"
            if (GOLDEN / name).exists():
                decisions, time_s, status = _transcript(name)
                said.append(f"`{program}`: {status} in {decisions} decisions, "
                            f"{time_s:.1f} s robot time")
        if said:
            yield (f"`qbo run {experiment}`, seed 1", "; ".join(said),
                   f"`tests/golden/{experiment}_seed1*.transcript`")


def _evaluations() -> Iterator[tuple[str, str, str]]:
    if paper := _summary("eval/paper100-summary.json"):
        yield ("`qbo eval`, 100 random worlds per suite, `paper`",
               _per_suite(paper, "paper") + f"; {paper['runs']} runs in "
               f"{paper['wall_time_s']:.0f} s with {paper['jobs']} workers",
               "`docs/eval/paper100-summary.json`")
    if beliefs := _summary("eval-beliefs/summary.json"):
        methods = beliefs["plan"]["methods"]
        yield ("the same worlds, other programs",
               "; ".join(f"`{m}` {_per_suite(beliefs, m)}" for m in methods),
               "`docs/eval-beliefs/summary.json`")
    if noise := _summary("eval-noise/summary.json"):
        yield ("stronger disturbances, 30 worlds per suite",
               "; ".join(f"`{m}` {_per_suite(noise, m)}" for m in noise["plan"]["methods"]),
               "`docs/eval-noise/summary.json`")
    if every := _summary("eval/summary.json"):
        agreement = every["paper_vs_paper_python"]
        yield ("`paper` (Prolog over TCP) against `paper-python` (its rules in Python)",
               f"the same operators on {agreement['equal']} of {agreement['compared']} "
               "compared worlds", "`docs/eval/summary.json`")
        for method in ("planner-strict", "planner-replan", "bug2"):
            rates = [row["success_rate"] for row in _rows(every, method=method)]
            if rates:
                yield (f"baseline `{method}`, 30 worlds per suite, noise 0 and 1",
                       f"reached {min(rates):.0%}-{max(rates):.0%} per suite and noise",
                       "`docs/eval/summary.json`")
    if missions := _summary("eval-mission/summary.json"):
        for row in missions["table"]:
            goals = row["goal_success"]
            yield (f"missions of 2-3 targets and home, `{row['method']}`",
                   f"complete {_rate(row)}; targets {goals['targets']['reached']} of "
                   f"{goals['targets']['planned']}, home {goals['home']['reached']} of "
                   f"{goals['home']['planned']}", "`docs/eval-mission/summary.json`")


def _eye() -> Iterator[tuple[str, str, str]]:
    path = DOCS / "eye" / "recogniser-report.json"
    if not path.exists():
        return
    for report in json.loads(path.read_text())["reports"]:
        classes = report["classes"]
        yield (f"recogniser `{report['method']}`, {report['images']} held-out images",
               "accuracy " + ", ".join(f"{name} {c['accuracy']:.3f}"
                                       for name, c in classes.items())
               + "; median bearing error " + ", ".join(
                   f"{c['bearing_error_median_deg']:.2f}°" for c in classes.values())
               + f"; targets called another target's class "
               f"{report['confusion_between_targets']:.1%}",
               "`docs/eye/recogniser-report.json`")


def _bench() -> Iterator[tuple[str, str, str]]:
    """The goal rows of every committed benchmark record, with their verdicts."""
    for path in sorted((DOCS / "bench").glob("*.json")):
        record = json.loads(path.read_text())
        for row in record["rows"]:
            if row["met"] is None or row["goal"] in ("", "reached"):
                continue  # a measurement without a goal, or one run of many
            verdict = "met" if row["met"] else "MISSED"
            commit = f" at {record['commit']}" if "commit" in record else ""
            yield (f"benchmark `{row['part']}`: {row['what'].strip()}",
                   f"{row['value']:.4g} {row['unit']} (goal {row['goal']}: {verdict})",
                   f"`docs/bench/{path.name}`, {record['date'][:10]}{commit}, "
                   f"{record['machine']['cpu']}")  # speed goals are the machine's too


SECTIONS: tuple[Callable[[], Iterator[tuple[str, str, str]]], ...] = (
    _experiments, _evaluations, _eye, _bench)


def overview(generated_by: str) -> str:
    lines = [generated_by, "# Results at a glance", "",
             "Every row is read from the committed file it names (the tables and their "
             "commands: [evaluation tables](tables.md), [benchmark results](bench.md)).", "",
             "| run | result | from |", "|---|---|---|"]
    for section in SECTIONS:
        lines += [f"| {what} | {result} | {source} |"
                  for what, result, source in section()]
    return "\n".join(lines) + "\n"
