"""Angles and frames: one definition of a heading's range, shared by the body and the
protocol, and of where the odometry frame lies in the world."""

from __future__ import annotations

import math


def normalize_degrees(angle_deg: float) -> float:
    """The same direction in (-180, 180], docs/reference/protocol.md's range for headings."""
    wrapped = math.fmod(angle_deg, 360.0)
    if wrapped <= -180.0:
        wrapped += 360.0
    elif wrapped > 180.0:
        wrapped -= 360.0
    return wrapped + 0.0  # turns -0.0 into 0.0


def world_from_odometry(start_x_m: float, start_y_m: float, start_yaw_deg: float,
                        x_m: float, y_m: float) -> tuple[float, float]:
    """The world position (m) of odometry's (x_m, y_m): the odometry frame begins at the
    start pose (docs/reference/protocol.md: 0.0 at a mission's start)."""
    yaw = math.radians(start_yaw_deg)
    return (start_x_m + math.cos(yaw) * x_m - math.sin(yaw) * y_m,
            start_y_m + math.sin(yaw) * x_m + math.cos(yaw) * y_m)
