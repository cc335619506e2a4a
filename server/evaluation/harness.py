"""`qbo eval`: every method on the same randomized worlds, in parallel, with a record.

The worlds come from sim/generator.py (seeds S, S+1, ...; one list per suite), so the same
seed gives the same worlds and, PyBullet being deterministic, the same results (wall times
aside).  Each run runs in a supervised worker process (server/evaluation/workers.py),
scheduled by the local pool or by Dask (server/evaluation/cluster.py); a crash or a hang
is recorded as that run's status and the evaluation goes on.  What the evaluation's
folder holds (results.csv appended as runs end, paths.jsonl, summary.json, the plots,
runs/ with each run's record, workers.log) is said on docs/tutorials/evaluate.md.
"""

from __future__ import annotations

import csv
import functools
import hashlib
import json
import math
import os
import sys
import time
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path

from server.actions.summary import MissionSummary
from server.evaluation.cluster import check_engine, run_tasks
from server.evaluation.goals import NOT_TRIED, goal_success
from server.evaluation.grades import graded_rows, graded_success
from server.evaluation.methods import get_method, method_names, policy_method, program_method
from server.evaluation.record import EvalRecord, write_rows
from server.evaluation.stats import median, wilson_interval
from server.evaluation.workers import TaskEnd
from sim.errors import UsageError
from sim.generator import SUITES
from sim.host.files import write_atomically
from sim.host.machine import describe_machine, source_commit
from sim.scenario import DIFFICULTY_KEYS

COLUMNS = ("suite", "seed", "method", "noise", "status", "reached", "decisions",
           "sim_time_s", "wall_time_s", "path_length_m", "collisions", "start_distance_m",
           "final_distance_m", "odometry_heading_error_deg", "goals", "goals_reached",
           "goal_statuses", "operators_sha1", "error", *DIFFICULTY_KEYS)
RUN_TIMEOUT_S = 300.0  # wall seconds; a run that takes longer has hung


@dataclass(frozen=True)
class Job:
    suite: str
    seed: int
    method: str
    noise: float
    program: str = ""  # a user's decision program (its path); `method` is then its name
    mcap: bool = False  # also write the run's run.mcap (qbo eval --mcap)
    policy: str = ""  # or a Gymnasium policy (policies.py's SPEC), `method` its name

    @property
    def key(self) -> str:
        return f"{self.suite}-{self.seed}-{self.method}-noise{self.noise:g}"


def plan_jobs(suites: list[str], n: int, seed: int, methods: list[str],
              noises: list[float], programs: list[str] | None = None,
              mcap: bool = False, policies: list[str] | None = None) -> list[Job]:
    """Every (world, method) pair: the registered `methods`, then each decision program
    of `programs` (paths; a method named after its file), then each Gymnasium policy of
    `policies` (policies.py); each also writing its run.mcap when `mcap`."""
    named: dict[str, str] = {}
    for path in programs or []:
        method = program_method(path)  # raises for a bad file or a name already taken
        if method.name in named:
            raise UsageError(f"two --program files are both named {method.name!r}: "
                             f"{named[method.name]} and {path}")
        named[method.name] = str(Path(path).resolve())
    acting: dict[str, str] = {}
    for spec in policies or []:
        method = policy_method(spec)  # raises for what loads no policy or a taken name
        if method.name in named or method.name in acting:
            raise UsageError(f"two --program or --policy are both named {method.name!r}")
        acting[method.name] = str(Path(spec).resolve()) if spec.endswith(".npz") else spec
    for suite in suites:
        if suite not in SUITES:
            raise UsageError(f"unknown suite {suite!r}, expected one of {', '.join(SUITES)}")
    for method in methods:
        if method not in method_names():
            raise UsageError(f"unknown method {method!r}, expected one of "
                             f"{', '.join(method_names())}")
        if "mission" in suites and not get_method(method).missions:
            raise UsageError(f"method {method!r} does not run the mission suite (missions "
                             "of several goals): the decision programs do, e.g. paper, "
                             "beliefs or --program FILE.pl")
    if n < 1:
        raise UsageError(f"--n must be at least 1, not {n}")
    for noise in noises:
        if not (math.isfinite(noise) and noise >= 0):
            raise UsageError(f"--noise must be a finite scale >= 0, not {noise}")
    if "mission" in suites and acting:
        raise UsageError("a --policy navigates to one target: the mission suite is the "
                         "decision programs'")
    pairs = [(method, "", "") for method in methods] + \
        [(name, path, "") for name, path in named.items()] + \
        [(name, "", spec) for name, spec in acting.items()]
    return [Job(suite, seed + i, method, noise, program, mcap, policy) for noise in noises
            for suite in suites for i in range(n) for method, program, policy in pairs]


# ------------------------------------------------------------------ in a worker

@functools.cache
def _worker_recognizer(out: str):
    """A worker process's first task sets it up: its output into the record's
    workers.log, the trained eye loaded once for all its runs."""
    from classifier.recognizer import load_or_train

    _quiet_into(Path(out) / "workers.log")
    return load_or_train("svm")


def run_job(job_and_out: tuple[Job, str]) -> dict:
    """One run (in a worker process): its results.csv row, path and operators."""
    from server.evaluation.methods import run_method
    from sim.generator import random_scenario
    from sim.scenario_file import dump_scenario

    job, out = job_and_out
    recognizer = _worker_recognizer(out)
    scenario = random_scenario(job.seed, job.suite, job.noise)
    folder = Path(out) / "runs" / job.key
    run = run_method(job.method, scenario, recognizer, folder, program=job.program,
                     mcap=job.mcap, policy=job.policy)
    write_atomically(folder / "operators.txt", "".join(f"{op}\n" for op in run.operators))
    # the world itself, so that `qbo run FOLDER/scenario.toml` runs it again
    write_atomically(folder / "scenario.toml", dump_scenario(scenario))
    s = run.summary
    goals = s.per_goal if isinstance(s, MissionSummary) else [s]  # a single target: one
    row = {**_job_fields(job), "status": s.status, "reached": s.reached,
           "decisions": s.decisions, "sim_time_s": s.robot_time_s,
           "wall_time_s": s.wall_time_s, "path_length_m": s.path_length_m,
           "collisions": s.collisions, "start_distance_m": goals[-1].start_distance_m,
           "final_distance_m": goals[-1].final_distance_m,
           "odometry_heading_error_deg": s.odometry_heading_error_deg,
           "goals": len(scenario.goals), "goals_reached": sum(g.reached for g in goals),
           "goal_statuses": " ".join(
               f"{goal}:{goals[i].status if i < len(goals) else NOT_TRIED}"
               for i, goal in enumerate(scenario.goals)),
           "operators_sha1": hashlib.sha1("\n".join(run.operators).encode()).hexdigest()[:12],
           "error": run.error.splitlines()[0] if run.error else "",
           **dict(scenario.difficulty)}  # a graded world's level and measures
    return {"row": row, "path": run.path,
            "goals": [list(scenario.goal_position(goal)) for goal in scenario.goals]}


def _quiet_into(log: Path) -> None:
    """Send this worker's fd 1 and 2 (PyBullet prints from C) to a log, not the terminal
    where the progress bar is."""
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("a") as file:
        os.dup2(file.fileno(), 1)
        os.dup2(file.fileno(), 2)


def _job_fields(job: Job) -> dict:
    return {"suite": job.suite, "seed": job.seed, "method": job.method, "noise": job.noise}


# ------------------------------------------------------------------ the supervisor

@dataclass(frozen=True)
class EvalOptions:
    """Where and how an evaluation runs."""

    jobs: int = 2  # workers
    timeout_s: float = RUN_TIMEOUT_S  # a run's bound (wall), then it is `hung`
    pictures: bool = True  # the plots of the record
    engine: str = "local"  # cluster.ENGINES
    address: str | None = None  # a running Dask scheduler's (engine dask)
    fresh: bool = False  # start afresh in a folder that holds another evaluation


def evaluate(jobs_list: list[Job], out: Path, options: EvalOptions = EvalOptions(), *,
             work=run_job, progress=sys.stderr) -> dict:
    """Run every job (`work(job, out)`, run_job unless a test says) as `options` say, but
    those an earlier evaluation of the same plan in `out` finished (record.py); write the
    record of the whole plan in `out`; return summary.json's content."""
    jobs, engine, address = options.jobs, options.engine, options.address
    check_engine(engine, address)  # before the record folder is made
    record = EvalRecord(out, jobs_list, fresh=options.fresh)  # a different plan: refused
    todo = [job for job in jobs_list if job.key not in record.done]
    if record.done and progress is not None:
        print(f"qbo eval: {len(record.done)} of {len(jobs_list)} runs were done in {out} "
              f"already; running the other {len(todo)}", file=progress, flush=True)
    results_path = out / "results.csv"
    _write_rows(results_path, [entry["row"] for entry in record.done.values()])
    started = time.perf_counter()
    bar = _Progress(len(todo), progress)
    with results_path.open("a", newline="") as results:
        writer = csv.DictWriter(results, COLUMNS)

        def on_end(task: tuple[Job, str], end: TaskEnd) -> None:
            job = task[0]
            path = None
            if end.ok:
                row = end.value["row"]
                path = {"key": job.key, **_job_fields(job), "reached": row["reached"],
                        "goals": end.value["goals"], "path": end.value["path"]}
            else:  # the run never gave a row: record how it ended instead
                row = {**_job_fields(job), "status": end.failure, "reached": False,
                       "error": end.error.strip().splitlines()[-1]}
            record.finished({"key": job.key, "row": row, "path": path})
            writer.writerow(row)
            results.flush()
            bar.step(job, row["status"])

        interrupted = False
        try:
            run_tasks(engine, [(job, str(out)) for job in todo], work, jobs=jobs,
                      timeout_s=options.timeout_s, on_end=on_end, address=address)
        except KeyboardInterrupt:
            interrupted = True
        finally:
            record.close()
    bar.close()
    entries = [record.done[job.key] for job in jobs_list if job.key in record.done]
    rows = [entry["row"] for entry in entries]
    order = method_order(jobs_list)
    rows.sort(key=lambda r: (r["noise"], r["suite"], r["seed"], order.index(r["method"])))
    _write_rows(results_path, rows)
    paths = [entry["path"] for entry in entries if entry["path"] is not None]
    write_atomically(out / "paths.jsonl", "".join(json.dumps(p) + "\n" for p in paths))
    summary = summarize(rows, jobs_list, time.perf_counter() - started, jobs, interrupted)
    summary["engine"] = engine if address is None else f"{engine} at {address}"
    summary["resumed_from"] = len(jobs_list) - len(todo)  # runs an earlier start had done
    write_atomically(out / "summary.json", json.dumps(summary, indent=2) + "\n")
    if options.pictures and rows:
        from server.evaluation.plots import draw_all
        draw_all(out, rows, paths)
    return summary


def _write_rows(path: Path, rows: list[dict]) -> None:
    write_rows(path, COLUMNS, rows)


def method_order(jobs_list: list[Job]) -> list[str]:
    """The methods of a plan in the order of tables and plots: registered ones in
    registration order, then the users' programs and policies in the order given."""
    planned = {job.method for job in jobs_list}
    programs = [job.method for job in jobs_list if job.program or job.policy]
    return [m for m in method_names() if m in planned] + list(dict.fromkeys(programs))


def summarize(rows: list[dict], jobs_list: list[Job], wall_s: float, jobs: int,
              interrupted: bool = False) -> dict:
    order = method_order(jobs_list)
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault((row["method"], row["suite"], row["noise"]), []).append(row)
    table = []
    for (method, suite, noise), members in sorted(
            groups.items(), key=lambda kv: (kv[0][2], kv[0][1], order.index(kv[0][0]))):
        reached = [r for r in members if r["reached"]]
        low, high = wilson_interval(len(reached), len(members))
        statuses: dict[str, int] = {}
        for r in members:
            statuses[r["status"]] = statuses.get(r["status"], 0) + 1
        ran = [r for r in members if "sim_time_s" in r]
        table.append({
            "method": method, "suite": suite, "noise": noise, "runs": len(members),
            "reached": len(reached), "success_rate": round(len(reached) / len(members), 4),
            "success_95ci": [round(low, 4), round(high, 4)],
            "median_time_to_goal_s": median([r["sim_time_s"] for r in reached]),
            "median_decisions_to_goal": median([r["decisions"] for r in reached]),
            "median_path_to_goal_m": median([r["path_length_m"] for r in reached]),
            "median_wall_s": median([r["wall_time_s"] for r in ran]),
            "runs_with_collisions": sum(1 for r in ran if r["collisions"]),
            # of the runs that did not reach it: ended farther than they started
            "failed_farther_than_start": sum(1 for r in ran if not r["reached"]
                                             and r["final_distance_m"] > r["start_distance_m"]),
            "median_abs_heading_error_deg": {
                "reached": median([abs(r["odometry_heading_error_deg"]) for r in reached]),
                "failed": median([abs(r["odometry_heading_error_deg"]) for r in ran
                                   if not r["reached"]])},
            "statuses": statuses,
        })
        if suite == "mission":
            table[-1]["goal_success"] = goal_success(members)
    graded = {"graded": graded_success(rows, order)} if graded_rows(rows) else {}
    return {"runs": len(rows), "planned": len(jobs_list), "interrupted": interrupted,
            "jobs": jobs, "wall_time_s": round(wall_s, 1),
            # when, where and on what code, so that a page showing the table can say so
            "date": datetime.now(UTC).isoformat(timespec="seconds"),
            "commit": source_commit(), "machine": describe_machine(), "table": table,
            "plan": {"suites": sorted({j.suite for j in jobs_list}),
                     "seeds": sorted({j.seed for j in jobs_list}),
                     "methods": order,
                     "noises": sorted({j.noise for j in jobs_list}),
                     "programs": {j.method: _shown_path(j.program)
                                  for j in jobs_list if j.program},
                     "policies": {j.method: _shown_path(j.policy)
                                  for j in jobs_list if j.policy}},
            "paper_vs_paper_python": _agreement(rows), **graded}


def _shown_path(path: str) -> str:
    """A --program file as a command in this folder would name it."""
    try:
        return str(Path(path).relative_to(Path.cwd()))
    except ValueError:
        return path


def _agreement(rows: list[dict]) -> dict:
    """On how many worlds paper-python sent exactly paper's operators."""
    by_world: dict[tuple, dict] = {}
    for row in rows:
        if row["method"] in ("paper", "paper-python") and row.get("operators_sha1"):
            by_world.setdefault((row["suite"], row["seed"], row["noise"]), {})[row["method"]] = \
                row["operators_sha1"]
    pairs = [w for w in by_world.values() if len(w) == 2]
    differ = [key for key, w in by_world.items() if len(w) == 2
              and w["paper"] != w["paper-python"]]
    return {"compared": len(pairs), "equal": len(pairs) - len(differ),
            "different": [f"{s}-{seed}-noise{n:g}" for s, seed, n in differ]}


def format_table(summary: dict) -> str:
    """The summary as a Markdown table (for the terminal and the README)."""
    lines = ["| noise | suite | method | reached | success (95 % CI) | median time to goal (s) "
             "| median decisions | runs with collisions | other ends "
             "| failures ending farther than they started |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for g in summary["table"]:
        others = ", ".join(f"{k} {v}" for k, v in sorted(g["statuses"].items()) if k != "reached")
        time_to_goal = "-" if g["median_time_to_goal_s"] is None \
            else f"{g['median_time_to_goal_s']:.0f}"
        decisions = "-" if g["median_decisions_to_goal"] is None \
            else f"{g['median_decisions_to_goal']:.0f}"
        low, high = g["success_95ci"]
        lines.append(f"| {g['noise']:g} | {g['suite']} | {g['method']} | {g['reached']}/"
                     f"{g['runs']} | {100 * g['success_rate']:.0f} % ({100 * low:.0f}-"
                     f"{100 * high:.0f}) | {time_to_goal} | {decisions} | "
                     f"{g['runs_with_collisions']} | {others or '-'} | "
                     f"{g['failed_farther_than_start']} |")
    return "\n".join(lines)


def format_goal_table(summary: dict) -> str:
    """The missions' per-goal success as a Markdown table: reached / planned (tried)."""
    rows = [g for g in summary["table"] if "goal_success" in g]
    if not rows:
        return ""
    places = list(dict.fromkeys(p for g in rows for p in g["goal_success"]["by_place"]))
    lines = ["| noise | method | missions complete | " + " | ".join(places)
             + " | targets | home |", "|---" * (len(places) + 5) + "|"]
    for g in rows:
        cells = [g["goal_success"]["by_place"].get(p) for p in places]
        cells += [g["goal_success"]["targets"], g["goal_success"]["home"]]
        text = ["-" if c is None else f"{c['reached']}/{c['planned']} ({c['tried']} tried)"
                for c in cells]
        lines.append(f"| {g['noise']:g} | {g['method']} | {g['reached']}/{g['runs']} | "
                     + " | ".join(text) + " |")
    return "\n".join(lines)


class _Progress:
    """A progress bar on a terminal; one line per run otherwise (logs, CI)."""

    def __init__(self, total: int, stream):
        self.total, self.done, self.reached, self.stream = total, 0, 0, stream
        self.tty = stream is not None and stream.isatty()
        self.started = time.perf_counter()

    def step(self, job: Job, status: str) -> None:
        if self.stream is None:
            return
        self.done += 1
        self.reached += status == "reached"
        elapsed = time.perf_counter() - self.started
        filled = int(30 * self.done / self.total)
        text = (f"[{'#' * filled}{'.' * (30 - filled)}] {self.done}/{self.total} "
                f"reached {self.reached}  {elapsed:5.0f} s  {job.key}: {status}")
        self.stream.write(f"\r{text:<110}" if self.tty else text + "\n")
        self.stream.flush()

    def close(self) -> None:
        if self.stream is not None and self.tty:
            self.stream.write("\n")
