"""Evaluations on a Dask cluster: the engine schedules, the run runs as locally.

Each Dask worker runs one task at a time (one thread), and a task is one run in that
worker's `WorkerSlot` (server/evaluation/workers.py): a supervised child process of its
own session, with the same timeout, so a crash, an exception or a hang is the run's status
exactly as with the local pool, and the Dask worker stays well (Dask's `client.cancel`
cannot stop a running task: the slot's timeout does).  Without an address, a LocalCluster
of `jobs` single-threaded workers is started on 127.0.0.1 for the run, with no dashboards,
and every process it started is checked by pid after it and killed if still there, also
on Ctrl-C.  With an address (`tcp://host:8786`) the run attaches to a running scheduler
and leaves the cluster as it was.  Ray was left out: its processes listened on the
machine's non-loopback interface even when told 127.0.0.1.
"""

from __future__ import annotations

import contextlib
import functools
import logging
import os
import signal
import time
from collections.abc import Callable, Iterable

from server.evaluation.workers import (
    TaskEnd,
    WorkerFailure,
    WorkerSlot,
    process_alive,
    run_supervised,
)
from sim.errors import UsageError

ENGINES = ("local", "dask")
CLUSTER_STOP_S = 10.0  # seconds a stopped worker process is given before SIGKILL

# Dask settings of every cluster this module starts.
DASK_CONFIG = {
    "distributed.worker.daemon": False,  # a daemonic process may not start the run's
    # a task whose Dask worker died (killed, a lost machine) runs again once, elsewhere: a
    # run's own crash ends its slot's process, never the worker, so this is the worker's
    # loss alone (with none, a worker killed mid-run cost its run and the one queued on it)
    "distributed.scheduler.allowed-failures": 1,
    "distributed.worker.memory.terminate": False,  # the run's memory is its slot's
    "distributed.worker.profile.enabled": False,  # its stack sampling costs CPU all along
}


def run_tasks(engine: str, tasks: Iterable, work: Callable, *, jobs: int, timeout_s: float,
              on_end: Callable[[object, TaskEnd], None], address: str | None = None) -> None:
    """Run every task on `engine` (one of ENGINES): `on_end(task, end)` once per task."""
    check_engine(engine, address)
    if engine == "dask":
        run_on_dask(tasks, work, jobs=jobs, timeout_s=timeout_s, on_end=on_end,
                    address=address)
    else:
        run_supervised(tasks, work, jobs=jobs, timeout_s=timeout_s, on_end=on_end)


def check_engine(engine: str, address: str | None = None) -> None:
    """ValueError naming what is wrong with an engine and an address."""
    if engine not in ENGINES:
        raise UsageError(f"unknown engine {engine!r}, expected one of {', '.join(ENGINES)}")
    if address is not None and engine != "dask":
        raise UsageError("--address is a Dask scheduler's: it needs --executor dask")


@functools.cache
def _slot(work: Callable) -> WorkerSlot:
    """In a Dask worker process: one slot per work function, made at its first task."""
    return WorkerSlot(work)


def run_in_slot(task, work: Callable, timeout_s: float) -> TaskEnd:
    """A Dask task: one run in this worker process's slot."""
    return _slot(work).run(task, timeout_s)


def run_on_dask(tasks: Iterable, work: Callable, *, jobs: int, timeout_s: float,
                on_end: Callable[[object, TaskEnd], None], address: str | None = None) -> None:
    """`run_supervised`'s contract on Dask: `on_end(task, end)` once per task, as tasks end."""
    import dask
    from distributed import Client, LocalCluster, as_completed
    from distributed.client import FutureCancelledError
    from distributed.scheduler import KilledWorker

    tasks = list(tasks)
    with dask.config.set(DASK_CONFIG), contextlib.ExitStack() as stack:
        if address is None:
            # silence_logs: the workers' warnings on Ctrl-C ("task cancelled") are noise;
            # the scheduler's HTTP endpoint (health, metrics) on a free port, as two runs
            # at once would both want 8787
            cluster = LocalCluster(n_workers=jobs, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None,
                                   worker_dashboard_address=None, silence_logs=logging.ERROR,
                                   scheduler_kwargs={"dashboard_address": "127.0.0.1:0"})
            stack.callback(stop_local_cluster, cluster)
            client = stack.enter_context(Client(cluster))
        else:
            client = stack.enter_context(Client(address, timeout=30))
        futures = {client.submit(run_in_slot, task, work, timeout_s, pure=False,
                                 key=f"run-{i}"): task for i, task in enumerate(tasks)}
        try:
            for future in as_completed(futures):
                try:
                    end = future.result()
                except KilledWorker as error:  # the Dask worker itself died
                    end = TaskEnd(failure=WorkerFailure.CRASHED, error=f"the Dask worker died: "
                                                                   f"{error}")
                except (FutureCancelledError, OSError) as error:
                    end = TaskEnd(failure=WorkerFailure.ERROR, error=f"Dask: {error!r}")
                on_end(futures[future], end)
        finally:
            client.cancel(list(futures), force=True)


def stop_local_cluster(cluster) -> None:
    """Close a LocalCluster, then make sure of it by pid: a worker process still there
    after CLUSTER_STOP_S is killed (its run slot ends with it)."""
    pids = [nanny.pid for nanny in cluster.workers.values() if getattr(nanny, "pid", None)]
    with contextlib.suppress(Exception):  # already closing after Ctrl-C: still kill below
        cluster.close(timeout=CLUSTER_STOP_S)
    deadline = time.monotonic() + CLUSTER_STOP_S
    for pid in pids:
        while process_alive(pid) and time.monotonic() < deadline:
            time.sleep(0.1)
        if process_alive(pid):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
