"""The pure pieces of reading a robot over ROS, testable without ROS.

A real /odom starts wherever its driver was started, so a mission's odometry is /odom
re-based on where the robot stood when the mission began (`rebased`).  The real driver
publishes a sonar reading only when it hears an echo (srf10_controller.cpp), so a reading
older than a few sonar periods means no echo (`sonar_range`).  `latency_summary` is how
the record states the command-to-odometry latencies.
"""

from __future__ import annotations

import math

from sim.geometry import normalize_degrees
from sim.robot import SONAR_MAX_M, Odometry

Pose = tuple[float, float, float]  # x m, y m, yaw rad


def rebased(pose: Pose, origin: Pose) -> Odometry:
    """`pose` in the frame of `origin`: where the robot is from where it started."""
    x, y, yaw = pose
    x0, y0, yaw0 = origin
    dx, dy = x - x0, y - y0
    c, s = math.cos(-yaw0), math.sin(-yaw0)
    return Odometry(c * dx - s * dy, s * dx + c * dy,
                    normalize_degrees(math.degrees(yaw - yaw0)))


def sonar_range(last: tuple[float, float] | None, now_s: float, no_echo_after_s: float) -> float:
    """A sonar's range (m) from its last echo (range m, ROS time s) or None: SONAR_MAX_M,
    no echo, when it has said nothing for longer than `no_echo_after_s`."""
    if last is None or now_s - last[1] > no_echo_after_s:
        return SONAR_MAX_M
    return last[0]


def latency_summary(latencies_s: list[float]) -> dict:
    """How many, the median, the 95th percentile and the largest, in seconds (4 digits)."""
    ordered = sorted(latencies_s)

    def quantile(q: float) -> float | None:
        return round(ordered[min(len(ordered) - 1, int(q * len(ordered)))], 4) \
            if ordered else None

    return {"n": len(ordered), "p50": quantile(0.5), "p95": quantile(0.95),
            "max": round(ordered[-1], 4) if ordered else None}
