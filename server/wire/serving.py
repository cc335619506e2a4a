"""Where the listener meets an episode: the one place that wires them together.

`serve_episode` runs one episode on a connected socket, within a decision budget;
`qbo serve` calls it for each client in its main thread.  `MissionGoals` is the one loop
from missions to their goals' executors.  `EpisodeThread` serves a fixed list of
executors, or a mission's goals, on a free 127.0.0.1 port in a background thread, for a
caller that then starts the decision program itself (the evaluation's `paper` method, the
protocol benchmark, the tests).
"""

from __future__ import annotations

import socket
import threading
from collections import deque
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Protocol

from server.actions.budget import DecisionBudget
from server.actions.executor import EpisodeResult, Executor
from server.wire.episode import Episode
from server.wire.listener import ActionServer
from server.wire.transcript import Transcript, TranscriptListener


def serve_episode(conn: socket.socket, executor: Executor, transcript: Transcript, *,
                  max_decisions: int | None = None,
                  idle_timeout_s: float | None = None) -> EpisodeResult:
    """One episode of docs/reference/protocol.md on `conn`; `max_decisions` None means no budget."""
    if max_decisions is not None:
        executor = DecisionBudget(executor, max_decisions)
    return Episode(executor, transcript, idle_timeout_s=idle_timeout_s).run(conn)


class MissionExecutor(Executor, Protocol):
    """An executor of one goal of a mission (actions/goal_executor.py's GoalExecutor)."""

    @property
    def mission_over(self) -> bool:
        """After finish(): no goal follows this one (the last, or this one unreached)."""

    def next_goal(self) -> MissionExecutor | None:
        """After finish(): the next goal's executor; None once the mission is over."""


class MissionGoals:
    """The executors of missions' goals, one a connection, in order: the next goal's
    exists only once the one before it has finished, and a new mission (from `start`)
    begins when one is over, up to `missions` of them (None: without end).  The one
    mission -> goal loop: `qbo serve` and EpisodeThread both take their executors here."""

    def __init__(self, start: Callable[[], MissionExecutor], missions: int | None = 1, *,
                 goals: int | None = None):
        """`goals`: how many episodes a single mission makes, when known (its len)."""
        self._start = start
        self._missions = missions
        self.begun = 0  # missions begun
        self.current: MissionExecutor | None = None  # the goal served last
        self._goals = goals

    def __len__(self) -> int:
        return self._goals if self._goals is not None else 0

    def popleft(self) -> MissionExecutor | None:
        """The next goal's executor (a new mission's first when the last one is over);
        None once the missions are over."""
        if self.current is not None and not self.current.mission_over:
            self.current = self.current.next_goal()
        elif self._missions is None or self.begun < self._missions:
            self.begun += 1
            self.current = self._start()
        else:
            self.current = None
        return self.current

    @property
    def over(self) -> bool:
        """The last mission is over (the last goal served ended it)."""
        return self._missions is not None and self.begun >= self._missions \
            and self.current is not None and self.current.mission_over


class EpisodeThread:
    """Serves one episode per executor, in order, on a free loopback port, in a thread.

    Use it as a context manager: on exit the server stops listening (a client already
    accepted is still served) and the thread is joined; an exception raised in the
    thread is raised there.  `transcripts[i]` is episode i's transcript;
    `transcript_listeners[i]`, when given, is told its entries (Transcript's listener).
    With MissionGoals, the server stops listening once the mission is over, also when a
    goal ended unreached before the last (the next connection is refused).
    """

    def __init__(self, executors: Sequence[Executor] | MissionGoals, *,
                 transcript_paths: Sequence[Path | None] | None = None,
                 transcript_listeners: Sequence[TranscriptListener | None] | None = None,
                 max_decisions: int | None = None, idle_timeout_s: float | None = None,
                 join_timeout_s: float = 30.0):
        self.server = ActionServer("127.0.0.1", 0)
        self.address = self.server.address
        self.results: list[EpisodeResult] = []
        self.transcripts: list[Transcript] = []
        self.error: BaseException | None = None
        self._executors = executors if isinstance(executors, MissionGoals) \
            else deque(executors)
        self._planned = len(executors)
        self._paths = deque(transcript_paths or [None] * len(executors))
        self._listeners = deque(transcript_listeners or [None] * len(executors))
        self._options = {"max_decisions": max_decisions, "idle_timeout_s": idle_timeout_s}
        self._join_timeout_s = join_timeout_s
        self._thread = threading.Thread(target=self._serve, daemon=True, name="qbo-episodes")
        self._thread.start()

    def _serve(self) -> None:
        try:
            self.server.serve(self._episode, max_episodes=len(self._executors))
        except BaseException as exc:  # raised by join(), not lost in the thread
            self.error = exc

    @property
    def connected(self) -> bool:
        """A client has been accepted (its first episode has begun)."""
        return bool(self.transcripts)

    @property
    def finished(self) -> bool:
        """Every episode has ended (or the server thread has stopped)."""
        return len(self.results) >= self._planned or not self._thread.is_alive()

    def _episode(self, conn: socket.socket) -> None:
        executor = self._executors.popleft()
        if executor is None:  # a mission ended before its last goal: nobody to serve
            self.server.close()
            return
        transcript = Transcript(self._paths.popleft(), executor.robot_time_s,
                                listener=self._listeners.popleft())
        self.transcripts.append(transcript)
        self.results.append(serve_episode(conn, executor, transcript, **self._options))
        if isinstance(self._executors, MissionGoals) and self._executors.over:
            self._planned = len(self.results)  # no goal follows
            self.server.close()

    def join(self) -> None:
        """Stop listening, wait for the episode under way, re-raise the thread's error."""
        self.server.close()
        self._thread.join(self._join_timeout_s)
        if self._thread.is_alive():
            raise TimeoutError(f"the episode server on {self.address[0]}:{self.address[1]} "
                               f"did not finish within {self._join_timeout_s:g} s")
        if self.error is not None:
            raise self.error

    def __enter__(self) -> EpisodeThread:
        return self

    def __exit__(self, *exc_info) -> None:
        self.join()
