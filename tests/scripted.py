"""Test fixtures: a scripted executor and a server running in a thread.

The scripted executor replays recorded answers instead of moving a robot; it is a
test fixture only, never a mode of the product.
"""

from __future__ import annotations

import socket
import threading
from collections import deque
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

from server.episode import Episode, EpisodeResult
from server.executor import REACHED
from server.listener import ActionServer
from server.protocol import FORWARD, SEARCH, LookResult, Operator, SensorBlock
from server.transcript import Transcript


class ScriptedExecutor:
    """Answers from lists; `reached` when an action finds no block left; records its calls."""

    def __init__(self, blocks: list[SensorBlock], looks: list[LookResult]):
        self._blocks = deque(blocks)
        self._looks = deque(looks)
        self._last = blocks[0]
        self._ran_out = False
        self.operators: list[Operator] = []
        self.finished: tuple[str, int] | None = None

    def sim_time_s(self) -> float:
        return float(len(self.operators))

    def sense(self) -> SensorBlock:
        return self._next_block()

    def none(self) -> SensorBlock:
        self.operators.append(Operator("none"))
        return self._next_block()

    def looking_qbo(self) -> LookResult:
        self.operators.append(Operator("looking_Qbo"))
        return self._looks.popleft() if self._looks else LookResult(False)

    def forward_qbo(self, direction_deg: float) -> SensorBlock:
        self.operators.append(Operator(FORWARD, direction_deg))
        return self._next_block()

    def search_qbo(self, direction_deg: float) -> SensorBlock:
        self.operators.append(Operator(SEARCH, direction_deg))
        return self._next_block()

    def end_status(self) -> str | None:
        return REACHED if self._ran_out else None

    def finish(self, result) -> None:
        assert self.finished is None, "finish called twice"
        self.finished = (result.status, result.decisions)

    def _next_block(self) -> SensorBlock:
        if self._blocks:
            self._last = self._blocks.popleft()
        else:
            self._ran_out = True
        return self._last


class ServerThread:
    """An ActionServer on a free loopback port serving `episodes` episodes in a thread."""

    def __init__(self, executors: list, transcript_dir: Path | None, **episode_options):
        self.server = ActionServer("127.0.0.1", 0)
        self.address = self.server.address
        self.results: list[EpisodeResult] = []
        self.transcripts: list[Transcript] = []
        self.error: BaseException | None = None
        self._executors = deque(executors)
        self._dir = transcript_dir
        self._options = episode_options
        self._thread = threading.Thread(target=self._serve, daemon=True)
        self._thread.start()

    def _serve(self) -> None:
        try:
            self.server.serve(self._episode, max_episodes=len(self._executors))
        except BaseException as exc:  # reported by join(), not lost in the thread
            self.error = exc

    def _episode(self, conn) -> None:
        executor = self._executors.popleft()
        n = len(self.results) + 1
        path = None if self._dir is None else self._dir / f"transcript{n}.txt"
        transcript = Transcript(path, executor.sim_time_s)
        self.transcripts.append(transcript)
        self.results.append(Episode(executor, transcript, **self._options).run(conn))

    def join(self, timeout: float = 30.0) -> None:
        self._thread.join(timeout)
        assert not self._thread.is_alive(), "the server thread did not finish"
        if self.error is not None:
            raise self.error


@contextmanager
def server_thread(executors: list, transcript_dir: Path | None = None,
                  **episode_options) -> Iterator[ServerThread]:
    thread = ServerThread(executors, transcript_dir, **episode_options)
    try:
        yield thread
    finally:
        thread.server.close()
    thread.join()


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
