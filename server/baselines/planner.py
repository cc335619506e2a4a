"""The "traditional dynamic planner" of the paper's Sec. 2, as a baseline.

Perceive once (a full sonar sweep into an occupancy grid, then looking_Qbo for the
target's direction and the camera's range estimate), plan a path with A*, and execute
it as open-loop metric moves (turn by an angle, drive a distance: no sensing during
them).  After each move, check that the expected state was reached: odometry within
tolerance of the pose the plan predicted, and the sonars seeing nothing the model did
not hold.  A deviation is a plan failure: `planner-strict` ends there
(`plan_failed`); `planner-replan` perceives again from where it believes it is and
plans anew.  It is what the paper argues against, built to be a fair opponent: the
map is inflated for its motion error and long legs are cut into checked moves.
"""

from __future__ import annotations

import math

from server.actions.executor import EndStatus, Executor
from server.baselines.decider import demo
from server.baselines.gridmap import INFLATION_M, NO_ECHO_M, GridMap
from server.baselines.navigation import (
    Echo,
    bearing_to_deg,
    distance_to_segment,
    open_loop_drive,
    open_loop_turn,
    sensor_echoes,
    sonar_sweep,
    target_estimate,
)
from sim.geometry import normalize_degrees

MAX_MOVE_M = 0.5  # long legs are cut into moves of at most this, each checked
POSITION_TOLERANCE_M = 0.12  # odometry vs the plan's expected position after a move
HEADING_TOLERANCE_DEG = 8.0  # the same for the heading after a turn
GOAL_RADIUS_M = 0.3  # plan to within this of the estimated target (reach is 0.5 m)
MAP_EXPLAINS_M = 0.2  # an echo within this of a mapped obstacle is expected
MAX_PLANS = 12  # planner-replan: perceive-and-plan rounds before giving up


class Planner:
    """One episode of the planner on an Executor (within its decision budget)."""

    def __init__(self, executor: Executor, replan: bool):
        self.executor = executor
        self.robot = executor.body
        self.replan = replan
        self.echoes: list[Echo] = []
        self.grid: GridMap | None = None
        self.goal: tuple[float, float] | None = None  # the target, odometry frame

    def run(self) -> EndStatus:
        """Perceive, plan, execute; `planner-replan` goes round again on a failure."""
        for _ in range(MAX_PLANS if self.replan else 1):
            # the sweep before the look: the world may change after perception (exp. 2)
            if status := self._perform("sweep", lambda robot: sonar_sweep(robot, self.echoes)):
                return status
            # out of sight (behind what appeared?): the model still holds where it was
            goal = target_estimate(self.executor) or self.goal
            if (status := self._ended()) is not None:
                return status
            if goal is None:
                return EndStatus.TARGET_NOT_FOUND
            self.goal = goal
            status = self._execute(self._plan(goal))
            if status is not None and status != EndStatus.PLAN_FAILED:
                return status
        return EndStatus.PLAN_FAILED

    def _plan(self, goal: tuple[float, float]) -> list[tuple[float, float]]:
        odo = self.robot.odometry()
        grid = GridMap((odo.x_m, odo.y_m))
        for echo in self.echoes:
            grid.add_echo(echo.x_m, echo.y_m, echo.beam_deg, echo.range_m)
        self.grid = grid
        path = grid.plan((odo.x_m, odo.y_m), goal, GOAL_RADIUS_M)
        return [] if path is None else _cut(path, (odo.x_m, odo.y_m))

    def _execute(self, waypoints: list[tuple[float, float]]) -> EndStatus | None:
        """The end status, PLAN_FAILED on a deviation, or None when the plan is done."""
        if not waypoints:
            return EndStatus.PLAN_FAILED
        for waypoint in waypoints:
            odo = self.robot.odometry()
            wanted = bearing_to_deg((odo.x_m, odo.y_m), waypoint)
            turn = normalize_degrees(wanted - odo.heading_deg)
            if (status := self._perform(f"turn({turn:.1f})",
                                        lambda robot, a=turn: open_loop_turn(robot, a))):
                return status
            if self._deviates(heading=wanted) or self._surprised(waypoint):
                return EndStatus.PLAN_FAILED
            distance = math.dist((odo.x_m, odo.y_m), waypoint)
            if (status := self._perform(f"drive({distance:.2f})",
                                        lambda robot, d=distance: open_loop_drive(robot, d))):
                return status
            if self._deviates(position=waypoint):
                return EndStatus.PLAN_FAILED
        return None

    def _perform(self, operator: str, action) -> EndStatus | None:
        self.executor.perform(operator, action)
        return self._ended()

    def _ended(self) -> EndStatus | None:
        return self.executor.end_status()

    def _deviates(self, heading: float | None = None,
                  position: tuple[float, float] | None = None) -> bool:
        odo = self.robot.odometry()
        if heading is not None and abs(normalize_degrees(odo.heading_deg - heading)) \
                > HEADING_TOLERANCE_DEG:
            return True
        return position is not None and \
            math.dist((odo.x_m, odo.y_m), position) > POSITION_TOLERANCE_M

    def _surprised(self, waypoint: tuple[float, float]) -> bool:
        """Facing the next leg: does a sonar echo lie on it that the map cannot explain?"""
        odo = self.robot.odometry()
        here = (odo.x_m, odo.y_m)
        for echo in sensor_echoes(self.robot):
            self.echoes.append(echo)
            if echo.range_m >= NO_ECHO_M:
                continue
            beam = math.radians(echo.beam_deg)
            hit = (echo.x_m + echo.range_m * math.cos(beam),
                   echo.y_m + echo.range_m * math.sin(beam))
            if distance_to_segment(hit, here, waypoint) < INFLATION_M \
                    and not self.grid.near_occupied(*hit, MAP_EXPLAINS_M):
                return True
        return False


def _cut(path: list[tuple[float, float]], start: tuple[float, float]) \
        -> list[tuple[float, float]]:
    """Split legs longer than MAX_MOVE_M into equal moves."""
    cut, here = [], start
    for waypoint in path:
        pieces = max(1, math.ceil(math.dist(here, waypoint) / MAX_MOVE_M))
        for k in range(1, pieces + 1):
            cut.append((here[0] + (waypoint[0] - here[0]) * k / pieces,
                        here[1] + (waypoint[1] - here[1]) * k / pieces))
        here = waypoint
    return cut


def main() -> dict:
    """`python -m server.baselines.planner`: planner-replan in experiment 1."""
    return demo("planner-replan", lambda executor: Planner(executor, replan=True).run())


if __name__ == "__main__":
    main()
