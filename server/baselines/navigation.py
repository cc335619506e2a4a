"""Moves and perception the baselines share, on the Robot interface only.

The paper's atomic actions sense while they run; a traditional planner's moves do not:
`open_loop_turn` and `open_loop_drive` command a velocity for the time the distance
needs and look at nothing meanwhile.  `sonar_sweep` turns a full circle recording every
sonar reading for a map, and `locate_target` finds the target with looking_Qbo,
turning to look elsewhere when it is not in view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from server.actions.atomic import (
    SEARCH_SCAN_BOUND_S,
    TURN_RATE_RADPS,
    back_off,
    search_qbo,
    stop,
    turn_full_circle,
    turn_to,
)
from server.actions.executor import ActionEnd, Executor, Outcome
from sim.geometry import normalize_degrees
from sim.robot import SONAR_MOUNTS, Robot

DRIVE_SPEED_MPS = 0.2  # as forward_Qbo drives
MIN_RANGE_M, MAX_RANGE_M = 0.3, 5.0  # what a range estimate from the camera is trusted to


@dataclass(frozen=True)
class Echo:
    """One sonar reading: where the sensor was (odometry frame), its beam, the range."""

    x_m: float
    y_m: float
    beam_deg: float
    range_m: float


def _ticks_for(duration_s: float, robot: Robot) -> int:
    return max(0, round(duration_s / robot.control_period_s))


def open_loop_turn(robot: Robot, angle_deg: float) -> Outcome:
    """Turn by an angle at TURN_RATE_RADPS for the time it takes; no sensing."""
    started = robot.time_s()
    ticks = _ticks_for(abs(math.radians(angle_deg)) / TURN_RATE_RADPS, robot)
    robot.set_base_velocity(0.0, math.copysign(TURN_RATE_RADPS, angle_deg))
    for _ in range(ticks):
        robot.tick()
    stop(robot)
    return Outcome("turn", ActionEnd.TIME, 0.0, robot.time_s() - started,
                   {"angle_deg": angle_deg})


def open_loop_drive(robot: Robot, distance_m: float) -> Outcome:
    """Drive straight at DRIVE_SPEED_MPS for the time the distance takes; no sensing."""
    started = robot.time_s()
    start = robot.odometry()
    robot.set_base_velocity(DRIVE_SPEED_MPS, 0.0)
    for _ in range(_ticks_for(distance_m / DRIVE_SPEED_MPS, robot)):
        robot.tick()
    stop(robot)
    odo = robot.odometry()
    return Outcome("drive", ActionEnd.TIME, math.dist((odo.x_m, odo.y_m), (start.x_m, start.y_m)),
                   robot.time_s() - started, {"distance_m": distance_m})


def sensor_echoes(robot: Robot) -> list[Echo]:
    """Both sonars' readings now, placed by odometry."""
    odo = robot.odometry()
    heading = math.radians(odo.heading_deg)
    echoes = []
    for (forward, left, yaw), reading in zip(SONAR_MOUNTS, robot.sonar_ranges(), strict=True):
        x = odo.x_m + forward * math.cos(heading) - left * math.sin(heading)
        y = odo.y_m + forward * math.sin(heading) + left * math.cos(heading)
        echoes.append(Echo(x, y, normalize_degrees(odo.heading_deg + yaw), reading))
    return echoes


def sonar_sweep(robot: Robot, into: list[Echo]) -> Outcome:
    """Turn a full circle in place, appending every reading of both sonars to `into`
    (backing off first when pressed on an obstacle, as search_Qbo does)."""
    started = robot.time_s()
    back_off(robot)
    count = len(into)
    whole = turn_full_circle(robot, lambda _: into.extend(sensor_echoes(robot)),
                             started + SEARCH_SCAN_BOUND_S)
    return Outcome("sweep", ActionEnd.TURNED if whole else ActionEnd.BOUND, 0.0,
                   robot.time_s() - started, {"readings": len(into) - count})


def target_estimate(executor: Executor, rounds: int = 3) -> tuple[float, float] | None:
    """Where the target is (odometry frame), from looking_Qbo's direction and the
    camera's range estimate.  When it is not in view, turn a quarter and look again;
    after a whole turn without it (hidden behind something), step toward the way it
    first faced, round what is there as search_Qbo does, and start again, `rounds` times."""
    for attempt in range(4 * rounds):
        sighting = executor.looking_qbo()
        if sighting.found:
            odo = executor.body.odometry()
            distance = min(max(sighting.range_m, MIN_RANGE_M), MAX_RANGE_M)
            direction = math.radians(sighting.direction_deg)
            return (odo.x_m + distance * math.cos(direction),
                    odo.y_m + distance * math.sin(direction))
        heading = executor.body.odometry().heading_deg
        if attempt % 4 == 3:
            executor.perform("explore_step",
                             lambda robot, h=heading: search_qbo(robot, normalize_degrees(h + 90)))
        else:
            executor.perform("turn_quarter",
                             lambda robot, h=heading: _turned(robot, normalize_degrees(h + 90)))
    return None


def _turned(robot: Robot, heading_deg: float) -> Outcome:
    started = robot.time_s()
    done = turn_to(robot, heading_deg)
    return Outcome("turn", ActionEnd.HEADING if done else ActionEnd.BOUND, 0.0,
                   robot.time_s() - started)


def distance_to_segment(point, a, b) -> float:
    """Metres from a point to the segment a-b."""
    (px, py), (ax, ay), (bx, by) = point, a, b
    length2 = (bx - ax) ** 2 + (by - ay) ** 2
    t = 0.0 if length2 == 0 else max(0.0, min(1.0, ((px - ax) * (bx - ax)
                                                     + (py - ay) * (by - ay)) / length2))
    return math.dist(point, (ax + t * (bx - ax), ay + t * (by - ay)))


def bearing_to_deg(start: tuple[float, float], goal: tuple[float, float]) -> float:
    return math.degrees(math.atan2(goal[1] - start[1], goal[0] - start[0]))
