"""Keep PyBullet's chatter off standard output.

Some of it ("pybullet build time", URDF warnings) is printed from C straight to file
descriptor 1, so sys.stdout redirection does not catch it: this redirects the
descriptor itself, to standard error, for the duration of a block.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def stdout_to(fd: int) -> Iterator[None]:
    """File descriptor 1 goes to `fd` for the duration of a block."""
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(fd, 1)
    try:
        yield
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)


def stdout_to_stderr():
    return stdout_to(2)


def import_pybullet():
    """`import pybullet` without its build-time banner on stdout."""
    with stdout_to_stderr():
        import pybullet
    return pybullet
