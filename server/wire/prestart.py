"""A command's child process forked as the program starts, before the child's command
line is known: it loads what it will need while the parent parses its own command line
and loads its own modules, then runs the command line the parent sends it, as a process
of its own that ends as a spawned one would (sim/host/exiting.py).

`qbo run` starts its server so (server/run.py): spawned once the run had parsed and
loaded, a new interpreter took 34 ms to start and 33 ms more to load the command line,
and none of its loading overlapped the run's (experiment 1, stamped timelines).  The
child is forked before any thread starts (fork copies the calling thread alone; a lock
another one held stays locked in the child); it installs the stop handlers its command
would at once, so that a Ctrl-C while it loads is a clean stop.  Until it begins its
command (loaded, its command line read) it ends with its parent: a usage error, --help,
a parent killed outright leave nothing behind; from then on it is a command of its own,
which a parent killed outright leaves to finish its record.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from typing import NoReturn

from sim.host.exiting import exits_within
from sim.host.lifetime import end_with_parent, outlive_parent


class Prestarted:
    """The parent's side of a prestarted child: `start` sends its command line; the rest
    is the part of subprocess.Popen's interface that `qbo run` uses for its server."""

    def __init__(self, pid: int, commands: int, stdout, ready_fd: int, ready_read: int):
        self.pid, self.stdout, self.returncode = pid, stdout, None
        self.ready_fd = ready_fd  # the number of the child's end of the ready pipe
        self.ready_read = ready_read  # this process's end of it
        self._commands: int | None = commands

    @classmethod
    def fork(cls, prepare: Callable[[], None], program: Callable[[], NoReturn]) -> Prestarted:
        """Fork the child: it runs `prepare()`, then, with the command line it is sent as
        sys.argv[1:], `program()`, which ends the process.  Its stdout is a pipe read
        from `stdout`, as Popen's stdout=PIPE."""
        if threading.active_count() > 1:
            raise RuntimeError("a prestarted child is forked before any thread starts, "
                               f"and {threading.active_count() - 1} run already")
        commands_read, commands_write = os.pipe()
        out_read, out_write = os.pipe()
        ready_read, ready_write = os.pipe()
        for stream in (sys.stdout, sys.stderr):  # else the child writes it out again
            stream.flush()
        parent = os.getpid()
        pid = os.fork()
        if pid == 0:
            for unused in (commands_write, out_read, ready_read):
                os.close(unused)
            os.dup2(out_write, sys.stdout.fileno())
            os.close(out_write)
            _child(parent, commands_read, prepare, program)
        for theirs in (commands_read, out_write, ready_write):  # EOF once the child's close
            os.close(theirs)
        return cls(pid, commands_write, os.fdopen(out_read, "r"), ready_write, ready_read)

    def start(self, argv: list[str]) -> None:
        """Send the child its command line (once)."""
        commands, self._commands = self._commands, None
        with contextlib.suppress(BrokenPipeError):  # it died first: its exit code says so
            os.write(commands, json.dumps(argv).encode())
        os.close(commands)

    def poll(self) -> int | None:
        if self.returncode is None:
            pid, status = os.waitpid(self.pid, os.WNOHANG)
            if pid:
                self.returncode = os.waitstatus_to_exitcode(status)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        """Popen.wait's: the exit code, or subprocess.TimeoutExpired after `timeout` s."""
        if self.returncode is not None or timeout is None:
            if self.returncode is None:
                self.returncode = os.waitstatus_to_exitcode(os.waitpid(self.pid, 0)[1])
            return self.returncode
        if exits_within(self.pid, timeout) is None:  # no pidfd: Popen's own way, a poll
            give_up = time.monotonic() + timeout
            while self.poll() is None and time.monotonic() < give_up:
                time.sleep(0.005)
        if self.poll() is None:
            raise subprocess.TimeoutExpired(f"prestarted child {self.pid}", timeout)
        return self.returncode

    def send_signal(self, number: int) -> None:
        if self.poll() is None:  # never a pid that was reaped, and perhaps reused
            os.kill(self.pid, number)

    def terminate(self) -> None:
        self.send_signal(signal.SIGTERM)

    def kill(self) -> None:
        self.send_signal(signal.SIGKILL)


def _child(parent: int, commands: int, prepare: Callable[[], None],
           program: Callable[[], NoReturn]) -> NoReturn:
    from sim.host.stopping import install

    stopping = install()  # what its command installs first: `installed` is the same then
    end_with_parent(parent, signal.SIGKILL)  # it has nothing to save until it has a command
    try:
        prepare()
        with os.fdopen(commands, "rb") as pipe:
            line = pipe.read()
    except KeyboardInterrupt:  # stopped before its command began: nothing to say
        os._exit(stopping.exit_code)
    if not line:  # the parent started no command (or ended first)
        os._exit(0)
    outlive_parent()
    sys.argv[1:] = json.loads(line)
    program()
    raise AssertionError("the program returned")  # it ends the process
