"""A bare protocol client: the socket and its line reader, closed together.

For measurements (server/bench) and tests that speak the wire by hand: the reader keeps
the connection open after the socket alone is closed, and the server would never see
the client leave (a thing learned on these machines).
"""

from __future__ import annotations

import socket


class LineClient:
    """A connection to the action server, read line by line (bytes, newline kept)."""

    def __init__(self, address: tuple[str, int]):
        self.conn = socket.create_connection(address, timeout=30)
        self.reader = self.conn.makefile("rb")

    def lines(self, n: int) -> list[bytes]:
        return [self.reader.readline() for _ in range(n)]

    def close(self) -> None:
        self.reader.close()
        self.conn.close()
