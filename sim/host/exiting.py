"""A command's process ending as soon as its exit handlers have run, and a wait for a
child's exit that wakes when it exits.

By the time a command's main returns, its records are written whole (sim/host/files.py)
and closed; what Python does after the exit handlers, freeing every module (PyBullet's,
matplotlib's, numpy's), only keeps the process alive: 25-40 ms of `qbo serve`'s end and
15 ms of `qbo run`'s, which waits for its server (experiment 1, strace's exit_group
times).  Only the program ends so (the console script, `python -m server.cli`): tests
call the command's main in their own interpreter, whose end is theirs.
"""

from __future__ import annotations

import atexit
import contextlib
import os
import select
import subprocess
import sys
from collections.abc import Callable
from typing import NoReturn


def run_as_process(main: Callable[[], int]) -> NoReturn:
    """`main()`'s exit code as this process's, which ends once the exit handlers
    registered meanwhile have run (Python's own code if main raises)."""
    code = 1  # an exception out of main: a traceback, and 1

    def end() -> None:
        for stream in (sys.stdout, sys.stderr):
            with contextlib.suppress(OSError, ValueError):  # a reader gone, or closed
                stream.flush()
        os._exit(code)

    atexit.register(end)  # the handlers run last-registered first: this one after them
    try:
        code = main()
    except SystemExit as stop:  # argparse's usage error (2), among others
        code = stop.code if isinstance(stop.code, int) else 0 if stop.code is None else 1
        raise
    sys.exit(code)


def exits_within(pid: int, timeout_s: float) -> bool | None:
    """Whether child `pid` exits within `timeout_s`, woken by the exit itself (a pidfd;
    the child is left to be reaped); None where there is no pidfd to wait on (reaped
    already, or Linux before 5.3)."""
    try:
        exited = os.pidfd_open(pid)
    except OSError:
        return None
    try:
        ready, _, _ = select.select([exited], [], [], timeout_s)
    finally:
        os.close(exited)
    return bool(ready)


def wait_for_exit(process: subprocess.Popen, timeout_s: float) -> int:
    """`process.wait(timeout_s)`, woken by the exit itself: Popen's wait with a timeout
    polls, asleep up to 50 ms between two looks, and `qbo run`'s end waited for that."""
    exited = exits_within(process.pid, timeout_s)
    if exited is None:  # Popen's own wait
        return process.wait(timeout_s)
    return process.wait(None if exited else 0)  # not exited: TimeoutExpired, as Popen's
