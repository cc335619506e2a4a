"""`qbo eval`: the supervised workers, the record, and short real evaluations."""

import csv
import json
import os
import subprocess
import sys

import pytest

from server.evaluation.harness import EvalOptions, evaluate, format_table, plan_jobs
from server.evaluation.stats import wilson_interval
from server.evaluation.workers import WorkerFailure, run_supervised
from sim.host.machine import source_commit
from tests.support.workloads import fake_episode, flaky_work


@pytest.mark.slow
def test_a_crashed_failed_or_hung_task_is_recorded_and_the_rest_go_on():
    ends = {}
    # the timeout counts a fresh worker's imports (seconds on a loaded machine): keep it wide
    run_supervised(range(8), flaky_work, jobs=2, timeout_s=20.0,
                   on_end=lambda task, end: ends.setdefault(task, end))
    failures = {task: end.failure for task, end in ends.items()}
    assert failures == {0: None, 1: None, 2: WorkerFailure.CRASHED, 3: WorkerFailure.ERROR,
                        4: WorkerFailure.HUNG, 5: None, 6: None, 7: None}, ends
    assert "exit code 3" in ends[2].error
    assert "task 3 failed" in ends[3].error
    assert [ends[t].value for t in (0, 1, 5, 6, 7)] == [0, 10, 50, 60, 70]


def test_an_evaluation_records_a_crashed_run_and_finishes(tmp_path):
    jobs = plan_jobs(["static"], 3, 1, ["bug2"], [1.0])
    summary = evaluate(jobs, tmp_path, EvalOptions(jobs=2), work=fake_episode, progress=None)
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert [(r["seed"], r["status"]) for r in rows] == [("1", "reached"), ("2", "crashed"),
                                                        ("3", "reached")], rows
    assert "exit code 9" in rows[1]["error"]
    assert summary["table"][0]["reached"] == 2 and summary["table"][0]["runs"] == 3
    # when, where and on what code, for the pages that show it (tools/docs/pages.py)
    assert summary["date"][:4] >= "2026" and summary["machine"]["cores"] == str(os.cpu_count())
    assert summary["commit"] == source_commit() != "unknown"
    for picture in ("success_rate.png", "time_to_goal.png", "trajectories_static.png"):
        assert (tmp_path / picture).stat().st_size > 1000, picture


def test_bad_evaluation_arguments_are_named():
    with pytest.raises(ValueError, match="unknown method 'nope'"):
        plan_jobs(["static"], 1, 1, ["nope"], [1.0])
    with pytest.raises(ValueError, match="unknown suite"):
        plan_jobs(["windy"], 1, 1, ["paper"], [1.0])
    with pytest.raises(ValueError, match="noise"):
        plan_jobs(["static"], 1, 1, ["paper"], [float("nan")])
    done = subprocess.run([sys.executable, "-m", "server.cli", "eval", "--method", "nope"],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "unknown method 'nope'" in done.stderr, done.stderr


def test_wilson_interval():
    assert wilson_interval(0, 0) == (0.0, 0.0)
    low, high = wilson_interval(9, 10)
    assert 0.59 < low < 0.60 and 0.98 < high < 0.99  # the textbook figures for 9/10
    assert wilson_interval(10, 10)[1] == 1.0


@pytest.mark.dask
@pytest.mark.slow
@pytest.mark.xdist_group("dask")
def test_a_short_real_evaluation_agrees_and_repeats_on_dask(tmp_path):
    """paper and paper-python on a world agree operator for operator (on more worlds in
    test_paper_python); a baseline runs (each on its own in test_baselines); the same seed
    gives the same results, also when Dask schedules the episodes."""
    jobs = plan_jobs(["static"], 1, 3, ["paper", "paper-python"], [1.0]) \
        + plan_jobs(["dynamic"], 1, 5, ["bug2"], [1.0])
    first = evaluate(jobs, tmp_path / "a", EvalOptions(jobs=2, pictures=False), progress=None)
    again = evaluate([jobs[0], jobs[-1]], tmp_path / "b",
                     EvalOptions(jobs=2, pictures=False, engine="dask"), progress=None)
    assert again["engine"] == "dask"
    table = format_table(first)
    assert first["paper_vs_paper_python"] == {"compared": 1, "equal": 1, "different": []}, table
    rows = {(r["seed"], r["method"]): r for r in csv.DictReader((tmp_path / "a" /
                                                                 "results.csv").open())}
    assert len(rows) == 3 and all(r["status"] for r in rows.values()), table
    repeated = list(csv.DictReader((tmp_path / "b" / "results.csv").open()))
    for row in repeated:
        before = rows[(row["seed"], row["method"])]
        same = {k: v for k, v in row.items() if k != "wall_time_s"}
        assert same == {k: v for k, v in before.items() if k != "wall_time_s"}, (before, row)
    episode = tmp_path / "a" / "runs" / "static-3-paper-noise1"
    assert json.loads((episode / "summary.json").read_text())["status"] == rows[("3", "paper")][
        "status"]
    assert (episode / "transcript.txt").exists() and (episode / "operators.txt").exists()
