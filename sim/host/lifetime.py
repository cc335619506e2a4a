"""A child process that ends with its parent, even when the parent is killed outright,
and a helper process born leaving Ctrl-C to its parent.

The ROS processes a run starts (the master, the simulated Q.bo) are stopped by their pid
when the run ends, on SIGINT and SIGTERM (server/ros/client/session.py); when the run itself is
killed with SIGKILL nothing of it runs to stop them, so each asks the kernel at its start
for a signal when its parent dies (Linux's PR_SET_PDEATHSIG).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
from collections.abc import Iterator
from multiprocessing import spawn
from pathlib import Path

PR_SET_PDEATHSIG = 1  # <linux/prctl.h>
_IGNORING_CTRL_C = Path(__file__).with_name("ignoring_ctrl_c.sh")
_HELPER_PYTHON = "QBO_HELPER_PYTHON"  # the interpreter ignoring_ctrl_c.sh starts


def end_with_parent(parent_pid: int, death_signal: int = signal.SIGTERM) -> None:
    """`death_signal` to this process when its parent dies; at once if `parent_pid` is
    gone already (the parent may have died before the request was made).  SIGKILL for a
    process with nothing to save: a ROS node's SIGTERM runs rospy's shutdown, which
    joins its connection threads with a timeout each and, its peers dying at the same
    moment, was seen to outlive the parent by more than 10 s."""
    _set_death_signal(death_signal)
    if os.getppid() != parent_pid:
        os.kill(os.getpid(), death_signal)


def outlive_parent() -> None:
    """Undo end_with_parent: this process goes on when its parent dies."""
    _set_death_signal(0)


def _set_death_signal(number: int) -> None:
    """The signal the kernel sends this process when its parent dies (0: none)."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, number, 0, 0, 0) != 0:
        raise OSError(ctypes.get_errno(), "prctl(PR_SET_PDEATHSIG) failed")


def ignore_ctrl_c_and_end_with_parent(parent_pid: int) -> None:
    """For a helper process (a pool's initializer: it runs before any task is unpickled,
    and this module imports nothing heavy, so it runs soon after the process starts):
    Ctrl-C is the parent's to handle (a terminal sends it to the whole group), and when
    the parent dies, even by SIGKILL, this process ends too: a pool worker blocked on
    its task queue would otherwise wait forever."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    end_with_parent(parent_pid)


@contextlib.contextmanager
def children_ignore_ctrl_c() -> Iterator[None]:
    """Start helper processes (multiprocessing's spawn) inside: they are born with SIGINT
    ignored, so a Ctrl-C that comes while one imports, before its initializer could ignore
    it, does not end it.  A terminal's Ctrl-C went to a drawing process half started,
    which died with a KeyboardInterrupt traceback and left its pool broken.  They start
    through ignoring_ctrl_c.sh, which ignores SIGINT and execs this interpreter; an
    ignored signal stays ignored through exec, and Python then installs no
    KeyboardInterrupt of its own.  This process keeps its own handler: were it to ignore
    Ctrl-C while the child starts, one sent in those milliseconds would be lost and the
    server would go on listening (tests/server/test_stopping.py, `after_s` 0)."""
    python = spawn.get_executable()
    os.environ[_HELPER_PYTHON] = os.fsdecode(python)
    spawn.set_executable(str(_IGNORING_CTRL_C))
    try:
        yield
    finally:
        spawn.set_executable(python)
        del os.environ[_HELPER_PYTHON]
