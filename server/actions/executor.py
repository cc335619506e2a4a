"""The executor interface: what every decider drives, and how an episode ends.

A decider is whatever chooses the next action: the decision program over the wire
(server/wire/episode.py), its rules in Python (baselines/paper_python.py), the planners
and Bug2 (baselines/).  An executor is the body side: the atomic actions on a robot
(actions/goal_executor.py on the simulated Q.bo), or a recorded episode played back
(server/wire/replay.py).  Every decider talks to every executor through `Executor`.

The vocabulary is the paper's: an `Operator` names an atomic action, a `SensorBlock`
is what the robot sensed after one, a `Sighting` is what `looking_Qbo` saw.  None of
them carries ground truth: odometry, the obstacle flag and the camera are all a
decider ever sees.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TYPE_CHECKING, Protocol

if TYPE_CHECKING:
    from sim.robot import Robot



class OperatorName(StrEnum):
    """The four operators of docs/reference/protocol.md, as the wire spells them."""

    NONE = "none"  # do nothing, sense again
    LOOKING = "looking_Qbo"  # the head sweeps for the target; the base stays
    FORWARD = "forward_Qbo"  # turn toward a direction, then one step ahead
    SEARCH = "search_Qbo"  # go round the obstacle in front, toward a direction


BARE_OPERATORS = (OperatorName.NONE, OperatorName.LOOKING)  # no argument
DIRECTED_OPERATORS = (OperatorName.FORWARD, OperatorName.SEARCH)  # a direction (degrees)


class EndStatus(StrEnum):
    """How an episode ended; written to files as its value (docs/reference/protocol.md's words)."""

    REACHED = "reached"  # the judge found the target within reach: the goal is done
    BUDGET_EXHAUSTED = "budget_exhausted"  # out of decisions or robot time: cut short
    PROTOCOL_ERROR = "protocol_error"  # three bad operator lines in a row
    CLIENT_DISCONNECTED = "client_disconnected"  # the decision program left or went silent
    INTERRUPTED = "interrupted"  # SIGINT or SIGTERM stopped the episode
    SERVER_ERROR = "server_error"  # the server itself failed (a bug; not in the protocol)
    PLAN_FAILED = "plan_failed"  # a baseline gave up: its model and the world disagreed
    TARGET_NOT_FOUND = "target_not_found"  # a baseline never saw the target to plan to


@dataclass(frozen=True)
class Operator:
    """One operator of docs/reference/protocol.md; `direction_deg` only for forward/search."""

    name: str
    direction_deg: float | None = None

    def __str__(self) -> str:
        if self.direction_deg is None:
            return self.name
        return f"{self.name}({format_number(self.direction_deg)})"


def format_number(value: float) -> str:
    """A float as text that SWI-Prolog's number_codes/2 reads back exactly.

    Python's repr is the shortest round-tripping form; Prolog wants a dot in the
    mantissa (`1e-05` becomes `1.0e-05`).
    """
    if not math.isfinite(value):
        raise ValueError(f"refusing to send a non-finite number: {value!r}")
    text = repr(float(value))
    mantissa, e, exponent = text.partition("e")
    if e and "." not in mantissa:
        text = f"{mantissa}.0e{exponent}"
    return text


@dataclass(frozen=True)
class SensorBlock:
    """The four lines sent on connect and after every action (odometry, not truth)."""

    direction_deg: float
    x_m: float
    y_m: float
    obstacle: bool


@dataclass(frozen=True)
class Sighting:
    """What one looking_Qbo saw: found, the target's absolute direction (degrees,
    odometry frame; 0.0 when not found) and the camera's range estimate (metres, or
    None).  The wire sends the first two; the baselines use the range too."""

    found: bool
    direction_deg: float = 0.0
    range_m: float | None = None


class ActionEnd(StrEnum):
    """What ended an action (the trace's `ended_by`)."""

    DISTANCE = "distance"  # it moved as far as it was to move
    OBSTACLE = "obstacle"  # a front sonar read under actions/atomic.py's threshold
    BOUND = "bound"  # its hard bound in robot time ran out first
    BOXED_IN = "boxed_in"  # search_Qbo found no free direction and stayed
    LOOKED = "looked"  # looking_Qbo saw the target, or finished its sweep
    NOTHING = "nothing"  # `none`: nothing was done
    TIME = "time"  # an open-loop move ran for the time its length needs
    TURNED = "turned"  # a full sonar sweep was turned
    HEADING = "heading"  # a turn reached its heading


@dataclass
class Outcome:
    """How an action ended: what the trace records for each decision."""

    action: str
    ended_by: ActionEnd
    moved_m: float = 0.0
    duration_s: float = 0.0
    detail: dict = field(default_factory=dict)

    @property
    def found_obstacle(self) -> bool:
        """The action itself stopped for an obstacle: the report must say so even when the
        one sonar reading taken afterwards misses its echo."""
        return self.ended_by in (ActionEnd.OBSTACLE, ActionEnd.BOXED_IN)


@dataclass(frozen=True)
class EpisodeResult:
    """What a decider reports to `Executor.finish` when its episode is over."""

    status: EndStatus
    decisions: int  # actions answered with a sensor block (looking_Qbo not counted)
    bad_lines: int = 0  # wire only: operator lines that broke the grammar
    client_wait_s: float = 0.0  # wire only: wall time spent waiting for the client
    reason: str = ""  # why it ended so, when it was a failure (a lost robot, an error)


class Executor(Protocol):
    """The body side of an episode.  The lifecycle, in the order a decider meets it:

    1. construction (the executor's own): the world and the robot are set up, the
       odometry is zeroed at the start pose.  Once per episode; in a mission
       (the protocol, Missions) once per mission, and each later goal's executor starts
       where the goal before it ended, the odometry running on.
    2. `sense()`: the first sensor block, when the decider starts (the wire sends it
       on connect).  Once, before any action.
    3. the actions, repeated until the episode ends: `looking_qbo()`, `none()`,
       `forward_qbo(d)`, `search_qbo(d)`, and `perform(name, move)` for a decider's
       own moves.  Each returns only when its action has ended, within a hard bound
       in robot time (the atomic actions' bounds are in actions/atomic.py), and
       returns what the robot sensed.  Every action but `looking_qbo` is one decision.
    4. `end_status()`: asked after every decision; not None ends the episode.
    5. `finish(result)`: exactly once, however the episode ended (also on an error or
       an interruption), after which the executor is not used again.
    """

    body: Robot
    """The body's sensed interface (sim/robot.py: odometry, sonars, head, camera; never
    ground truth), for deciders that compose moves of their own from the primitives
    of actions/atomic.py.  It is read between decisions; it moves only in `perform`."""

    def robot_time_s(self) -> float:
        """The robot's clock in seconds since the episode (or mission) began, for records.
        Any time."""

    def sense(self) -> SensorBlock:
        """The sensor block now (odometry and the obstacle flag), without moving."""

    def looking_qbo(self) -> Sighting:
        """looking_Qbo: the head sweeps, the base stays; ends at the first recognition
        or after the sweep (bound 12 s robot time).  Not a decision."""

    def none(self) -> SensorBlock:
        """Do nothing; also the answer to a bad line.  One decision, no motion."""

    def forward_qbo(self, direction_deg: float) -> SensorBlock:
        """forward_Qbo(D): face D, then move ahead a fixed distance or until an obstacle
        (bounds 15 s for the turn, 5 s for the move).  One decision."""

    def search_qbo(self, direction_deg: float) -> SensorBlock:
        """search_Qbo(D): scan a full turn, face the free direction closest to D and move
        ahead as forward_Qbo does (bound 25 s for the scan).  One decision."""

    def perform(self, name: str, move: Callable[[Robot], Outcome]) -> SensorBlock:
        """One decision of a decider's own: `move(robot)` runs on the robot and must
        end within its own bound; `name` is what the trace records as the operator."""

    def end_status(self) -> EndStatus | None:
        """REACHED (the current goal) or BUDGET_EXHAUSTED once the episode should end,
        else None.  Asked after every decision."""

    def finish(self, result: EpisodeResult) -> None:
        """The episode is over: write the record, release the world.  Exactly once."""


def act(executor: Executor, operator: Operator) -> SensorBlock:
    """Carry out one decided operator (not looking_Qbo, which answers a Sighting)."""
    if operator.name == OperatorName.FORWARD:
        return executor.forward_qbo(operator.direction_deg)
    if operator.name == OperatorName.SEARCH:
        return executor.search_qbo(operator.direction_deg)
    if operator.name == OperatorName.NONE:
        return executor.none()
    raise ValueError(f"{operator} is not an action answered with a sensor block")
