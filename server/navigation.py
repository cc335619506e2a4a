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

from server.actions import (
    SEARCH_SCAN_BOUND_S,
    SEARCH_TURN_RATE_RADPS,
    TURN_RATE_RADPS,
    Outcome,
    back_off,
    heading_error_deg,
    search_qbo,
    turn_to,
)
from server.protocol import normalize_degrees
from sim.robot import SONAR_MOUNTS, Robot

DRIVE_SPEED_MPS = 0.2  # as forward_Qbo drives
RAMP_TICKS = 6  # after a move: the 1 m/s^2 ramp brings the wheels to rest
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


def _settle(robot: Robot) -> None:
    robot.set_base_velocity(0.0, 0.0)
    for _ in range(RAMP_TICKS):
        robot.tick()


def open_loop_turn(robot: Robot, angle_deg: float) -> Outcome:
    """Turn by an angle at TURN_RATE_RADPS for the time it takes; no sensing."""
    started = robot.time_s()
    ticks = _ticks_for(abs(math.radians(angle_deg)) / TURN_RATE_RADPS, robot)
    robot.set_base_velocity(0.0, math.copysign(TURN_RATE_RADPS, angle_deg))
    for _ in range(ticks):
        robot.tick()
    _settle(robot)
    return Outcome("turn", "time", 0.0, robot.time_s() - started, {"angle_deg": angle_deg})


def open_loop_drive(robot: Robot, distance_m: float) -> Outcome:
    """Drive straight at DRIVE_SPEED_MPS for the time the distance takes; no sensing."""
    started = robot.time_s()
    start = robot.odometry()
    robot.set_base_velocity(DRIVE_SPEED_MPS, 0.0)
    for _ in range(_ticks_for(distance_m / DRIVE_SPEED_MPS, robot)):
        robot.tick()
    _settle(robot)
    odo = robot.odometry()
    return Outcome("drive", "time", math.dist((odo.x_m, odo.y_m), (start.x_m, start.y_m)),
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
    deadline = started + SEARCH_SCAN_BOUND_S
    turned, last = 0.0, robot.odometry().heading_deg
    count = len(into)
    while turned < 360.0 and robot.time_s() < deadline:
        robot.set_base_velocity(0.0, SEARCH_TURN_RATE_RADPS)
        robot.tick()
        heading = robot.odometry().heading_deg
        turned += abs(heading_error_deg(heading, last))
        last = heading
        into.extend(sensor_echoes(robot))
    _settle(robot)
    return Outcome("sweep", "turned" if turned >= 360.0 else "bound", 0.0,
                   robot.time_s() - started, {"readings": len(into) - count})


def target_estimate(executor, rounds: int = 3) -> tuple[float, float] | None:
    """Where the target is (odometry frame), from looking_Qbo's direction and the
    camera's range estimate.  When it is not in view, turn a quarter and look again;
    after a whole turn without it (hidden behind something), step toward the way it
    first faced, round what is there as search_Qbo does, and start again, `rounds` times."""
    for attempt in range(4 * rounds):
        sighting = executor.look()
        if sighting.found:
            odo = executor.robot.odometry()
            distance = min(max(sighting.range_m, MIN_RANGE_M), MAX_RANGE_M)
            direction = math.radians(sighting.direction_deg)
            return (odo.x_m + distance * math.cos(direction),
                    odo.y_m + distance * math.sin(direction))
        heading = executor.robot.odometry().heading_deg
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
    return Outcome("turn", "heading" if done else "bound", 0.0, robot.time_s() - started)


def bearing_to_deg(start: tuple[float, float], goal: tuple[float, float]) -> float:
    return math.degrees(math.atan2(goal[1] - start[1], goal[0] - start[0]))
