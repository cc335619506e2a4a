"""What an episode drives: one method per operator of PROTOCOL.md.

The atomic actions on the simulated Q.bo implement this (server/actions.py); tests
drive the episode with a scripted one.  Every action method returns only when its
action has ended, and what it returns is what the robot sensed (odometry and the
obstacle flag, never ground truth).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

from server.protocol import LookResult, SensorBlock

if TYPE_CHECKING:
    from server.episode import EpisodeResult

REACHED = "reached"
BUDGET_EXHAUSTED = "budget_exhausted"
PROTOCOL_ERROR = "protocol_error"
CLIENT_DISCONNECTED = "client_disconnected"
INTERRUPTED = "interrupted"
SERVER_ERROR = "server_error"  # not in PROTOCOL.md: the server itself failed (a bug)
END_STATUSES = (REACHED, BUDGET_EXHAUSTED, PROTOCOL_ERROR, CLIENT_DISCONNECTED, INTERRUPTED,
                SERVER_ERROR)


class Executor(Protocol):
    def sim_time_s(self) -> float:
        """The robot's clock, for the transcript."""

    def sense(self) -> SensorBlock:
        """The sensor block sent when the decision program connects."""

    def none(self) -> SensorBlock:
        """Do nothing; also the answer to a bad line (the robot does not move)."""

    def looking_qbo(self) -> LookResult:
        """Look for the target by moving the head."""

    def forward_qbo(self, direction_deg: float) -> SensorBlock:
        """Face the direction, then move ahead a fixed distance or until an obstacle."""

    def search_qbo(self, direction_deg: float) -> SensorBlock:
        """Find the free direction closest to the given one, face it and move ahead."""

    def end_status(self) -> str | None:
        """`reached` or `budget_exhausted` once the episode should end, else None."""

    def finish(self, result: EpisodeResult) -> None:
        """Called once when the episode has ended, however it ended."""
