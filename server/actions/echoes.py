"""The echo memory: where the sonars last saw something, as points in the odometry frame.

search_Qbo's full turn reads both sonars every control tick.  A reading says "something
at this range, somewhere in my 30-degree cone, and nothing nearer in it".  Each reading
gives an arc of candidate points at its range; a candidate is dropped when other readings
looked through it and saw farther (the classic sonar-map carving), which leaves the
points where the echoes came from, not the whole width of the cone.  The points stay in
the odometry frame, so they follow the robot as odometry does, and they are short-lived
(odometry drifts) and bounded in number.

The actions then ask geometric questions of the points: is this corridor free for the
body's outline (choosing search_Qbo's way), is the disc the body sweeps turning in place
clear (before any turn), is anything about to meet the body's front or sides (stopping a
move).  Only what the robot sensed is used: the sonars and odometry, never ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from sim.robot import (
    BODY_HALF_WIDTH_M,
    BODY_RADIUS_M,
    BODY_REAR_M,
    SHELL_AXIS_AHEAD_M,
    SONAR_HALF_CONE_DEG,
    SONAR_MAX_M,
    SONAR_MOUNTS,
    TURN_RADIUS_M,
)

ECHO_LIFETIME_S = 60.0  # robot seconds a point is kept: a few decisions, before drift tells
GRID_M = 0.01  # points are kept one per 1 cm cell (the sonars resolve about 1 cm)
MAX_ECHOES = 20000  # and the oldest go first beyond this many (a full turn boxed in by
# walls leaves some 2,000 cells; a scan's candidates, before the grid, up to 6,500)
ARC_STEP_DEG = 2.5  # candidate points across a reading's cone
CARVE_HALF_CONE_DEG = SONAR_HALF_CONE_DEG - 3.0  # looking through: inside the cone's edge
CARVE_MARGIN_M = 0.05  # a reading must see this much farther to count as looking through
CARVE_VOTES = 2  # readings that must look through a point to drop it: one dropout cannot
ECHO_MAX_M = SONAR_MAX_M - 0.05  # a reading at the sonar's maximum is no echo


@dataclass(frozen=True)
class Reading:
    """Both sonars read at one odometry pose (x, y in metres, heading in degrees)."""

    x_m: float
    y_m: float
    heading_deg: float
    ranges_m: tuple[float, float]  # front left, front right
    t_s: float


def _sonar_rays(readings: Sequence[Reading]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Each sonar of each reading: its position (N, 2), axis angle (N,) and range (N,)."""
    origins, axes, ranges = [], [], []
    for reading in readings:
        heading = math.radians(reading.heading_deg)
        cos_h, sin_h = math.cos(heading), math.sin(heading)
        for (forward, left, yaw_deg), range_m in zip(SONAR_MOUNTS, reading.ranges_m,
                                                    strict=True):
            origins.append((reading.x_m + forward * cos_h - left * sin_h,
                            reading.y_m + forward * sin_h + left * cos_h))
            axes.append(heading + math.radians(yaw_deg))
            ranges.append(range_m)
    return (np.array(origins, dtype=float).reshape(-1, 2), np.array(axes, dtype=float),
            np.array(ranges, dtype=float))


def _arc_points(origins: np.ndarray, axes: np.ndarray, ranges: np.ndarray) -> np.ndarray:
    """The candidate points of every echo: its range across its cone."""
    echo = ranges < ECHO_MAX_M
    offsets = np.radians(np.arange(-SONAR_HALF_CONE_DEG, SONAR_HALF_CONE_DEG + 1e-9,
                                   ARC_STEP_DEG))
    angles = axes[echo, None] + offsets[None, :]
    distance = ranges[echo, None]
    x = origins[echo, 0, None] + distance * np.cos(angles)
    y = origins[echo, 1, None] + distance * np.sin(angles)
    return np.stack([x.ravel(), y.ravel()], axis=1)


def arcs(readings: Sequence[Reading]) -> np.ndarray:
    """Where the echoes of these readings may have come from: each one's range across its
    cone, as points (N, 2), not carved (for readings that have no scan round them)."""
    return _arc_points(*_sonar_rays(readings))


def _looked_through(points: np.ndarray, origins: np.ndarray, axes: np.ndarray,
                    ranges: np.ndarray) -> np.ndarray:
    """How many readings saw past each point (it lay well inside their cone, nearer than
    their echo by CARVE_MARGIN_M).

    A scan's points against its readings are a million pairs, of which a cone holds a
    fourteenth: a cheap first cut by the cosine of the angle off the axis, widened by a
    microradian so that it keeps every pair the exact test (the angle itself) passes, and
    the exact test on those only; in blocks of points whose pairs stay in the cache.
    The counts are those of testing every pair exactly (tests/server/actions/test_echoes.py);
    3-4 times faster on a scan's calls (2-core EPYC, 2026-12-18)."""
    counts = np.zeros(len(points), dtype=int)
    if len(points) == 0 or len(origins) == 0:
        return counts
    cos_axes, sin_axes = np.cos(axes), np.sin(axes)
    reach = ranges - CARVE_MARGIN_M
    for start in range(0, len(points), _CARVE_BLOCK):
        block = points[start:start + _CARVE_BLOCK]
        dx = block[:, None, 0] - origins[None, :, 0]
        dy = block[:, None, 1] - origins[None, :, 1]
        distance = np.hypot(dx, dy)
        maybe = (distance < reach) & (dx * cos_axes + dy * sin_axes >= _CARVE_COS * distance)
        rows, cols = np.nonzero(maybe)
        off_axis = np.abs((np.arctan2(dy[rows, cols], dx[rows, cols]) - axes[cols] + np.pi)
                          % (2 * np.pi) - np.pi)
        inside = off_axis <= math.radians(CARVE_HALF_CONE_DEG)
        counts[start:start + _CARVE_BLOCK] = np.bincount(rows[inside], minlength=len(block))
    return counts


_CARVE_COS = math.cos(math.radians(CARVE_HALF_CONE_DEG) + 1e-6)
_CARVE_BLOCK = 64  # points a block: 64 x 500 readings' pairs, 256 kB an array


class EchoMemory:
    """Echo points in the odometry frame, each with the robot time it was seen."""

    def __init__(self) -> None:
        self._points = np.empty((0, 2))
        self._seen_s = np.empty(0)
        self._scanned_s: float | None = None  # robot time of the last scan remembered

    def remember_scan(self, readings: Sequence[Reading]) -> int:
        """Add what a scan saw, carving both its own candidates and the points already
        held with its readings (what was seen from here overrules an older picture).
        Returns how many points the scan added."""
        if not readings:
            return 0
        origins, axes, ranges = _sonar_rays(readings)
        kept_old = _looked_through(self._points, origins, axes, ranges) < CARVE_VOTES
        candidates = _arc_points(origins, axes, ranges)
        new = candidates[_looked_through(candidates, origins, axes, ranges) < CARVE_VOTES]
        now = max(reading.t_s for reading in readings)
        self._scanned_s = now
        points = np.concatenate([self._points[kept_old], new])
        seen = np.concatenate([self._seen_s[kept_old], np.full(len(new), now)])
        # one point per grid cell, the latest seen; then the newest MAX_ECHOES
        cells = np.round(points / GRID_M).astype(np.int64)
        _, last = np.unique(cells[::-1], axis=0, return_index=True)
        keep = np.sort(len(points) - 1 - last)[-MAX_ECHOES:]
        self._points, self._seen_s = points[keep], seen[keep]
        return len(new)

    def points(self, now_s: float) -> np.ndarray:
        """The points still fresh at robot time `now_s`, (N, 2)."""
        fresh = self._seen_s >= now_s - ECHO_LIFETIME_S
        self._points, self._seen_s = self._points[fresh], self._seen_s[fresh]
        return self._points

    def knows_surroundings(self, now_s: float) -> bool:
        """A scan is still fresh: where it saw no echo, there was none to see (within the
        sonars' reach), so the points are the whole picture, not only part of it."""
        return self._scanned_s is not None and now_s - self._scanned_s <= ECHO_LIFETIME_S

    def __len__(self) -> int:
        return len(self._points)


# ------------------------------------------------------------------ the body's questions

def in_robot_frame(points: np.ndarray, x_m: float, y_m: float,
                   heading_deg: float) -> tuple[np.ndarray, np.ndarray]:
    """(ahead, left) of each point, from a pose."""
    heading = math.radians(heading_deg)
    dx, dy = points[:, 0] - x_m, points[:, 1] - y_m
    return (dx * math.cos(heading) + dy * math.sin(heading),
            -dx * math.sin(heading) + dy * math.cos(heading))


def corridor_hits(points: np.ndarray, x_m: float, y_m: float, heading_deg: float, *,
                  behind_m: float, ahead_m: float, half_width_m: float) -> np.ndarray:
    """Which points lie in the rectangle from `behind_m` behind the pose to `ahead_m`
    ahead of it, `half_width_m` to each side."""
    ahead, left = in_robot_frame(points, x_m, y_m, heading_deg)
    return (ahead >= -behind_m) & (ahead <= ahead_m) & (np.abs(left) <= half_width_m)


def in_outline(ahead: np.ndarray, left: np.ndarray, margin_m: float) -> np.ndarray:
    """Which (ahead, left) points lie within the body's outline grown by `margin_m`:
    the tyres' box beside the axle, or the shell's circle (sim/robot.py's figures)."""
    in_tyres = (np.abs(ahead) <= BODY_REAR_M + margin_m) \
        & (np.abs(left) <= BODY_HALF_WIDTH_M + margin_m)
    in_shell = np.hypot(ahead - SHELL_AXIS_AHEAD_M, left) <= BODY_RADIUS_M + margin_m
    return in_tyres | in_shell


def turn_sweeps(points: np.ndarray, x_m: float, y_m: float, from_deg: float, turn_deg: float,
                margin_m: float, step_deg: float = 2.0) -> bool:
    """Whether turning in place at (x, y) from `from_deg` through `turn_deg` degrees
    (positive: left) would bring the body's outline (grown by `margin_m`) over a point."""
    if len(points) == 0:
        return False
    near = np.hypot(points[:, 0] - x_m, points[:, 1] - y_m) <= TURN_RADIUS_M + margin_m
    if not near.any():
        return False
    steps = max(1, math.ceil(abs(turn_deg) / step_deg))
    for k in range(steps + 1):
        ahead, left = in_robot_frame(points[near], x_m, y_m, from_deg + turn_deg * k / steps)
        if in_outline(ahead, left, margin_m).any():
            return True
    return False
