"""Where the body fits: the atomic actions' questions to the echoes the sonars saw.

Given echo points in the odometry frame (the echo memory's, and the sonars' arcs of the
moment: server/actions/echoes.py) and an odometry pose, these say which corridors are
free for a step, whether a move must stop before the body meets an echo, and how far to
reverse before a turn in place sweeps none.  The body is its outline (sim/robot.py: the
shell, the tyres) plus the margins below; distances in metres, angles in degrees.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from server.actions.echoes import Reading, corridor_hits, in_robot_frame, turn_sweeps
from sim.robot import BODY_FRONT_M, BODY_HALF_WIDTH_M, BODY_REAR_M, TURN_RADIUS_M, Odometry

SIDE_MARGIN_M = 0.04  # search_Qbo's corridor is the body's width plus this on each side
AHEAD_MARGIN_M = 0.10  # ... and runs this far beyond the step's end
STOP_LOOKAHEAD_M = 0.05  # a move stops when an echo comes this near the nose,
STOP_SIDE_MARGIN_M = 0.015  # or this near its sides: less than SIDE_MARGIN_M, so that a
# corridor just chosen stays open when the turn into it ends a degree or two off
TURN_MARGIN_M = 0.03  # turning in place wants no echo within the swept outline plus this
CORRIDOR_STEP_DEG = 2.0  # search_Qbo tries a corridor every this many degrees
SEEN_WITHIN_DEG = 20.0  # ... only in directions a sonar axis of the scan pointed near
ROOM_DEG = 10.0  # and prefers one whose neighbours this far to either side are free too:
# a corridor that only just clears an obstacle leaves it in the way of the next step
BACK_OFF_MAX_M = 0.15  # the longest reverse before a turn
BACK_OFF_STEP_M = 0.025  # forward_Qbo tries reversing this much more each time


def about_to_meet(points: np.ndarray, odo: Odometry) -> bool:
    """An echo inside the body's path just ahead, or beside its sides: stop the move."""
    return bool(corridor_hits(points, odo.x_m, odo.y_m, odo.heading_deg, behind_m=0.0,
                              ahead_m=BODY_FRONT_M + STOP_LOOKAHEAD_M,
                              half_width_m=BODY_HALF_WIDTH_M + STOP_SIDE_MARGIN_M).any())


def free_corridors(points: np.ndarray, readings: Sequence[Reading], x_m: float, y_m: float,
                   step_m: float) -> list[float]:
    """The headings (every CORRIDOR_STEP_DEG) in which the body could move `step_m` from
    (x, y) with no echo in its swept corridor (its width plus SIDE_MARGIN_M a side, to
    AHEAD_MARGIN_M beyond the step), among those the scan's sonars looked along."""
    looked = np.array([r.heading_deg for r in readings])
    free = []
    for heading in np.arange(-180.0, 180.0, CORRIDOR_STEP_DEG):
        if len(looked) == 0 or np.min(np.abs((looked - heading + 180) % 360 - 180)) \
                > SEEN_WITHIN_DEG:
            continue
        hits = corridor_hits(points, x_m, y_m, float(heading), behind_m=0.0,
                             ahead_m=BODY_FRONT_M + step_m + AHEAD_MARGIN_M,
                             half_width_m=BODY_HALF_WIDTH_M + SIDE_MARGIN_M)
        if not hits.any():
            free.append(float(heading))
    return free


def roomy(free: list[float]) -> list[float]:
    """The free headings whose neighbours up to ROOM_DEG away on both sides are free."""
    steps = round(ROOM_DEG / CORRIDOR_STEP_DEG)
    count = round(360.0 / CORRIDOR_STEP_DEG)
    taken = {round(h / CORRIDOR_STEP_DEG) for h in free}
    return [h for h in free
            if all((round(h / CORRIDOR_STEP_DEG) + k + count // 2) % count - count // 2
                   in taken for k in range(-steps, steps + 1))]


def reverse_before_turning(points: np.ndarray, odo: Odometry, turn_deg: float) -> float:
    """How far to reverse before turning in place through `turn_deg` (positive: left)
    for the body's outline to sweep over none of `points`: the least of 0,
    BACK_OFF_STEP_M, 2 BACK_OFF_STEP_M, ... that does, as far as there is room behind;
    the most there is room for when none does.  (The long way round is no way out: any
    turn of more than some 70 degrees swings a tyre corner past what a shorter one would.)"""
    heading = math.radians(odo.heading_deg)
    room = room_behind(points, odo)
    reverse = 0.0
    while True:
        x, y = odo.x_m - reverse * math.cos(heading), odo.y_m - reverse * math.sin(heading)
        if not turn_sweeps(points, x, y, odo.heading_deg, turn_deg, TURN_MARGIN_M) \
                or reverse >= room:
            return reverse
        reverse = min(reverse + BACK_OFF_STEP_M, room)


def reverse_to_clear_disc(points: np.ndarray, odo: Odometry) -> float:
    """How far straight back the axle must go for none of `points` to lie within the
    disc a whole turn in place sweeps (TURN_RADIUS_M plus TURN_MARGIN_M), as far as
    there is room behind."""
    if len(points) == 0:
        return 0.0
    ahead, left = in_robot_frame(points, odo.x_m, odo.y_m, odo.heading_deg)
    radius = TURN_RADIUS_M + TURN_MARGIN_M
    inside = np.hypot(ahead, left) < radius
    if not inside.any():
        return 0.0
    # after reversing d a point sits at (ahead + d, left): out of the disc once
    # (ahead + d)^2 + left^2 >= radius^2
    needed = float(np.max(np.sqrt(radius ** 2 - left[inside] ** 2) - ahead[inside]))
    return min(needed, room_behind(points, odo))


def room_behind(points: np.ndarray, odo: Odometry) -> float:
    """How far the robot can reverse (at most BACK_OFF_MAX_M) before the tyres' backs
    come within SIDE_MARGIN_M of an echo behind."""
    if len(points) == 0:
        return BACK_OFF_MAX_M
    ahead, left = in_robot_frame(points, odo.x_m, odo.y_m, odo.heading_deg)
    behind = (ahead < -BODY_REAR_M) & (np.abs(left) <= BODY_HALF_WIDTH_M + SIDE_MARGIN_M)
    if not behind.any():
        return BACK_OFF_MAX_M
    nearest = -float(np.max(ahead[behind]))  # the echo behind with the largest `ahead`
    return min(BACK_OFF_MAX_M, max(0.0, nearest - BODY_REAR_M - SIDE_MARGIN_M))
