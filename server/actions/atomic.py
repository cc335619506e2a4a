"""The atomic actions of the paper's Sec. 4.1, on the Robot interface only.

Each runs while reading its sensors every control tick, ends on its own condition, and
has a hard bound in robot time, so that it always ends (the paper's guarantee, made
true).  Each returns an Outcome that says how it ended, for the trace.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from server.actions.executor import ActionEnd, Outcome, Sighting
from sim.geometry import normalize_degrees
from sim.robot import HEAD_PAN_LIMIT_DEG, Robot

FORWARD_STEP_M = 0.3  # the Fig. 4 log moves about 0.3 m per forward_Qbo
FORWARD_SPEED_MPS = 0.2  # qbo_webi teleoperation uses 0.2-0.3 m/s
OBSTACLE_THRESHOLD_M = 0.3  # sonar range below which an obstacle is "found"
FREE_CLEARANCE_M = 0.5  # search_Qbo: a direction is free when the sonars see nothing nearer
TURN_RATE_RADPS = 0.6  # in-place turns (faster ones scrub: see sim/disturbances.py)
HEADING_TOLERANCE_DEG = 2.0
SEARCH_TURN_RATE_RADPS = 0.5
TURN_CLEARANCE_M = 0.4  # search_Qbo backs off to this sonar range before turning round
BACK_OFF_MAX_M = 0.15
BACK_OFF_SPEED_MPS = 0.1
SIDE_LOYALTY_DEG = 60.0  # search_Qbo keeps going round on its last side unless the
# other side's free direction is this much nearer the wanted one
SEARCH_MARGIN_DEG = 20.0  # a chosen direction must be free this far to either side too:
# the sonar cones are narrower than the path the body sweeps near an obstacle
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


def obstacle_found(robot: Robot) -> bool:
    return nearest_obstacle_m(robot) < OBSTACLE_THRESHOLD_M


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
               speed_mps: float = FORWARD_SPEED_MPS, watch: bool = True) \
        -> tuple[ActionEnd, float]:
    """Drive straight (backwards at a negative speed) until `distance_m` (odometry), an
    obstacle (when watching the front sonars), or the bound."""
    start = robot.odometry()
    deadline = robot.time_s() + MOVE_BOUND_S
    ended_by = ActionEnd.BOUND
    while robot.time_s() < deadline:
        if watch and obstacle_found(robot):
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


def forward_qbo(robot: Robot, direction_deg: float) -> Outcome:
    """Face the direction, then move ahead a fixed distance until an obstacle is found."""
    started = robot.time_s()
    turned = turn_to(robot, direction_deg)
    ended_by, moved = move_ahead(robot)
    return Outcome("forward_Qbo", ended_by if turned else ActionEnd.BOUND, moved,
                   robot.time_s() - started, {"turned": turned})


def back_off(robot: Robot) -> float:
    """With an echo nearer than TURN_CLEARANCE_M, reverse a little (the way the robot
    came, so known free) to have room to turn in place: the body's front swings
    0.16 m round the axle, and a turn that scrapes an obstacle slips, which corrupts
    the odometry heading.  Returns the distance reversed (odometry)."""
    nearest = nearest_obstacle_m(robot)
    if nearest >= TURN_CLEARANCE_M:
        return 0.0
    _, moved = move_ahead(robot, min(BACK_OFF_MAX_M, TURN_CLEARANCE_M - nearest),
                          speed_mps=-BACK_OFF_SPEED_MPS, watch=False)
    return moved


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
                     deadline_s: float) -> bool:
    """Turn a full circle at SEARCH_TURN_RATE_RADPS (or until the deadline), calling
    `each_tick(heading)` after every tick.  True when the whole circle was turned."""
    return turn_in_place(robot, SEARCH_TURN_RATE_RADPS, 360.0, deadline_s,
                         each_tick=each_tick) >= 360.0


def scan_free_directions(robot: Robot) -> list[tuple[float, float]]:
    """Turn a full circle reading the sonars: (odometry heading, nearest echo) samples."""
    samples: list[tuple[float, float]] = []
    turn_full_circle(robot, lambda heading: samples.append((heading, nearest_obstacle_m(robot))),
                     robot.time_s() + SEARCH_SCAN_BOUND_S)
    return samples


def choose_free_direction(samples: list[tuple[float, float]], wanted_deg: float,
                          keep_side: int = 0) -> float | None:
    """The free heading closest to the wanted one, with SEARCH_MARGIN_DEG free beside it.

    `keep_side` (+1 left of the wanted direction, -1 right, 0 either) is the side the
    last search went round: it is kept unless the other side is SIDE_LOYALTY_DEG nearer,
    so that a wide obstacle is passed on one side instead of stepping back and forth.
    """
    if not samples:
        return None
    headings = np.array([h for h, _ in samples])
    free = np.array([r >= FREE_CLEARANCE_M for _, r in samples])
    best: dict[int, tuple[float, float]] = {}  # side -> (error, heading)
    for heading in headings[free]:
        near = np.abs([heading_error_deg(h, heading) for h in headings]) <= SEARCH_MARGIN_DEG
        if not free[near].all():
            continue
        signed = heading_error_deg(heading, wanted_deg)
        side = 1 if signed >= 0 else -1
        if abs(signed) < best.get(side, (math.inf, 0.0))[0]:
            best[side] = (abs(signed), float(heading))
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


def search_qbo(robot: Robot, direction_deg: float, keep_side: int = 0) -> Outcome:
    """Turn around looking for directions free of obstacles; face the one closest to the
    wanted direction (on `keep_side` if it is nearly as close) and move ahead in it.
    With no free direction: stay, report it.  detail["side"] is the side it took."""
    started = robot.time_s()
    backed = back_off(robot)
    samples = scan_free_directions(robot)
    chosen = choose_free_direction(samples, direction_deg, keep_side)
    if chosen is None:
        if backed > 0:  # return to where it was: boxed in, it stays put
            move_ahead(robot, backed, speed_mps=BACK_OFF_SPEED_MPS, watch=False)
        return Outcome("search_Qbo", ActionEnd.BOXED_IN, 0.0, robot.time_s() - started,
                       {"samples": len(samples), "backed_m": round(backed, 3)})
    turned = turn_to(robot, chosen)
    ended_by, moved = move_ahead(robot)
    return Outcome("search_Qbo", ended_by if turned else ActionEnd.BOUND, moved,
                   robot.time_s() - started, {"chosen_deg": chosen, "samples": len(samples),
                                              "side": side_of(chosen, direction_deg),
                                              "backed_m": round(backed, 3)})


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
        "looking_Qbo", ended_by, 0.0, robot.time_s() - started, {"images": images})
