"""Supervised run processes: a task runs in a process of its own, and a task that
crashes or hangs costs that task only.

Each worker is a fresh `spawn` process (no PyBullet or Prolog state is forked) that runs
`work(task)` for one task at a time, in a session of its own, with one BLAS thread
(sim/host/cores.py).  Each task's end is reported exactly once: the value when it
returned, else a WorkerFailure: ERROR with the traceback, CRASHED with the exit code,
HUNG past the timeout.  A dead or hung worker is killed with its whole process group (a
decision program it started goes too) and replaced; a worker whose parent dies, even by
SIGKILL, kills its group.  `run_supervised` is a local pool of `jobs` workers (`qbo
eval`'s default engine); `WorkerSlot` one worker reused task after task, for a
distributed engine's worker process (server/evaluation/cluster.py).
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import signal
import threading
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from enum import StrEnum
from multiprocessing.connection import Connection, wait

from sim.errors import UsageError

PARENT_CHECK_S = 0.5  # how often a worker looks whether its parent is still there


class WorkerFailure(StrEnum):
    """How a task failed to give a value (an evaluation row's status, as its value);
    apart from a goal's EndStatus, which a goal that ran gives itself."""

    ERROR = "error"  # the task raised before it could end by itself
    CRASHED = "crashed"  # its worker process died
    HUNG = "hung"  # it ran past its wall-time limit and was killed


@dataclass
class TaskEnd:
    """How one task ended: `failure` None and its value, or a failure and its message."""

    value: object = None  # work(task)'s return value
    failure: WorkerFailure | None = None
    error: str = ""

    @property
    def ok(self) -> bool:
        return self.failure is None


def _serve_tasks(conn: Connection, work: Callable, parent_pid: int) -> None:
    """The worker's loop: a task in, its result out, until told to stop (None)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the supervisor's to handle
    os.setsid()  # a process group of its own: killed whole, with what it started
    from sim.host.cores import limit_to_one_core

    limit_to_one_core()
    threading.Thread(target=_end_when_orphaned, args=(parent_pid,), daemon=True).start()
    while (task := conn.recv()) is not None:
        try:
            conn.send(TaskEnd(work(task)))
        except Exception:  # the task failed, not the worker: report it and go on
            conn.send(TaskEnd(failure=WorkerFailure.ERROR, error=traceback.format_exc(limit=8)))


def _end_when_orphaned(parent_pid: int) -> None:
    """Kill this worker's process group once its parent is gone.  (A watch, not
    PR_SET_PDEATHSIG: that signal follows the parent *thread*, and an engine's task
    threads come and go.)"""
    while os.getppid() == parent_pid:
        time.sleep(PARENT_CHECK_S)
    os.killpg(0, signal.SIGKILL)


class _Worker:
    def __init__(self, context, work: Callable):
        self.conn, child = context.Pipe()
        self.process = context.Process(target=_serve_tasks, args=(child, work, os.getpid()),
                                       daemon=True)
        self.process.start()
        child.close()
        self.task = None
        self.started = 0.0

    def give(self, task) -> None:
        self.task, self.started = task, time.monotonic()
        self.conn.send(task)

    def stop(self, kill: bool = False) -> None:
        """Ask the worker to end (or kill it with its process group), by its pid."""
        if kill:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(self.process.pid, signal.SIGKILL)
            self.process.kill()  # if it died before setsid, it is no group leader
        else:
            with contextlib.suppress(OSError):
                self.conn.send(None)
        self.process.join(5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(5)
        self.conn.close()


def _spawn_context():
    if multiprocessing.current_process().daemon:
        raise RuntimeError(
            "evaluation runs are made in child processes, which a daemonic process may not start: "
            "start dask workers with DASK_DISTRIBUTED__WORKER__DAEMON=False (README)")
    return multiprocessing.get_context("spawn")


def run_supervised(tasks: Iterable, work: Callable, *, jobs: int, timeout_s: float,
                   on_end: Callable[[object, TaskEnd], None]) -> None:
    """Run `work` on every task in `jobs` processes; `on_end(task, end)` once per task."""
    if jobs < 1:
        raise UsageError(f"jobs must be at least 1, not {jobs}")
    context = _spawn_context()
    pending = deque(tasks)
    workers = [_Worker(context, work) for _ in range(min(jobs, len(pending)))]
    try:
        while pending or any(w.task is not None for w in workers):
            for worker in workers:
                if worker.task is None and pending:
                    worker.give(pending.popleft())
            busy = [w for w in workers if w.task is not None]
            wait([w.conn for w in busy] + [w.process.sentinel for w in busy], timeout=0.5)
            for i, worker in enumerate(workers):
                if worker.task is None:
                    continue
                end = _check(worker, timeout_s)
                if end is None:
                    continue
                task, worker.task = worker.task, None
                if end.failure in (WorkerFailure.CRASHED, WorkerFailure.HUNG):
                    worker.stop(kill=True)
                    workers[i] = _Worker(context, work)
                on_end(task, end)
    finally:
        for worker in workers:
            worker.stop(kill=worker.task is not None)


class WorkerSlot:
    """One supervised worker, reused from task to task (its imports and recogniser are
    paid once), replaced after a crash or a hang."""

    def __init__(self, work: Callable):
        self.work = work
        self._context = _spawn_context()
        self._worker: _Worker | None = None

    def run(self, task, timeout_s: float) -> TaskEnd:
        """Run one task in the worker; its end, as run_supervised reports it."""
        if self._worker is None:
            self._worker = _Worker(self._context, self.work)
        worker = self._worker
        worker.give(task)
        while (end := _check(worker, timeout_s)) is None:
            wait([worker.conn, worker.process.sentinel], timeout=0.5)
        worker.task = None
        if end.failure in (WorkerFailure.CRASHED, WorkerFailure.HUNG):
            self.close(kill=True)
        return end

    def close(self, kill: bool = False) -> None:
        if self._worker is not None:
            self._worker.stop(kill=kill)
            self._worker = None


def process_alive(pid: int) -> bool:
    """The process `pid` exists and has not ended (a zombie has: only its parent can
    reap it).  Linux: it reads /proc."""
    try:
        with open(f"/proc/{pid}/stat") as stat:
            return stat.read().split(") ", 1)[1][0] != "Z"
    except FileNotFoundError:
        return False


def _check(worker: _Worker, timeout_s: float) -> TaskEnd | None:
    """The task's end if it has one now, else None."""
    try:
        if worker.conn.poll():
            return worker.conn.recv()
    except (EOFError, OSError):
        pass  # the pipe broke: the process died mid-task
    if not worker.process.is_alive():
        return TaskEnd(failure=WorkerFailure.CRASHED, error=f"the worker process died (exit code "
                                                        f"{worker.process.exitcode})")
    if time.monotonic() - worker.started > timeout_s:
        return TaskEnd(failure=WorkerFailure.HUNG,
                       error=f"no result after {timeout_s:g} s: the worker was killed")
    return None
