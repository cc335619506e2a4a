"""Stopping a command on SIGINT or SIGTERM, never in the middle of writing its record.

A terminal's Ctrl-C reaches every process of its group, and `qbo run` passes a signal on
to its server: a process may get the same stop twice, so the first SIGINT or SIGTERM
raises KeyboardInterrupt and those that follow are ignored.  Code that finishes a record
runs inside `deferred()`, and a stop that arrives there is raised when the block ends.
Python runs a handler only in the main thread, and the kernel may hand a signal to any
thread (rospy's, Dask's): the main thread, blocked in a `recv`, then slept on with the
stop pending.  So a thread reads the C-level handler's wakeup file descriptor and
interrupts the main thread's system call with SIGUSR2 (handled by nothing).  The command
line installs the handlers (`install`, once, in the main thread); the library only marks
the blocks, and without the handlers `deferred()` does nothing.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
from collections.abc import Iterator


class Stopping:
    """The process's stop: which signal came first, and whether one waits to be raised."""

    def __init__(self) -> None:
        self.signal: int | None = None
        self._deferring = 0  # depth of deferred() blocks in the main thread
        self._held = False  # a stop arrived inside one

    def _stop(self, signum: int, _frame) -> None:
        if self.signal is not None:
            return  # already stopping
        self.signal = signum
        if self._deferring:
            self._held = True
        else:
            raise KeyboardInterrupt

    @property
    def exit_code(self) -> int:
        """128 + the signal's number, as a shell reports a process that a signal ended."""
        return 128 + (self.signal or signal.SIGINT)


STOPS = (signal.SIGINT, signal.SIGTERM)
NUDGE = signal.SIGUSR2  # wakes the main thread from a system call, does nothing else


def installed() -> Stopping | None:
    """The process's Stopping, if install() has run: read from the signal disposition
    itself (the state is the process's, so no copy of it is kept here)."""
    handler = signal.getsignal(signal.SIGTERM)
    stopping = getattr(handler, "__self__", None)
    return stopping if isinstance(stopping, Stopping) else None


def install() -> Stopping:
    """Handle SIGINT and SIGTERM as above (SIGINT explicitly: a process that a shell
    starts in the background inherits it ignored), wherever the kernel delivers them.
    Once: a second call returns the Stopping the first installed."""
    if (stopping := installed()) is not None:
        return stopping
    stopping = Stopping()
    for stop in STOPS:
        signal.signal(stop, stopping._stop)
    signal.signal(NUDGE, lambda *_: None)
    _wake_the_main_thread_on_a_stop()
    return stopping


def _wake_the_main_thread_on_a_stop() -> None:
    read_end, write_end = os.pipe()
    os.set_blocking(write_end, False)
    signal.set_wakeup_fd(write_end, warn_on_full_buffer=False)
    main = threading.main_thread().ident

    def nudge() -> None:
        while numbers := os.read(read_end, 16):
            if any(number in STOPS for number in numbers):
                signal.pthread_kill(main, NUDGE)

    threading.Thread(target=nudge, daemon=True, name="qbo-stop-nudge").start()


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """A block that a stop does not interrupt: raised as KeyboardInterrupt at its end."""
    stopping = installed()
    if stopping is None or threading.current_thread() is not threading.main_thread():
        yield  # signal handlers run in the main thread only: nothing to defer here
        return
    stopping._deferring += 1
    try:
        yield
    finally:
        stopping._deferring -= 1
        if not stopping._deferring and stopping._held:
            stopping._held = False
            raise KeyboardInterrupt
