"""A log of everything a process prints: file descriptor 1 copied into a file.

`qbo run` prints the decision program's log, and keeps it in the record's log.txt.  The
program may be pyswip's Prolog in this process, writing to fd 1 from C, or a swipl child
that inherits fd 1: so the copy is made at the descriptor (a pipe and a pump thread),
not at sys.stdout.
"""

from __future__ import annotations

import contextlib
import os
import sys
import threading
from collections.abc import Iterator
from pathlib import Path


@contextlib.contextmanager
def tee_stdout(path: Path) -> Iterator[None]:
    """Copy everything written to file descriptor 1 (Prolog's too) into `path`."""
    sys.stdout.flush()
    read_end, write_end = os.pipe()
    saved = os.dup(1)
    os.dup2(write_end, 1)
    os.close(write_end)

    def pump() -> None:
        with open(path, "wb") as log, os.fdopen(read_end, "rb", buffering=0) as pipe:
            while chunk := pipe.read(65536):
                log.write(chunk)
                log.flush()
                os.write(saved, chunk)

    thread = threading.Thread(target=pump, daemon=True)
    thread.start()
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)  # closes the pipe's last write end: the pump sees EOF
        thread.join(10)
        os.close(saved)
