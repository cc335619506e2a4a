"""When a real robot would say a goal is reached: its sensors only, no ground truth.

The simulator scores a goal by the truth (the robot's centre within the reach distance
of the target's); a real Q.bo has no truth, so actions/goal_executor.py asks this rule
too (and records, in the summary's `sensed_reached`, when it said so and how far the
robot truly was then).  README, "On a real Q.bo".
"""

from __future__ import annotations

import math

from server.actions.executor import Sighting
from sim.geometry import normalize_degrees
from sim.looks import HOME
from sim.robot import SONAR_HALF_CONE_DEG, SONAR_MOUNTS

# How far a sonar's echo may be from where the camera put the target, for the echo to be
# taken as the target's (m): the eye's range estimates near the target are off by up to
# some 0.2 m (experiment 1's last looks over ROS, seed 1: 0.52-0.56 m at 0.68-0.71 m).
SENSED_RANGE_AGREEMENT_M = 0.25


def sensed_reached(goal: str, sighting: Sighting | None, sighted_at: tuple[float, float],
                   odometry: tuple[float, float, float], sonar: tuple[float, float],
                   reach_m: float) -> bool:
    """Home is reached when the odometry (x m, y m, heading deg) is within `reach_m` of
    the start; a target, when a front sonar's echo (`sonar`, the last sensor block's
    readings, m) is within `reach_m` from the axle, the last look (`sighting`, made at
    `sighted_at`) having seen the target in that sonar's cone (the robot has since only
    driven toward it, with forward_Qbo) at the range the camera estimated, less the way
    driven since: the echo is the target's, not an obstacle's before it.  The camera's
    range alone is not enough: near the target it is off by up to some 0.2 m."""
    x_m, y_m, heading_deg = odometry
    if goal == HOME:
        return math.hypot(x_m, y_m) <= reach_m
    if sighting is None or not sighting.found or sighting.range_m is None:
        return False
    bearing = normalize_degrees(sighting.direction_deg - heading_deg)
    expected = sighting.range_m - math.dist((x_m, y_m), sighted_at)
    # the robot stands still while it looks: the last block's reading is the one
    echo = min(sonar) + SONAR_MOUNTS[0][0]  # from the axle
    return abs(bearing) <= SONAR_HALF_CONE_DEG and echo <= reach_m \
        and abs(echo - expected) <= SENSED_RANGE_AGREEMENT_M
