"""The decision budget: one wrapper owns it, as Gymnasium's TimeLimit owns truncation.

Reaching the target ends an episode because the goal is done (termination); running
out of decisions ends it because it was cut short (truncation).  The executor judges
the first (and its robot-time limit); this wrapper adds the second, so that no decider
counts its own decisions against a limit: the wire's episode, paper-python, the
planners and Bug2 all run on a `DecisionBudget`.
"""

from __future__ import annotations

from collections.abc import Callable

from server.actions.executor import EndStatus, EpisodeResult, Executor, SensorBlock, Sighting
from sim.robot import Robot


class DecisionBudget:
    """An Executor that forwards to `inner` and ends the episode as BUDGET_EXHAUSTED
    after `max_decisions` decisions (none, forward_Qbo, search_Qbo, perform)."""

    def __init__(self, inner: Executor, max_decisions: int):
        if max_decisions < 1:
            raise ValueError(f"max_decisions must be at least 1, not {max_decisions}")
        self.inner = inner
        self.max_decisions = max_decisions
        self.decisions = 0

    @property
    def body(self) -> Robot:
        return self.inner.body

    def robot_time_s(self) -> float:
        return self.inner.robot_time_s()

    def sense(self) -> SensorBlock:
        return self.inner.sense()

    def looking_qbo(self) -> Sighting:
        return self.inner.looking_qbo()  # not a decision: it answers, it does not act

    def none(self) -> SensorBlock:
        self.decisions += 1
        return self.inner.none()

    def forward_qbo(self, direction_deg: float) -> SensorBlock:
        self.decisions += 1
        return self.inner.forward_qbo(direction_deg)

    def search_qbo(self, direction_deg: float) -> SensorBlock:
        self.decisions += 1
        return self.inner.search_qbo(direction_deg)

    def perform(self, name: str, move: Callable) -> SensorBlock:
        self.decisions += 1
        return self.inner.perform(name, move)

    def end_status(self) -> EndStatus | None:
        """The executor's own end first (reached counts even on the last decision)."""
        ended = self.inner.end_status()
        if ended is None and self.decisions >= self.max_decisions:
            return EndStatus.BUDGET_EXHAUSTED
        return ended

    def finish(self, result: EpisodeResult) -> None:
        self.inner.finish(result)
