"""Decision programs of one's own: `--program FILE.pl` in `qbo run` and `qbo eval`.

A program that defines top(+Host, +Port) runs in the same harness as decide.pl; one
that fails to load, throws, hangs or speaks badly ends its own episode with a status
and a one-line reason, and an evaluation goes on.
"""

import csv
import json
import subprocess
import sys

import pytest

from server.actions.goal_executor import GoalExecutor
from server.evaluation.harness import EvalOptions, evaluate, plan_jobs
from server.evaluation.methods import run_program
from server.wire.decision_client import REPO
from sim.scenario_file import load_scenario

EXAMPLE = REPO / "prolog" / "examples" / "last_seen.pl"

BAD_PROGRAMS = {
    # name: (program text, expected status, words of the reason)
    "unloadable": ("top(H, P) :- this is not Prolog.\n", "client_disconnected", "ERROR"),
    "throwing": ("top(_, _) :- throw(qbo_error(\"no idea what to do\")).\n",
                 "client_disconnected", "no idea what to do"),
    "babbling": (":- use_module('{wire}').\n"
                 "top(H, P) :- qbo_episode(H, P, babble).\n"
                 "babble(In, Out) :- qbo_read_block(In, B), B \\== end_of_file, !,\n"
                 "    format(Out, 'fly_Qbo~n', []), flush_output(Out), babble(In, Out).\n"
                 "babble(_, _).\n", "protocol_error", "fly_Qbo"),
}


def _write(tmp_path, name, text):
    path = tmp_path / f"{name}.pl"
    path.write_text(text.replace("{wire}", str(REPO / "prolog" / "qbo_wire")))
    return path


@pytest.mark.slow
def test_qbo_run_runs_the_example_program(tmp_path):
    done = subprocess.run([sys.executable, "-m", "server.cli", "run", "experiment1",
                           "--program", str(EXAMPLE), "--out", str(tmp_path), "--no-pictures"],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-3000:]
    assert "reached" in done.stdout and "forward_Qbo(" in done.stdout, done.stdout[-2000:]
    assert (tmp_path / "transcript.txt").exists() and (tmp_path / "log.txt").exists()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["program"] == str(EXAMPLE), summary.get("program")  # which program played
    drawn = sorted(path.name for path in tmp_path.glob("*.png"))
    assert drawn == [], f"--no-pictures, and yet {drawn}"


def test_a_missing_program_is_a_usage_error(tmp_path):
    done = subprocess.run([sys.executable, "-m", "server.cli", "run", "experiment1",
                           "--program", str(tmp_path / "nope.pl")],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "no decision program at" in done.stderr, done.stderr
    done = subprocess.run([sys.executable, "-m", "server.cli", "eval", "--program",
                           str(REPO / "README.md")], capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "a Prolog .pl file" in done.stderr, done.stderr


@pytest.mark.slow
def test_an_evaluation_records_bad_programs_and_goes_on(tmp_path):
    programs = [_write(tmp_path, name, text) for name, (text, _, _) in BAD_PROGRAMS.items()]
    jobs = plan_jobs(["static"], 1, 3, [], [1.0], programs=[*map(str, programs), str(EXAMPLE)])
    summary = evaluate(jobs, tmp_path / "eval", EvalOptions(jobs=2, pictures=False), progress=None)
    rows = {r["method"]: r for r in csv.DictReader((tmp_path / "eval" / "results.csv").open())}
    assert set(rows) == {*BAD_PROGRAMS, "last_seen"}, rows
    for name, (_, status, words) in BAD_PROGRAMS.items():
        assert rows[name]["status"] == status, rows[name]
        assert words in rows[name]["error"] and "\n" not in rows[name]["error"], rows[name]
    assert rows["last_seen"]["status"] == "reached", rows["last_seen"]
    assert summary["plan"]["methods"] == [*BAD_PROGRAMS, "last_seen"]


@pytest.mark.slow
def test_a_silent_program_is_stopped_and_named(tmp_path, recognizer):
    silent = _write(tmp_path, "silent", ":- use_module('{wire}').\n"
                    "top(H, P) :- qbo_episode(H, P, [_, _]>>sleep(600)).\n")
    executor = GoalExecutor.start(load_scenario("experiment1"), recognizer, None)
    decided = run_program(silent, executor, 200, None, idle_timeout_s=1.0)
    assert executor.final_summary.status == "client_disconnected"
    assert "still running" in decided.error and "killed" in decided.error, decided.error


def test_a_program_named_like_a_method_is_refused(tmp_path):
    clash = _write(tmp_path, "bug2", "top(_, _).\n")
    with pytest.raises(ValueError, match="'bug2', which is already a method"):
        plan_jobs(["static"], 1, 1, [], [1.0], programs=[str(clash)])
