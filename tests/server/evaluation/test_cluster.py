"""`qbo eval --executor dask`: a real Dask cluster on 127.0.0.1, started by the tests.

The engine only schedules: each episode still runs in a supervised slot process
(server/evaluation/workers.py), so a crash, an exception and a hang are recorded as
with the local pool, and nothing the engine started outlives the run.
"""

import contextlib
import csv
import json
import signal
import subprocess
import sys
import time

import psutil
import pytest

from server.evaluation.harness import EvalOptions, evaluate, plan_jobs
from server.evaluation.workers import WorkerFailure
from tests.support.workloads import fake_episode, flaky_work

# a real cluster each (its scheduler, workers and nanny processes): one at a time.  Dask
# is imported by the tests that use it: every xdist worker collects this module, `make
# check` too, and importing Dask costs each 0.5 s of CPU
pytestmark = [pytest.mark.dask, pytest.mark.slow, pytest.mark.xdist_group("dask")]

# multiprocessing's own helper process: started once by the first spawn in this process
# (by Dask's nanny here), it lives as long as the test process, as the stdlib means it to.
STDLIB_HELPER = "multiprocessing.resource_tracker"


def _descendants() -> list[psutil.Process]:
    found = []
    for process in psutil.Process().children(recursive=True):
        with contextlib.suppress(psutil.NoSuchProcess):  # a slot that just crashed
            if STDLIB_HELPER not in " ".join(process.cmdline()):
                found.append(process)
    return found


def _listening(processes: list[psutil.Process]) -> list[tuple[int, str, int]]:
    found = []
    for process in processes:
        with contextlib.suppress(psutil.NoSuchProcess):
            for connection in process.net_connections(kind="inet"):
                if connection.status == psutil.CONN_LISTEN:
                    found.append((process.pid, connection.laddr.ip, connection.laddr.port))
    return found


def test_dask_records_crash_error_and_hang_listens_on_loopback_and_leaves_nothing():
    from server.evaluation.cluster import run_on_dask

    ends, seen, listening = {}, set(), []

    def on_end(task, end):
        ends[task] = end
        processes = [psutil.Process(), *_descendants()]
        seen.update(p.pid for p in processes[1:])
        listening.extend(_listening(processes))

    before = {p.pid for p in _descendants()}
    # the hung task is waited for this long (20 s before); the others ended within 2.2 s
    # of their start beside two CPU burners, a slot's start and restart included: six
    # times that for a machine busier still
    run_on_dask(range(8), flaky_work, jobs=2, timeout_s=12.0, on_end=on_end)
    failures = {task: end.failure for task, end in ends.items()}
    assert failures == {0: None, 1: None, 2: WorkerFailure.CRASHED, 3: WorkerFailure.ERROR,
                        4: WorkerFailure.HUNG, 5: None, 6: None, 7: None}, ends
    assert "exit code 3" in ends[2].error and "task 3 failed" in ends[3].error
    assert [ends[t].value for t in (0, 1, 5, 6, 7)] == [0, 10, 50, 60, 70]
    # the engine's workers and their episode slots were seen, and are all gone now
    assert len(seen - before) >= 4, seen  # 2 Dask workers, at least 2 slots
    assert not [p for p in _descendants() if p.pid in seen
                and p.status() != psutil.STATUS_ZOMBIE], "a process of the engine is left"
    assert listening and all(ip == "127.0.0.1" for _, ip, _ in listening), listening


def test_an_evaluation_attaches_to_a_running_cluster(tmp_path):
    """--address: the run uses the scheduler it is given and leaves its cluster running."""
    import dask
    from distributed import LocalCluster

    from server.evaluation.cluster import DASK_CONFIG

    jobs = plan_jobs(["static"], 3, 1, ["bug2"], [1.0])
    with dask.config.set(DASK_CONFIG), LocalCluster(
            n_workers=1, threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
            worker_dashboard_address=None) as cluster:
        summary = evaluate(jobs, tmp_path, EvalOptions(
            jobs=1, engine="dask", address=cluster.scheduler_address, pictures=False),
            work=fake_episode, progress=None)
        assert len(cluster.workers) == 1  # still there
    rows = list(csv.DictReader((tmp_path / "results.csv").open()))
    assert [(r["seed"], r["status"]) for r in rows] == [("1", "reached"), ("2", "crashed"),
                                                        ("3", "reached")], rows
    assert summary["engine"] == f"dask at {cluster.scheduler_address}"


def test_ctrl_c_stops_a_dask_evaluation_and_everything_it_started(tmp_path):
    """SIGINT to `qbo eval --executor dask`: a consistent, interrupted record, and every
    process of the run (cluster workers, episode slots, swipl) gone."""
    command = [sys.executable, "-m", "server.cli", "eval", "--executor", "dask", "--n", "4",
               "--method", "paper", "--out", str(tmp_path)]
    run = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    seen: set[psutil.Process] = set()
    deadline = time.monotonic() + 120
    results = tmp_path / "results.csv"
    while time.monotonic() < deadline and run.poll() is None:
        with contextlib.suppress(psutil.NoSuchProcess):
            seen.update(psutil.Process(run.pid).children(recursive=True))
        if results.exists() and len(results.read_text().splitlines()) >= 2:  # a row is in
            break
        time.sleep(0.2)
    run.send_signal(signal.SIGINT)
    output, _ = run.communicate(timeout=60)
    assert run.returncode == 130, output
    summary = json.loads((tmp_path / "summary.json").read_text())
    rows = list(csv.DictReader(results.open()))
    assert summary["interrupted"] and summary["runs"] == len(rows) >= 1, output
    assert len(seen) >= 4, seen  # 2 Dask workers and their slots at least
    time.sleep(1)  # the kernel reaps what was killed
    left = [p for p in seen if p.is_running() and p.status() != psutil.STATUS_ZOMBIE]
    assert not left, [p.cmdline() for p in left]
