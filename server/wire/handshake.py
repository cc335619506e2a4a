"""How a program that starts `qbo serve` learns where it listens, or why it cannot.

`qbo serve --ready-fd FD` (as s6's notification-fd) writes one JSON line on the inherited
file descriptor FD and closes it: {"address": [host, port], "live": [host, port] or null}
once it listens, or {"error": the one-line reason, "exit": its exit code} when it cannot
serve (a scenario, a port, ROS).  A server that dies first closes FD with nothing written.
stdout stays for people.  `Handshake` is the server's end, `await_handshake` the starter's.
"""

from __future__ import annotations

import json
import os

from sim.errors import QboError


class Handshake:
    """The server's end: `ready` or `fail`, whichever comes first, once."""

    def __init__(self, fd: int):
        self._fd: int | None = fd

    def ready(self, address: tuple[str, int], live: tuple[str, int] | None) -> None:
        self._say({"address": list(address), "live": None if live is None else list(live)})

    def fail(self, error: QboError) -> bool:
        """Say why the server cannot serve; False when it had said it listens already."""
        return self._say({"error": str(error), "exit": error.exit_code})

    def _say(self, fields: dict) -> bool:
        if self._fd is None:
            return False
        fd, self._fd = self._fd, None
        with os.fdopen(fd, "w") as channel:
            channel.write(json.dumps(fields) + "\n")
        return True


def await_handshake(fd: int) -> dict | None:
    """The server's line, read from the read end `fd` (closed after): a dict with
    "address" (and "live"), or with "error" and "exit"; None when it died first."""
    with os.fdopen(fd, "r") as channel:
        line = channel.readline()
    return json.loads(line) if line else None
