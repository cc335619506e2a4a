"""Ctrl-C as a terminal sends it (SIGINT to the whole process group) and SIGTERM, at
different moments of a run: every command leaves a whole record and exits 128 + the
signal's number (sim/host/stopping.py, server/run.py's signals_passed_on)."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest

from server.wire.decision_client import DECIDE_PL
from tests.support.mcap_files import read_mcap, recover_messages
from tests.support.paths import REPO
from tests.support.viewers import LiveClient, serve_live

# whole runs, stopped; one at a time (each is a server, a program, pictures: a burst of
# processes that, several at once beside a free-running ROS robot, starved it)
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("stopping")]


def _start(command: list[str], log: Path) -> subprocess.Popen:
    """`command` in a process group of its own, as a terminal's foreground job is."""
    return subprocess.Popen(command, stdout=log.open("w"), stderr=subprocess.STDOUT,
                            start_new_session=True)


def _await(predicate, process: subprocess.Popen, log: Path, timeout_s: float = 120.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not predicate():
        assert process.poll() is None, f"exited first ({process.returncode}):\n" \
                                       f"{log.read_text()}"
        assert time.monotonic() < deadline, f"not after {timeout_s:g} s:\n{log.read_text()}"
        time.sleep(0.02)


def _decisions(out: Path) -> int:
    trace = out / "trace.jsonl"
    return len(trace.read_text().splitlines()) if trace.exists() else -1


def _running(pid: int) -> bool:
    """Running, or a zombie nobody waits for (one whose parent lives)."""
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _stop(process: subprocess.Popen, how: int, *, group: bool, log: Path) -> int:
    """Send the stop and wait for the command; every process it had started must be
    gone by then or soon after (none left running, none left a zombie)."""
    tree = {child.pid: " ".join(child.cmdline())
            for child in psutil.Process(process.pid).children(recursive=True)}
    (os.killpg if group else os.kill)(process.pid, how)
    try:
        code = process.wait(90)
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)  # by the group's id: all it started
        process.wait()
        pytest.fail(f"still running 90 s after the signal:\n{log.read_text()}")
    give_up = time.monotonic() + 10
    while (left := {pid: command for pid, command in tree.items() if _running(pid)}) \
            and time.monotonic() < give_up:
        time.sleep(0.1)
    assert not left, f"left behind after the signal: {left}\n{log.read_text()}"
    return code


def _assert_whole_interrupted_record(out: Path, log: Path) -> dict:
    said = log.read_text()
    assert (out / "summary.json").exists(), said
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "interrupted", said
    assert not list(out.glob("*.partial")) and not list(out.glob("*.tmp*")), \
        sorted(p.name for p in out.iterdir())
    _, messages = read_mcap(out / "run.mcap")  # whole: its summary section reads back
    assert messages["/log"][-1][1].message == "end: interrupted"
    # the trace's records, the action cut short included (the summary counts the
    # decisions answered)
    traced = (out / "trace.jsonl").read_text().splitlines()
    assert len(messages.get("/decision", [])) == len(traced) >= summary["decisions"]
    assert [e["kind"] for _, e in messages.get("/events", [])] == \
        [e["kind"] for e in summary["events"]]
    transcript = (out / "transcript.txt").read_text().splitlines()
    assert transcript[-1].endswith("end\tinterrupted"), transcript[-3:]
    assert "Traceback" not in said, said
    return summary


@pytest.mark.parametrize("after_s", [0, 0.05, 0.1])
def test_ctrl_c_while_the_drawing_process_starts_ends_the_server_without_a_traceback(
        tmp_path, after_s):
    """The server starts its drawing process as it begins to listen; a Ctrl-C while that
    process imports (within about 0.2 s here) killed it with a KeyboardInterrupt
    traceback and broke its pool (4 of 8 such stops, before it was born ignoring
    SIGINT: sim/host/lifetime.py's children_ignore_ctrl_c); the server itself never ignores
    one (a Ctrl-C in the milliseconds the process was started in was lost, the server went
    on listening: `after_s` 0, 3 of 3 stops before, and 1 of 2 CI runs at 0.1)."""
    log = tmp_path / "serve.log"
    server = subprocess.Popen([sys.executable, "-m", "server.cli", "serve", "experiment1",
                               "--port", "0", "--out", str(tmp_path / "rec"), "--runs", "1"],
                              stdout=subprocess.PIPE, stderr=log.open("w"), text=True,
                              start_new_session=True)
    assert server.stdout.readline().startswith("qbo serve: listening on"), log.read_text()
    time.sleep(after_s)
    assert _stop(server, signal.SIGINT, group=True, log=log) == 130, log.read_text()
    assert "Traceback" not in log.read_text(), log.read_text()


@pytest.mark.parametrize("after", [0, 2, 4, 6, 8])
def test_ctrl_c_on_qbo_run_at_any_decision_leaves_a_whole_interrupted_record(tmp_path, after):
    """Experiment 1 takes 10 decisions: stopped once `after` of them are in the trace."""
    out, log = tmp_path / "run", tmp_path / "qbo-run.log"
    run = _start([sys.executable, "-m", "server.cli", "run", "experiment1", "--out", str(out)],
                 log)
    _await(lambda: _decisions(out) >= after, run, log)
    assert _stop(run, signal.SIGINT, group=True, log=log) == 130, log.read_text()
    summary = _assert_whole_interrupted_record(out, log)
    # nothing before the signal is lost: the trace keeps the decisions it had, and the
    # summary counts those answered: all of them, or all but the last when the signal came
    # between its trace line and its reply (a loaded machine's scheduling: make test-loaded)
    traced = len((out / "trace.jsonl").read_text().splitlines())
    assert traced >= after and summary["decisions"] >= after - 1, (traced, summary["decisions"])
    assert f"qbo run: experiment1 seed 1: interrupted after {summary['decisions']} " \
           f"decisions" in log.read_text()


@pytest.mark.parametrize("how", [signal.SIGTERM, signal.SIGINT])
def test_a_signal_to_qbo_run_alone_reaches_its_server_at_once(tmp_path, how):
    """`kill PID` of qbo run while the program runs inside pyswip: the server still ends
    the episode then, not when the program would have finished."""
    out, log = tmp_path / "run", tmp_path / "qbo-run.log"
    run = _start([sys.executable, "-m", "server.cli", "run", "experiment1", "--out", str(out)],
                 log)
    _await(lambda: _decisions(out) >= 2, run, log)
    assert _stop(run, how, group=False, log=log) == 128 + how, log.read_text()
    summary = _assert_whole_interrupted_record(out, log)
    assert summary["decisions"] < 10, "stopped when signalled, not at the end of the run"


def test_ctrl_c_on_qbo_eval_keeps_a_consistent_record_and_leaves_nothing(tmp_path):
    out, log = tmp_path / "eval", tmp_path / "qbo-eval.log"
    run = _start([sys.executable, "-m", "server.cli", "eval", "--n", "3", "--jobs", "2",
                  "--method", "paper", "--suite", "static", "--mcap", "--out", str(out)], log)
    seen: set[psutil.Process] = set()
    results = out / "results.csv"

    def a_row_is_in() -> bool:
        with contextlib.suppress(psutil.NoSuchProcess):
            seen.update(psutil.Process(run.pid).children(recursive=True))
        return results.exists() and len(results.read_text().splitlines()) >= 2

    _await(a_row_is_in, run, log, timeout_s=180)
    assert _stop(run, signal.SIGINT, group=True, log=log) == 130, log.read_text()
    summary = json.loads((out / "summary.json").read_text())
    rows = list(csv.DictReader(results.open()))
    assert summary["interrupted"] and summary["runs"] == len(rows) >= 1, log.read_text()
    for row in rows:  # each finished episode's file is whole
        folder = out / "runs" / f"{row['suite']}-{row['seed']}-{row['method']}-noise1"
        read_mcap(folder / "run.mcap")
    assert "Traceback" not in log.read_text(), log.read_text()
    time.sleep(1)  # the kernel reaps what was killed
    left = [p for p in seen if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    assert not left, [p.cmdline() for p in left]


@pytest.mark.parametrize("kill_at_s", [1, 5, 20, 60])
def test_a_run_killed_outright_keeps_its_record_up_to_seconds_before(tmp_path, kill_at_s):
    """SIGKILL (nothing of the process runs) once a viewer of the live view has seen
    `kill_at_s` of robot time go by: the streaming reader recovers from
    run.mcap.partial every message up to at most 5 s before (FLUSH_EVERY_S)."""
    server, (host, port), live_port = serve_live("experiment1", tmp_path, speed=10,
                                                 start_new_session=True)
    program = None
    try:
        with LiveClient(live_port) as viewer:
            viewer.await_channels(["/tf"])
            viewer.subscribe(["/tf"])
            program = subprocess.Popen(["swipl", "-q", "-g", f"top('{host}',{port})", "-t",
                                        "halt", str(DECIDE_PL)], stdout=subprocess.DEVNULL,
                                       stderr=subprocess.DEVNULL)
            seen_ns = 0
            while seen_ns < kill_at_s * 1e9:
                _, seen_ns, _ = viewer.receive(1, timeout_s=60)[0]
            os.killpg(server.pid, signal.SIGKILL)  # the server and all it started
            server.wait(30)
    finally:
        with contextlib.suppress(ProcessLookupError):
            os.killpg(server.pid, signal.SIGKILL)
        if program is not None:
            program.kill()
            program.wait()
    partial = tmp_path / "run.mcap.partial"
    recovered = recover_messages(partial)
    assert recovered, f"nothing recovered from {partial.stat().st_size} bytes"
    last_ns = max(t for _, t in recovered)
    assert last_ns >= seen_ns - 5e9, (last_ns / 1e9, seen_ns / 1e9)
    assert {"/world", "/robot"} <= {topic for topic, _ in recovered}, "the scene, at once"
    print(f"killed at {seen_ns / 1e9:.2f} s of robot time, recovered up to "
          f"{last_ns / 1e9:.2f} s: {len(recovered)} messages")


def test_qbo_run_killed_outright_leaves_its_server_to_finish_quietly(tmp_path):
    """SIGKILL of `qbo run` alone: its server sees the program go, writes the record,
    finds nobody reading its stdout, and exits without a traceback."""
    out, log = tmp_path / "run", tmp_path / "qbo-run.log"
    run = _start([sys.executable, "-m", "server.cli", "run", "experiment1", "--out", str(out)],
                 log)
    _await(lambda: _decisions(out) >= 2, run, log)
    server = psutil.Process(run.pid).children()[0]
    run.kill()
    run.wait(30)
    try:
        server.wait(60)
    finally:
        with contextlib.suppress(psutil.NoSuchProcess):
            server.kill()
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "client_disconnected", summary["status"]
    assert not list(out.glob("*.partial")), sorted(p.name for p in out.iterdir())
    assert "Traceback" not in log.read_text(), log.read_text()


# a process whose main thread waits in recv while the stop lands on another thread
STOP_ON_ANOTHER_THREAD = """
import signal, socket, threading, time
from sim.host import stopping
stopping.install()
other = threading.Thread(target=time.sleep, args=(30,), daemon=True)
other.start()
mine, theirs = socket.socketpair()
threading.Timer(0.5, signal.pthread_kill, (other.ident, signal.SIGTERM)).start()
try:
    mine.recv(1)
except KeyboardInterrupt:
    print("stopped", flush=True)
"""


def test_a_stop_that_the_kernel_hands_to_another_thread_still_stops_the_main_one():
    """The kernel may deliver a process's SIGTERM to any thread (rospy's): the main
    thread, asleep in recv, is woken and stops (it slept on before)."""
    done = subprocess.run([sys.executable, "-c", STOP_ON_ANOTHER_THREAD],
                          cwd=REPO, capture_output=True, text=True,
                          timeout=30)
    assert done.stdout == "stopped\n", (done.stdout, done.stderr)
