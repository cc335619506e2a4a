"""`--part eval`, `scaling`, `suite`: `qbo eval` on the local pool and on Dask, its scaling
with workers.
"""

from __future__ import annotations

import time
from pathlib import Path

from server.bench.rows import Row


def _evaluate_or_stop(jobs_list, out: Path, engine: str = "local", jobs: int = 2,
                      pictures: bool = False) -> dict:
    """An evaluation with `jobs` workers (and its plots, with `pictures`); Ctrl-C stops the
    benchmark, not just this evaluation (evaluate() turns it into an interrupted record
    and returns)."""
    from server.evaluation.harness import EvalOptions, evaluate

    summary = evaluate(jobs_list, out, EvalOptions(jobs=jobs, pictures=pictures,
                                                   engine=engine), progress=None)
    if summary["interrupted"]:
        raise KeyboardInterrupt
    return summary


def bench_evaluation(n: int = 5) -> list[Row]:
    """A short `qbo eval`: paper and paper-python on n worlds per suite, 2 workers."""
    import tempfile

    from server.evaluation.harness import plan_jobs

    jobs_list = plan_jobs(["static", "dynamic"], n, 1, ["paper", "paper-python"], [1.0])
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        summary = _evaluate_or_stop(jobs_list, Path(tmp))
        wall = time.perf_counter() - started
    rows = []
    for group in summary["table"]:
        if group["method"] == "paper":
            rate = group["success_rate"]
            rows.append(Row("eval", f"paper reaches the target, {group['suite']} (n={n})",
                            100 * rate, "%", ">= 90", None, rate >= 0.9))
    walls = {g["method"]: g["median_wall_s"] for g in summary["table"]
             if g["suite"] == "static"}
    # 4n runs ran two at a time; a paper run costs about what a paper-python one does
    per_hundred = 100 * wall / len(jobs_list)
    rows += [
        Row("eval", f"{len(jobs_list)} runs, 2 workers", wall, "s wall"),
        Row("eval", "projected: 100 runs of a suite, 2 workers", per_hundred, "s wall",
            "<= 600", None, per_hundred <= 600),
        Row("eval", "paper run, median (static)", walls["paper"], "s wall", "",
            walls["paper"] / walls["paper-python"]),
        Row("eval", "paper-python run, median (static)", walls["paper-python"], "s wall"),
        Row("eval", "operators equal, paper vs paper-python",
            summary["paper_vs_paper_python"]["equal"], "worlds",
            f"= {summary['paper_vs_paper_python']['compared']}", None,
            not summary["paper_vs_paper_python"]["different"]),
    ]
    return rows


def _noop(task: int) -> int:
    """A task that does nothing: what is left of its time is the engine's."""
    return task


SCALING_RUNS = 12  # paper-python, static and dynamic seeds 1-6


def bench_scaling() -> list[Row]:
    """Runs per second with 1 and 2 workers, per engine, in the steady state (from
    each worker's first run end to the last end: the engine's start-up and the
    workers' imports are paid once a run, and shown apart); each engine's own cost per
    task (a task that does nothing), as a share of a median run."""
    import tempfile

    from server.evaluation.cluster import ENGINES, run_tasks
    from server.evaluation.harness import plan_jobs, run_job

    jobs_list = plan_jobs(["static", "dynamic"], SCALING_RUNS // 2, 1, ["paper-python"],
                          [1.0])
    rows, run_walls = [], []
    for engine in ENGINES:
        rates = {}
        for workers in (1, 2):
            ends: list[float] = []

            def on_end(_task, end, ends=ends) -> None:
                ends.append(time.perf_counter())
                if end.ok:
                    run_walls.append(end.value["row"]["wall_time_s"])

            with tempfile.TemporaryDirectory() as tmp:
                started = time.perf_counter()
                run_tasks(engine, [(job, tmp) for job in jobs_list], run_job, jobs=workers,
                          timeout_s=300, on_end=on_end)
            rates[workers] = (len(ends) - workers) / (ends[-1] - ends[workers - 1])
            rows.append(Row("scaling", f"{engine}: {workers} worker(s), steady state",
                            rates[workers], "runs/s"))
            rows.append(Row("scaling", f"{engine}: {workers} worker(s), start to first end",
                            ends[0] - started, "s wall"))
        speedup = rates[2] / rates[1]
        rows.append(Row("scaling", f"{engine}: 2 workers over 1", speedup, "x", ">= 1.8",
                        None, speedup >= 1.8))
    run_s = sorted(run_walls)[len(run_walls) // 2]
    tasks = 200
    for engine in ENGINES:
        run_tasks(engine, [0], _noop, jobs=1, timeout_s=60, on_end=lambda *_: None)  # warm
        started = time.perf_counter()
        run_tasks(engine, range(tasks), _noop, jobs=1, timeout_s=60, on_end=lambda *_: None)
        per_task = (time.perf_counter() - started) / tasks
        share = 100 * per_task / run_s
        rows.append(Row("scaling", f"{engine}: {1000 * per_task:.1f} ms a task ({tasks} no-op "
                                   "tasks, start-up incl.)", share, "% of run", "<= 2",
                        None, share <= 2))
    rows.append(Row("scaling", "paper-python run, median", run_s, "s wall"))
    return rows


def bench_suite(n: int = 100) -> list[Row]:
    """A whole `paper` suite (n static worlds, plots drawn) with 2 workers, on each engine
    in turn, and with 1 on the local pool: the wall time against its ceiling, the runs' own wall
    times (summary.json's, the episodes) shared by the workers, and 2 workers over 1."""
    import tempfile

    from server.evaluation.cluster import ENGINES
    from server.evaluation.harness import plan_jobs

    jobs_list = plan_jobs(["static"], n, 1, ["paper"], [1.0])
    rows, walls = [], {}
    for engine, jobs in [(engine, 2) for engine in ENGINES] + [("local", 1)]:
        with tempfile.TemporaryDirectory() as tmp:
            started = time.perf_counter()
            summary = _evaluate_or_stop(jobs_list, Path(tmp), engine=engine, jobs=jobs,
                                        pictures=True)  # as `qbo eval` draws them
            wall = walls[engine, jobs] = time.perf_counter() - started
            runs_s = sum(float(row["wall_time_s"]) for row in _rows(Path(tmp)))
        reached = summary["table"][0]["reached"]
        ceiling = runs_s / jobs
        rows += [Row("suite", f"{engine}: {n} paper runs, {jobs} worker(s) ({reached} reached)",
                     wall, "s wall", "<= 300" if jobs == 2 else "", None,
                     wall <= 300 if jobs == 2 else None),
                 Row("suite", f"  {engine}, {jobs}: the runs' own wall times / {jobs}", ceiling,
                     "s wall", "wall <= 1.15 x this", wall / ceiling, wall <= 1.15 * ceiling)]
    speedup = walls["local", 1] / walls["local", 2]
    rows.append(Row("suite", "local: 2 workers over 1", speedup, "x", ">= 1.9", None,
                    speedup >= 1.9))
    return rows


def _rows(out: Path) -> list[dict]:
    import csv

    with (out / "results.csv").open() as results:
        return list(csv.DictReader(results))
