"""Standard streams a command was started without (`qbo run ... >&-`), opened on
/dev/null before anything else.

Python leaves sys.stdout None for a closed fd 1, and the next file the process opens
takes that free descriptor: then whatever writes to fd 1 (PyBullet's C warnings, a child
that inherits it) writes into that file, which may be a record.  With /dev/null there,
the command runs as if its output went nowhere, and its record is whole.
"""

from __future__ import annotations

import os
import sys

_STREAMS = ((0, "stdin", os.O_RDONLY, "r"), (1, "stdout", os.O_WRONLY, "w"),
            (2, "stderr", os.O_WRONLY, "w"))


def open_closed_streams() -> None:
    """/dev/null on each of fds 0, 1 and 2 that is closed, and sys's stream on it."""
    for fd, name, flags, mode in _STREAMS:
        try:
            os.fstat(fd)
            continue
        except OSError:
            pass
        opened = os.open(os.devnull, flags)  # the lowest free descriptor: fd, in order
        if opened != fd:
            os.dup2(opened, fd)
            os.close(opened)
        # the process's own stream, open as long as it lives
        setattr(sys, name, open(fd, mode, closefd=False))  # noqa: SIM115
