"""Test helpers: a server in a thread, raw servers that say anything, free ports.

The executor the tests drive is the product's ReplayExecutor (server/wire/replay.py):
recorded sensor blocks and looks played back.
"""

from __future__ import annotations

import socket
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from server.wire.serving import EpisodeThread
from server.wire.transcript import Transcript


def server_thread(executors: list, transcript_dir: Path | None = None,
                  **options) -> EpisodeThread:
    """An EpisodeThread whose episode n writes transcript<n>.txt into `transcript_dir`."""
    paths = None if transcript_dir is None else \
        [transcript_dir / f"transcript{n}.txt" for n in range(1, len(executors) + 1)]
    return EpisodeThread(executors, transcript_paths=paths, **options)


def transcript_text(transcript: Transcript) -> str:
    """A transcript as `side: text` lines, for assertion messages."""
    return "\n".join(f"{side}: {text}" for side, text in transcript.entries)


@contextmanager
def raw_server(script) -> Iterator[tuple[str, int]]:
    """A bare one-client server whose `script(conn)` says whatever a test needs."""
    listening = socket.socket()
    listening.bind(("127.0.0.1", 0))
    listening.listen(1)
    listening.settimeout(30)

    def serve() -> None:
        conn, _ = listening.accept()
        with conn:
            script(conn)

    thread = threading.Thread(target=serve, daemon=True)
    thread.start()
    try:
        yield listening.getsockname()
    finally:
        thread.join(30)
        listening.close()


def free_port() -> tuple[str, int]:
    """A loopback address where, a moment ago, nothing listened."""
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()
