"""Keep PyBullet's chatter off the terminal.

PyBullet prints from C straight to file descriptors 1 and 2 ("pybullet build time:
..." on import, "argv[0]=" on connect, URDF warnings on load), so sys.stdout
redirection does not catch it: `silenced()` points the descriptors themselves at
/dev/null for the duration of a block around PyBullet's own calls.  An exception raised
inside still propagates; nothing PyBullet prints there is about our run.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator


@contextlib.contextmanager
def redirected(fd: int, *descriptors: int) -> Iterator[None]:
    """The given file descriptors (default 1) go to `fd` for the duration of a block."""
    descriptors = descriptors or (1,)
    sys.stdout.flush()
    sys.stderr.flush()
    saved = [os.dup(d) for d in descriptors]
    for d in descriptors:
        os.dup2(fd, d)
    try:
        yield
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        for d, copy in zip(descriptors, saved, strict=True):
            os.dup2(copy, d)
            os.close(copy)


@contextlib.contextmanager
def silenced(*descriptors: int) -> Iterator[None]:
    """File descriptors 1 and 2 (or those given) go to /dev/null for a block."""
    with open(os.devnull, "wb") as null, redirected(null.fileno(), *(descriptors or (1, 2))):
        yield


def import_pybullet():
    """`import pybullet` without its build-time banner."""
    with silenced():
        import pybullet
    return pybullet
