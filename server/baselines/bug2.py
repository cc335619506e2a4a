"""Bug2, the classical reactive navigator, as the reference a robotics user would reach for.

Find the target (looking_Qbo and the camera's range estimate) and draw the m-line from
here to it.  Go along it in sensed steps; when the sonars find an obstacle, follow its
boundary keeping it on the right, and leave it where the m-line is met again nearer
the target than where the obstacle was hit.  With only two front sonars, following a
boundary is done by probing: swing toward the obstacle until an echo, away until
clear, step ahead.  At the estimated target, look again and correct the goal.
"""

from __future__ import annotations

import math

from server.actions.atomic import (
    FORWARD_STEP_M,
    TURN_RATE_RADPS,
    back_off,
    move_ahead,
    turn_in_place,
    turn_to,
)
from server.actions.executor import ActionEnd, EndStatus, Executor, Outcome
from server.baselines.decider import demo
from server.baselines.navigation import bearing_to_deg, distance_to_segment, target_estimate
from sim.robot import Robot

FOLLOW_CLEAR_M = 0.5  # boundary following keeps the sonars' nearest echo beyond this
FOLLOW_STEP_M = 0.2
PROBE_DEG = 50.0  # how far each follow step swings toward the obstacle looking for it
CLEAR_MARGIN_DEG = 30.0  # turn this much further once clear: the cones are narrow
M_LINE_TOLERANCE_M = 0.12
LEAVE_GAIN_M = 0.15  # the leave point must be this much nearer the target than the hit
ARRIVED_M = 0.25  # believed distance to the estimated target that counts as there
MAX_LOOKS = 6
LOOP_TRAVEL_M = 1.0  # boundary travelled before being back at the hit point means a loop


def turn_while(robot: Robot, sign: float, keep_turning, max_deg: float) -> float:
    """Turn in place (sign +1 left) while `keep_turning()` holds, at most `max_deg`
    (bound: half again the time that needs, plus 2 s); returns the degrees turned."""
    deadline = robot.time_s() + 1.5 * math.radians(max_deg) / TURN_RATE_RADPS + 2.0
    return turn_in_place(robot, math.copysign(TURN_RATE_RADPS, sign), max_deg, deadline,
                         keep_turning=keep_turning)


def follow_step(robot: Robot) -> Outcome:
    """One probe of the boundary on the right: swing right until an echo, left until
    clear (plus a margin), then step ahead watching the sonars."""
    started = robot.time_s()
    backed = back_off(robot)  # room to turn: pressed on an obstacle, a turn only slips

    def clear() -> bool:
        return min(robot.sonar_ranges()) >= FOLLOW_CLEAR_M

    swung = turn_while(robot, -1.0, clear, PROBE_DEG)
    away = turn_while(robot, +1.0, lambda: not clear(), 360.0)
    if away > 0:
        turn_to(robot, robot.odometry().heading_deg + CLEAR_MARGIN_DEG)
    ended_by, moved = move_ahead(robot, FOLLOW_STEP_M)
    return Outcome("follow", ended_by, moved, robot.time_s() - started,
                   {"swung_deg": round(swung, 1), "away_deg": round(away, 1),
                    "backed_m": round(backed, 3)})


def go_step(robot: Robot, heading_deg: float, distance_m: float) -> Outcome:
    """Face the goal, step toward it watching the sonars (forward_Qbo's way of moving)."""
    started = robot.time_s()
    turned = turn_to(robot, heading_deg)
    ended_by, moved = move_ahead(robot, distance_m)
    return Outcome("go", ended_by if turned else ActionEnd.BOUND, moved,
                   robot.time_s() - started)


class Bug2:
    """One episode of Bug2 on an Executor (within its decision budget)."""

    def __init__(self, executor: Executor):
        self.executor = executor
        self.robot = executor.body

    def run(self) -> EndStatus:
        for _ in range(MAX_LOOKS):
            goal = target_estimate(self.executor)
            if (status := self._ended()) is not None:
                return status
            if goal is None:
                return EndStatus.TARGET_NOT_FOUND
            status = self._towards(goal)
            if status is not None:
                return status
        return EndStatus.PLAN_FAILED

    def _where(self) -> tuple[float, float]:
        odo = self.robot.odometry()
        return odo.x_m, odo.y_m

    def _towards(self, goal: tuple[float, float]) -> EndStatus | None:
        """Bug2 to the believed goal: None when there (look again), else the end status."""
        start = self._where()
        while math.dist(self._where(), goal) > ARRIVED_M:
            heading = bearing_to_deg(self._where(), goal)
            step = min(FORWARD_STEP_M, math.dist(self._where(), goal))
            block = self.executor.perform(
                "go", lambda robot, h=heading, d=step: go_step(robot, h, d))
            if (status := self._ended()) is not None:
                return status
            if block.obstacle and (status := self._follow(start, goal)) is not None:
                return status
        return None

    def _follow(self, start: tuple[float, float],
                goal: tuple[float, float]) -> EndStatus | None:
        """Follow the boundary until the m-line is met nearer the goal: None, or the end."""
        hit = self._where()
        hit_distance = math.dist(hit, goal)
        travelled = 0.0
        while True:
            before = self._where()
            self.executor.perform("follow", follow_step)
            if (status := self._ended()) is not None:
                return status
            here = self._where()
            travelled += math.dist(before, here)
            if travelled > LOOP_TRAVEL_M and math.dist(here, hit) < 2 * FOLLOW_STEP_M:
                return EndStatus.PLAN_FAILED  # round the obstacle and back: the goal is enclosed
            if travelled > FOLLOW_STEP_M and _on_line(here, start, goal) \
                    and math.dist(here, goal) < hit_distance - LEAVE_GAIN_M:
                return None

    def _ended(self) -> EndStatus | None:
        return self.executor.end_status()


def _on_line(point, start, goal) -> bool:
    """Within M_LINE_TOLERANCE_M of the segment start-goal."""
    return distance_to_segment(point, start, goal) <= M_LINE_TOLERANCE_M


def main() -> dict:
    """`python -m server.baselines.bug2`: Bug2 in experiment 1."""
    return demo("bug2", lambda executor: Bug2(executor).run())


if __name__ == "__main__":
    main()
