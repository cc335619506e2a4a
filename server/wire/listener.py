"""The TCP listener: one decision program at a time drives the robot.

The episode runs in the calling (main) thread, so that Ctrl-C and SIGTERM reach it
as KeyboardInterrupt and it can record `interrupted`.  A background thread accepts
connections: the first waits for the main thread, any other while an episode is
active gets the single line `busy` and is closed (docs/reference/protocol.md, Transport).
"""

from __future__ import annotations

import errno
import ipaddress
import queue
import socket
import threading
from collections.abc import Callable

from sim.errors import SetupError

DEFAULT_HOST = "127.0.0.1"  # `localhost` is IPv4 on these machines
DEFAULT_PORT = 50001  # the paper's `?- top(localhost, 50001).`


class ServerError(SetupError):
    """The server cannot start (e.g. the port is taken); the message names host and port."""


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


class ActionServer:
    """Listens on host:port (port 0 picks a free one: see `address`)."""

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT, *,
                 allow_remote: bool = False):
        if not is_loopback(host) and not allow_remote:
            raise ServerError(
                f"refusing to listen on {host}:{port}: it is not a loopback address, and "
                "anyone who can reach it can drive the robot (pass --allow-remote to mean it)")
        self._listening = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self._listening.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self._listening.bind((host, port))
        except OSError as exc:
            self._listening.close()
            why = "address already in use" if exc.errno == errno.EADDRINUSE else exc.strerror
            raise ServerError(f"cannot listen on {host}:{port}: {why}") from exc
        self._listening.listen(8)
        self.address: tuple[str, int] = self._listening.getsockname()
        self._waiting: queue.Queue[socket.socket | None] = queue.Queue()
        self._active = threading.Event()
        self._closed = threading.Event()
        self._acceptor = threading.Thread(target=self._accept_forever, daemon=True,
                                          name="qbo-acceptor")
        self._acceptor.start()

    def serve(self, run_episode: Callable[[socket.socket], object],
              max_episodes: int | None = None) -> None:
        """Run `run_episode(conn)` for each client in turn, `max_episodes` times or forever."""
        served = 0
        try:
            while max_episodes is None or served < max_episodes:
                conn = self._next_client()
                if conn is None:  # closed from another thread
                    return
                try:
                    run_episode(conn)
                finally:
                    conn.close()
                    self._active.clear()
                served += 1
        finally:
            self.close()

    def close(self) -> None:
        """Stop listening; a serve() waiting for its next client returns (any thread) at
        once: the None queued behind any client accepted before wakes it."""
        self._closed.set()
        self._listening.close()
        self._waiting.put(None)

    def __enter__(self) -> ActionServer:
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def _next_client(self) -> socket.socket | None:
        """The next accepted client; None once closed with no client left waiting (one
        accepted before close() is still served: it connected to a listening server)."""
        while True:
            try:  # a timeout, so that a KeyboardInterrupt is seen while waiting
                return self._waiting.get(timeout=0.2)  # None: closed
            except queue.Empty:
                if self._closed.is_set():
                    return None

    def _accept_forever(self) -> None:
        while True:
            try:
                conn, _ = self._listening.accept()
            except OSError:
                return  # the listening socket was closed
            if self._active.is_set():
                _turn_away(conn)
            else:
                self._active.set()
                self._waiting.put(conn)


def _turn_away(conn: socket.socket) -> None:
    try:
        conn.sendall(b"busy\n")
    except OSError:
        pass  # it went away first; nothing to tell it
    finally:
        conn.close()
