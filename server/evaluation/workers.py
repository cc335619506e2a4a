"""A supervised pool of worker processes: tasks run in parallel, and a worker that
crashes or hangs costs its task only.

Each worker is a fresh `spawn` process (no PyBullet or Prolog state is forked) that
runs `work(task)` for one task at a time.  The supervisor hands out tasks, and reports
each one's end exactly once: the value when it returned, else how it failed as an
EndStatus: ERROR with the traceback of an exception, CRASHED with the exit code when
the process died, HUNG when it ran past the timeout (the process is killed).  A dead
or killed worker is replaced.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
import time
import traceback
from collections import deque
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from multiprocessing.connection import Connection, wait

from server.actions.executor import EndStatus


@dataclass
class TaskEnd:
    """How one task ended: `failure` None and its value, or a failure and its message."""

    value: object = None  # work(task)'s return value
    failure: EndStatus | None = None  # ERROR, CRASHED or HUNG
    error: str = ""

    @property
    def ok(self) -> bool:
        return self.failure is None


def _serve_tasks(conn: Connection, work: Callable) -> None:
    """The worker's loop: a task in, its result out, until told to stop (None)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the supervisor's to handle
    while (task := conn.recv()) is not None:
        try:
            conn.send(TaskEnd(work(task)))
        except Exception:  # the task failed, not the worker: report it and go on
            conn.send(TaskEnd(failure=EndStatus.ERROR, error=traceback.format_exc(limit=8)))


class _Worker:
    def __init__(self, context, work: Callable):
        self.conn, child = context.Pipe()
        self.process = context.Process(target=_serve_tasks, args=(child, work), daemon=True)
        self.process.start()
        child.close()
        self.task = None
        self.started = 0.0

    def give(self, task) -> None:
        self.task, self.started = task, time.monotonic()
        self.conn.send(task)

    def stop(self, kill: bool = False) -> None:
        if kill:
            self.process.kill()
        else:
            with contextlib.suppress(OSError):
                self.conn.send(None)
        self.process.join(5)
        if self.process.is_alive():
            self.process.kill()
            self.process.join(5)
        self.conn.close()


def run_supervised(tasks: Iterable, work: Callable, *, jobs: int, timeout_s: float,
                   on_end: Callable[[object, TaskEnd], None]) -> None:
    """Run `work` on every task in `jobs` processes; `on_end(task, end)` once per task."""
    if jobs < 1:
        raise ValueError(f"jobs must be at least 1, not {jobs}")
    context = multiprocessing.get_context("spawn")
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
                if end.failure in (EndStatus.CRASHED, EndStatus.HUNG):
                    worker.stop(kill=True)
                    workers[i] = _Worker(context, work)
                on_end(task, end)
    finally:
        for worker in workers:
            worker.stop(kill=worker.task is not None)


def _check(worker: _Worker, timeout_s: float) -> TaskEnd | None:
    """The task's end if it has one now, else None."""
    try:
        if worker.conn.poll():
            return worker.conn.recv()
    except (EOFError, OSError):
        pass  # the pipe broke: the process died mid-task
    if not worker.process.is_alive():
        return TaskEnd(failure=EndStatus.CRASHED, error=f"the worker process died (exit code "
                                                        f"{worker.process.exitcode})")
    if time.monotonic() - worker.started > timeout_s:
        return TaskEnd(failure=EndStatus.HUNG,
                       error=f"no result after {timeout_s:g} s: the worker was killed")
    return None
