"""The atomic actions of the paper's Sec. 4.1, on the Robot interface only.

Each runs while reading its sensors every control tick, ends on its own condition, and
has a hard bound in robot time, so that it always ends (the paper's guarantee, made
true).  Each returns an Outcome that says how it ended, for the trace.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from server.actions.clearance import (
    BACK_OFF_MAX_M,
    about_to_meet,
    free_corridors,
    reverse_before_turning,
    reverse_to_clear_disc,
    roomy,
)
from server.actions.echoes import EchoMemory, Reading, arcs
from server.actions.executor import ActionEnd, OperatorName, Outcome, Sighting
from sim.geometry import normalize_degrees
from sim.robot import HEAD_PAN_LIMIT_DEG, Robot

FORWARD_STEP_M = 0.3  # the Fig. 4 log moves about 0.3 m per forward_Qbo
FORWARD_SPEED_MPS = 0.2  # qbo_webi teleoperation uses 0.2-0.3 m/s
OBSTACLE_THRESHOLD_M = 0.3  # sonar range below which an obstacle is "found"
TURN_RATE_RADPS = 0.6  # in-place turns (faster ones scrub: see sim/disturbances.py)
HEADING_TOLERANCE_DEG = 2.0
SEARCH_TURN_RATE_RADPS = 0.5
TURN_CLEARANCE_M = 0.4  # with no fresh scan, search_Qbo backs off to this sonar range
BACK_OFF_SPEED_MPS = 0.1
SIDE_LOYALTY_DEG = 60.0  # search_Qbo keeps going round on its last side unless the
# other side's free direction is this much nearer the wanted one
LOOK_PANS_DEG = (0.0, 22.0, 44.0, HEAD_PAN_LIMIT_DEG, -22.0, -44.0, -HEAD_PAN_LIMIT_DEG)
PAN_TOLERANCE_DEG = 1.0
# Hard bounds, robot seconds: each well above what the action needs when all is well.
TURN_BOUND_S = 15.0
MOVE_BOUND_S = 2 * FORWARD_STEP_M / FORWARD_SPEED_MPS + 2.0
SEARCH_SCAN_BOUND_S = 2 * 2 * math.pi / SEARCH_TURN_RATE_RADPS
LOOK_BOUND_S = 12.0
SETTLE_TICKS = 6  # after a stop, let the 1 m/s^2 ramp bring the wheels to rest


def heading_error_deg(target_deg: float, heading_deg: float) -> float:
    return normalize_degrees(target_deg - heading_deg)


def nearest_obstacle_m(robot: Robot) -> float:
    return min(robot.sonar_ranges())


def stop(robot: Robot) -> None:
    """Command zero and let the wheels come to rest."""
    robot.set_base_velocity(0.0, 0.0)
    for _ in range(SETTLE_TICKS):
        robot.tick()


def turn_to(robot: Robot, direction_deg: float) -> bool:
    """Turn in place to face a heading (odometry); False if the bound was hit first."""
    deadline = robot.time_s() + TURN_BOUND_S
    while robot.time_s() < deadline:
        error = heading_error_deg(direction_deg, robot.odometry().heading_deg)
        if abs(error) <= HEADING_TOLERANCE_DEG:
            stop(robot)
            return True
        rate = min(TURN_RATE_RADPS, max(0.15, 1.5 * abs(math.radians(error))))
        robot.set_base_velocity(0.0, math.copysign(rate, error))
        robot.tick()
    stop(robot)
    return False


def move_ahead(robot: Robot, distance_m: float = FORWARD_STEP_M, *,
               speed_mps: float = FORWARD_SPEED_MPS, watch: str | None = "sonars",
               memory: EchoMemory | None = None) -> tuple[ActionEnd, float]:
    """Drive straight (backwards at a negative speed) until `distance_m` (odometry), an
    obstacle, or the bound.  What counts as an obstacle, by `watch`:

    - "sonars": the paper's, a front sonar nearer than OBSTACLE_THRESHOLD_M;
    - "body": an echo about to meet the body's nose or sides, what the sonars read now
      (across their cones) or the memory holds: for a move along a corridor a scan has
      found free, which an echo off to the side must not cut short;
    - None: nothing (backing off the way the robot came).

    With "sonars" and a memory, a remembered echo about to meet the body stops it too:
    what the sonars cannot see (beside the path, or nearer than their cones reach), the
    last scan did."""
    start = robot.odometry()
    deadline = robot.time_s() + MOVE_BOUND_S
    ended_by = ActionEnd.BOUND
    while robot.time_s() < deadline:
        if watch is not None and _obstacle_ahead(robot, watch, memory):
            ended_by = ActionEnd.OBSTACLE
            break
        odo = robot.odometry()
        if math.dist((odo.x_m, odo.y_m), (start.x_m, start.y_m)) >= distance_m:
            ended_by = ActionEnd.DISTANCE
            break
        robot.set_base_velocity(speed_mps, 0.0)
        robot.tick()
    stop(robot)
    odo = robot.odometry()
    return ended_by, math.dist((odo.x_m, odo.y_m), (start.x_m, start.y_m))


def _obstacle_ahead(robot: Robot, watch: str, memory: EchoMemory | None) -> bool:
    ranges = robot.sonar_ranges()  # one reading a tick, whatever is watched
    if watch == "sonars":
        if min(ranges) < OBSTACLE_THRESHOLD_M:
            return True
        points = np.empty((0, 2)) if memory is None else memory.points(robot.time_s())
    else:
        points = echoes_now(robot, memory, ranges)
    return about_to_meet(points, robot.odometry())


def forward_qbo(robot: Robot, direction_deg: float,
                memory: EchoMemory | None = None) -> Outcome:
    """Face the direction, then move ahead a fixed distance until an obstacle is found.
    With a memory of echoes, first reverse as far as the turn needs for the body to
    sweep none of them, and stop the move before the body, not only the sonars, would
    meet one."""
    started = robot.time_s()
    backed = 0.0
    if memory is not None:
        odo = robot.odometry()
        reverse = reverse_before_turning(echoes_now(robot, memory), odo,
                                         heading_error_deg(direction_deg, odo.heading_deg))
        if reverse > 0:
            _, backed = move_ahead(robot, reverse, speed_mps=-BACK_OFF_SPEED_MPS, watch=None)
    turned = turn_to(robot, direction_deg)
    ended_by, moved = move_ahead(robot, memory=memory)
    return Outcome(OperatorName.FORWARD, ended_by if turned else ActionEnd.BOUND, moved,
                   robot.time_s() - started, {"turned": turned, "backed_m": round(backed, 3)})


def back_off(robot: Robot, memory: EchoMemory | None = None) -> float:
    """Before turning a full circle: reverse a little (the way the robot came, so known
    free) to have room to turn in place, since a turn that scrapes an obstacle slips,
    which corrupts the odometry heading.  With a fresh scan in `memory`, as far as it
    takes for no echo (remembered, or on the sonars now) to lie in the disc the body
    sweeps about the axle, and never into one behind; without one, the sides are
    unknown: until the front sonars read TURN_CLEARANCE_M.  At most BACK_OFF_MAX_M.
    Returns the distance reversed (odometry)."""
    if memory is not None and memory.knows_surroundings(robot.time_s()):
        needed = reverse_to_clear_disc(echoes_now(robot, memory), robot.odometry())
    else:
        needed = max(0.0, TURN_CLEARANCE_M - nearest_obstacle_m(robot))
    if needed <= 0.0:
        return 0.0
    _, moved = move_ahead(robot, min(BACK_OFF_MAX_M, needed), speed_mps=-BACK_OFF_SPEED_MPS,
                          watch=None)
    return moved


def echoes_now(robot: Robot, memory: EchoMemory | None,
               ranges: tuple[float, float] | None = None) -> np.ndarray:
    """The remembered echoes and those on the sonars now (across their cones; `ranges`
    when they were just read)."""
    odo = robot.odometry()
    ranges = robot.sonar_ranges() if ranges is None else ranges
    now = arcs([Reading(odo.x_m, odo.y_m, odo.heading_deg, ranges, robot.time_s())])
    return now if memory is None else np.concatenate([memory.points(robot.time_s()), now])


def turn_in_place(robot: Robot, rate_radps: float, max_deg: float, deadline_s: float, *,
                  keep_turning: Callable[[], bool] = lambda: True,
                  each_tick: Callable[[float], None] = lambda heading: None) -> float:
    """Turn in place at `rate_radps` (positive: left) while `keep_turning()` holds, until
    `max_deg` turned by odometry or the deadline (robot time), calling
    `each_tick(heading)` after every tick; then stop.  Returns the degrees turned."""
    turned, last = 0.0, robot.odometry().heading_deg
    while turned < max_deg and keep_turning() and robot.time_s() < deadline_s:
        robot.set_base_velocity(0.0, rate_radps)
        robot.tick()
        heading = robot.odometry().heading_deg
        turned += abs(heading_error_deg(heading, last))
        last = heading
        each_tick(heading)
    stop(robot)
    return turned


def turn_full_circle(robot: Robot, each_tick: Callable[[float], None],
                     deadline_s: float, sign: int = 1) -> bool:
    """Turn a full circle at SEARCH_TURN_RATE_RADPS, left (`sign` +1) or right (-1), or
    until the deadline, calling `each_tick(heading)` after every tick.  True when the
    whole circle was turned."""
    return turn_in_place(robot, sign * SEARCH_TURN_RATE_RADPS, 360.0, deadline_s,
                         each_tick=each_tick) >= 360.0


def scan(robot: Robot, sign: int = 1) -> list[Reading]:
    """Turn a full circle (left for `sign` +1, right for -1) reading both sonars every
    tick, at the odometry pose."""
    readings: list[Reading] = []

    def read(_heading: float) -> None:
        odo = robot.odometry()
        readings.append(Reading(odo.x_m, odo.y_m, odo.heading_deg, robot.sonar_ranges(),
                                robot.time_s()))

    turn_full_circle(robot, read, robot.time_s() + SEARCH_SCAN_BOUND_S, sign)
    return readings


def choose_heading(free: list[float], wanted_deg: float, keep_side: int = 0) -> float | None:
    """The free heading closest to the wanted one.

    `keep_side` (+1 left of the wanted direction, -1 right, 0 either) is the side the
    last search went round: it is kept unless the other side is SIDE_LOYALTY_DEG nearer,
    so that a wide obstacle is passed on one side instead of stepping back and forth.
    """
    best: dict[int, tuple[float, float]] = {}  # side -> (error, heading)
    for heading in free:
        signed = heading_error_deg(heading, wanted_deg)
        side = 1 if signed >= 0 else -1
        if abs(signed) < best.get(side, (math.inf, 0.0))[0]:
            best[side] = (abs(signed), heading)
    if not best:
        return None
    nearest = min(best.values())
    kept = best.get(keep_side)
    if kept is not None and kept[0] - nearest[0] <= SIDE_LOYALTY_DEG:
        return kept[1]
    return nearest[1]


def side_of(heading_deg: float, wanted_deg: float) -> int:
    """+1 when the heading is left of (counter-clockwise from) the wanted one, else -1."""
    return 1 if heading_error_deg(heading_deg, wanted_deg) >= 0 else -1


def search_qbo(robot: Robot, direction_deg: float, keep_side: int = 0,
               memory: EchoMemory | None = None, scan_sign: int = 1) -> Outcome:
    """Turn around reading the sonars, picture where the echoes came from (the echo
    memory, kept by the caller across actions, or this scan's alone), face the free
    corridor closest to the wanted direction (on `keep_side` if it is nearly as close)
    and move ahead in it.  With no free corridor: stay, report it.  Before turning round,
    back off where the turn would sweep into what the sonars or the memory hold.
    The scan turns left for `scan_sign` +1, right for -1: a caller that alternates them
    cancels what a wheel-radius error or slip adds to the odometry heading in a turn
    (turning always one way, it grows by some 3 degrees a scan).
    detail["side"] is the side it took."""
    started = robot.time_s()
    memory = EchoMemory() if memory is None else memory
    backed = back_off(robot, memory)
    readings = scan(robot, scan_sign)
    added = memory.remember_scan(readings)
    odo = robot.odometry()
    free = free_corridors(memory.points(robot.time_s()), readings, odo.x_m, odo.y_m,
                          FORWARD_STEP_M)
    chosen = choose_heading(roomy(free) or free, direction_deg, keep_side)
    detail = {"samples": len(readings), "echoes": added, "free_corridors": len(free),
              "backed_m": round(backed, 3)}
    if chosen is None:
        if backed > 0:  # return to where it was: boxed in, it stays put
            move_ahead(robot, backed, speed_mps=BACK_OFF_SPEED_MPS, watch=None)
        return Outcome(OperatorName.SEARCH, ActionEnd.BOXED_IN, 0.0, robot.time_s() - started,
                       detail)
    turned = turn_to(robot, chosen)
    ended_by, moved = move_ahead(robot, watch="body", memory=memory)
    return Outcome(OperatorName.SEARCH, ended_by if turned else ActionEnd.BOUND, moved,
                   robot.time_s() - started, {**detail, "chosen_deg": chosen,
                                              "side": side_of(chosen, direction_deg)})


def looking_qbo(robot: Robot, recognise: Callable) -> tuple[Sighting, Outcome]:
    """Pan the head across its range, showing each camera image to the recogniser; end as
    soon as it sees the target (absolute direction = heading + pan + bearing in the
    image) or when the sweep is done.  The head returns to centre either way."""
    started = robot.time_s()
    deadline = started + LOOK_BOUND_S
    found, direction, images, distance = False, 0.0, 0, None
    for pan in LOOK_PANS_DEG:
        robot.set_head(pan, 0.0)
        while abs(robot.head_position()[0] - pan) > PAN_TOLERANCE_DEG \
                and robot.time_s() < deadline:
            robot.tick()
        if robot.time_s() >= deadline:
            break
        detection = recognise(robot.camera_image())
        images += 1
        if detection.present:
            measured_pan = robot.head_position()[0]
            direction = normalize_degrees(robot.odometry().heading_deg + measured_pan
                                          + detection.bearing_deg)
            found, distance = True, detection.range_m
            break
    robot.set_head(0.0, 0.0)
    while abs(robot.head_position()[0]) > PAN_TOLERANCE_DEG and robot.time_s() < deadline + 3:
        robot.tick()
    ended_by = ActionEnd.LOOKED if robot.time_s() < deadline else ActionEnd.BOUND
    return Sighting(found, direction, distance), Outcome(
        OperatorName.LOOKING, ended_by, 0.0, robot.time_s() - started, {"images": images})
