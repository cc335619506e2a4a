"""Watching a run as it runs: what the atomic actions sensed and did, in robot time.

An `RunObserver` is told everything a viewer of the run needs (the world, every
control tick's poses, every sonar reading and camera image the actions used, every
decision's trace record, the events), as it happens.  The Foxglove recorder
(server/foxglove/) is one; the executor calls none when it has no observer.

`WatchedRobot` stands between the actions and the robot: it forwards every call
unchanged and tells the observer what went through it, so what is recorded is what the
actions sensed (no extra sonar reading, which would draw noise and change the run).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Protocol

import numpy as np

from sim.robot import Odometry, Robot

if TYPE_CHECKING:
    from classifier.recognizer import Detection
    from sim.scenario import Box, Scenario

Pose2D = tuple[float, float, float]  # world x (m), y (m), yaw (degrees CCW)


class RunObserver(Protocol):
    """Told what happens in one run; every `t_s` is the robot's clock (seconds).

    All calls come from the run's thread, in time order.
    """

    busy_s: float  # wall seconds spent in these calls so far (summary.json's "recording")

    def begin(self, scenario: Scenario, obstacles: Sequence[tuple[str, Box]],
              t_s: float) -> None:
        """Once, when the world is built and the robot has settled: the static world, each
        obstacle with the name the record gives it (World.body_name)."""

    def tick(self, t_s: float, truth: Pose2D | None, odometry: Odometry,
             head_deg: tuple[float, float]) -> None:
        """After every control tick: the true pose (None on a robot with no ground
        truth), the odometry and the measured head (pan, tilt)."""

    def sonar(self, t_s: float, ranges_m: tuple[float, float]) -> None:
        """Each time the actions read the sonars: (front left, front right) in metres."""

    def image(self, t_s: float, image: np.ndarray, detection: Detection) -> None:
        """Each camera image the recogniser was shown, with what it found."""

    def obstacle_placed(self, t_s: float, name: str, box: Box) -> None:
        """An event put a new obstacle in the world."""

    def decision(self, t_s: float, record: dict) -> None:
        """After each decision: its trace record (the line of trace.jsonl)."""

    def event(self, t_s: float, event: dict) -> None:
        """A run event (target_found, obstacle_found, reached, ...)."""

    def wire(self, t_s: float, side: str, text: str) -> None:
        """A transcript entry: a line to or from the decision program (wire/transcript.py)."""

    def end(self) -> None:
        """Once, last, also when the run was interrupted or failed: whatever the
        observer writes must be whole after this."""


class Observers:
    """Several observers as one: each call goes to every one of them, in order (the
    run's file, then the live view); `busy_s` is what they cost together."""

    def __init__(self, *observers: RunObserver):
        self.observers = observers

    @property
    def busy_s(self) -> float:
        return sum(observer.busy_s for observer in self.observers)

    def __getattr__(self, call: str) -> Callable[..., None]:
        if call not in _OBSERVER_CALLS:
            raise AttributeError(call)

        def every(*args) -> None:
            for observer in self.observers:
                getattr(observer, call)(*args)
        return every


_OBSERVER_CALLS = frozenset(name for name in vars(RunObserver)
                            if not name.startswith("_") and name != "busy_s")


# what a WatchedRobot passes on as it is: the Robot protocol's members (sim/robot.py), all
# but the two whose results the observer hears of
_PASSED_ON = frozenset(name for name in (*vars(Robot), *Robot.__annotations__)
                       if not name.startswith("_")) - {"tick", "sonar_ranges"}


class WatchedRobot:
    """A Robot that forwards to `robot` and tells `observer` what passed through: the
    poses after each tick and every sonar reading; the rest of the Robot protocol is
    passed on as it is."""

    def __init__(self, robot: Robot, observer: RunObserver,
                 truth: Callable[[], Pose2D] | None = None):
        self._robot = robot
        self._observer = observer
        self._truth = truth

    def __getattr__(self, name: str):
        if name in _PASSED_ON:
            return getattr(self._robot, name)
        raise AttributeError(f"a watched robot has only the Robot protocol: no {name!r}")

    def tick(self) -> None:
        self._robot.tick()
        self.observe_tick()

    def observe_tick(self) -> None:
        """Tell the observer the present poses (also called by the executor at the start)."""
        self._observer.tick(self._robot.time_s(), None if self._truth is None else self._truth(),
                            self._robot.odometry(), self._robot.head_position())

    def sonar_ranges(self) -> tuple[float, float]:
        ranges = self._robot.sonar_ranges()
        self._observer.sonar(self._robot.time_s(), ranges)
        return ranges
