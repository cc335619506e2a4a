"""Success on graded worlds by level and by the layout's measures (grades.py)."""

import csv

import pytest

from server.evaluation.grades import BINS, format_graded_table, graded_success
from server.evaluation.harness import EvalOptions, evaluate, plan_jobs
from sim.generator import random_scenario


def _row(method, level, reached, **measures):
    return {"suite": f"graded-{level}", "method": method, "reached": reached, **measures}


def test_runs_are_counted_by_level_and_by_each_measures_bin():
    rows = [_row("paper", 1, True, path_ratio=1.05, clearance_m=0.9, visible=1.0, sudden=0.0),
            _row("paper", 1, False, path_ratio=1.2, clearance_m=0.6, visible=0.0, sudden=0.0),
            _row("paper", 5, False, path_ratio=1.7, clearance_m=0.4, visible=0.0, sudden=2.0),
            _row("paper", 5, False),  # a run that crashed: a level, no measures
            {"suite": "static", "method": "paper", "reached": True}]  # not graded
    graded = graded_success(rows, ["paper"])
    counts = graded["methods"]["paper"]
    assert graded["levels"] == [1, 5]
    assert {k: (c["reached"], c["runs"]) for k, c in counts["by_level"].items()} == \
        {"1": (1, 2), "5": (0, 2)}
    assert [(c["reached"], c["runs"]) for c in counts["by_measure"]["path_ratio"]] == \
        [(1, 1), (0, 1), (0, 0), (0, 1)]
    assert [c["runs"] for c in counts["by_measure"]["sudden"]] == [2, 0, 1]
    assert graded["bins"]["sudden"] == ["0", "1", "2"]
    assert graded["bins"]["clearance_m"][-1] == f">= {BINS['clearance_m'][-2]:g}"
    table = format_graded_table(graded)
    assert "| paper | 1/2 50 % (9-91) | 0/2 0 % (0-66) |" in table, table


@pytest.mark.slow  # an evaluation of whole runs (pyproject.toml's markers)
def test_a_graded_evaluation_writes_each_worlds_measures_and_the_graded_summary(tmp_path):
    jobs = plan_jobs(["graded-1", "graded-2"], 1, 7, ["paper-python"], [1.0])
    summary = evaluate(jobs, tmp_path, EvalOptions(jobs=2), progress=None)
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    for row in rows:
        world = dict(random_scenario(7, row["suite"]).difficulty)
        assert {k: float(row[k]) for k in world} == world, row
    by_level = summary["graded"]["methods"]["paper-python"]["by_level"]
    assert sorted(by_level) == ["1", "2"] and all(c["runs"] == 1 for c in by_level.values())
    assert (tmp_path / "graded.png").stat().st_size > 10_000
