"""How hard a world is, measured from its layout alone (BARN's way: Perille et al. 2020).

The floor is rasterised at GRID_M; a cell is free when the disc the Q.bo sweeps turning in
place (sim/robot.py TURN_RADIUS_M) fits there without touching an obstacle or distractor
footprint.  The shortest 8-connected free path from the start to the reach circle of the
first goal gives `path_m`, `path_ratio` (over the straight line to that circle) and
`mean_clearance_m` (from the path's points to the nearest footprint).  `clearance_m` is the
bottleneck: the widest clearance any path keeps everywhere (the narrowest gap the best way
must pass, centre to footprint).  `visible` is 1 when the target stands inside the eye's
start view (CAMERA_HFOV_DEG, head straight) and no thing taller than the post's grey base
(where the stripes begin) stands across the line to it; `sudden` counts the obstacles
events will place (they are not on the map: nothing knows where they will fall);
`like_target` the distractors of the target's colour.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from sim.robot import CAMERA_HFOV_DEG, TURN_RADIUS_M
from sim.scenario import DIFFICULTY_KEYS, TARGET_RADIUS_M, Scenario
from sim.world import TARGET_POLE_TOP_M

GRID_M = 0.04  # cell side, m: a quarter of the narrowest gap the body could miss
MARGIN_M = 1.5  # floor around everything that a path may use, m
MEASURES = DIFFICULTY_KEYS[1:]  # (the first is the level)
NO_PATH = -1.0  # path_m, path_ratio and the clearances of a world with no free path


def measure(scenario: Scenario) -> dict[str, float]:
    """The measures of `scenario`'s first goal, each named in MEASURES (floats, m or 1)."""
    start = (scenario.robot.x, scenario.robot.y)
    goal = scenario.target
    things = [*scenario.obstacles, *scenario.distractors]
    path_m, straight_m, clearances, bottleneck = _shortest(scenario, start, goal, things)
    colour = scenario.goals[0]
    found = {"path_m": path_m, "path_ratio": path_m / straight_m if path_m > 0 else NO_PATH,
             "clearance_m": bottleneck,
             "mean_clearance_m": float(np.mean(clearances)) if clearances else NO_PATH,
             "visible": float(_visible(scenario, start, goal, things)),
             "sudden": float(len(scenario.events)),
             "like_target": float(sum(d.colour == colour for d in scenario.distractors))}
    return {name: round(value, 3) for name, value in found.items()}


def _grid(start, goal, things):
    points = [start, goal, *((t.x, t.y) for t in things)]
    low = np.min(points, axis=0) - MARGIN_M
    high = np.max(points, axis=0) + MARGIN_M
    shape = tuple(math.ceil(v) for v in (high - low) / GRID_M)
    xs = low[0] + (np.arange(shape[0]) + 0.5) * GRID_M
    ys = low[1] + (np.arange(shape[1]) + 0.5) * GRID_M
    return low, np.meshgrid(xs, ys, indexing="ij")


def _footprints(things, cx, cy) -> np.ndarray:
    """The points (cx, cy) under a footprint of `things` (boxes or distractors, rotated)."""
    solid = np.zeros(np.shape(cx), dtype=bool)
    for thing in things:
        yaw = math.radians(thing.yaw_deg)
        dx, dy = cx - thing.x, cy - thing.y
        local_x = math.cos(yaw) * dx + math.sin(yaw) * dy
        local_y = -math.sin(yaw) * dx + math.cos(yaw) * dy
        solid |= (np.abs(local_x) <= thing.size[0] / 2) & (np.abs(local_y) <= thing.size[1] / 2)
    return solid


def _shortest(scenario, start, goal, things) -> tuple[float, float, list[float], float]:
    low, (cx, cy) = _grid(start, goal, things)
    occupied = _footprints(things, cx, cy)
    to_goal = np.hypot(cx - goal[0], cy - goal[1])
    free = ndimage.distance_transform_edt(~(occupied | (to_goal <= TARGET_RADIUS_M))) \
        * GRID_M >= TURN_RADIUS_M
    # clearances are the things' alone: the post is what the robot goes to, not round
    clearance = ndimage.distance_transform_edt(~occupied) * GRID_M
    reach = scenario.limits.reach_distance_m
    in_reach = to_goal <= reach
    goal_cells = free & in_reach
    straight_m = max(math.dist(start, goal) - reach, GRID_M)
    begin = tuple(int(v) for v in (np.asarray(start) - low) // GRID_M)
    if not free[begin] or not goal_cells.any():
        return NO_PATH, straight_m, [], NO_PATH
    distances, predecessors = dijkstra(_graph(free), indices=np.ravel_multi_index(
        begin, free.shape), return_predecessors=True)
    ends = np.flatnonzero(goal_cells.ravel())
    end = ends[np.argmin(distances[ends])]
    if not np.isfinite(distances[end]):
        return NO_PATH, straight_m, [], NO_PATH
    cells = [end]
    while predecessors[cells[-1]] >= 0:  # scipy marks the start's with -9999
        cells.append(predecessors[cells[-1]])
    return float(distances[end]) * GRID_M, straight_m, \
        [float(clearance.ravel()[c]) for c in cells], _bottleneck(clearance, begin, in_reach)


def _bottleneck(clearance: np.ndarray, begin: tuple[int, int], goal: np.ndarray) -> float:
    """The largest c for which cells of clearance >= c join the start to the goal circle
    (bisection, to half a cell's side; the start's own clearance bounds it)."""
    low, high = TURN_RADIUS_M, float(clearance[begin])
    while high - low > GRID_M / 2:
        middle = (low + high) / 2
        parts, _ = ndimage.label(clearance >= middle)
        joined = parts[begin] and (parts[goal] == parts[begin]).any()
        low, high = (middle, high) if joined else (low, middle)
    return low


def _graph(free: np.ndarray) -> csr_matrix:
    """8-connected free cells, edge weights in cells (1 or sqrt 2)."""
    index = np.arange(free.size).reshape(free.shape)
    n, m = free.shape
    rows, cols, weights = [], [], []
    for dx, dy in ((1, 0), (0, 1), (1, 1), (1, -1)):
        here = (slice(0, n - dx), slice(max(0, -dy), m - max(0, dy)))
        there = (slice(dx, n), slice(max(0, dy), m + min(0, dy)))
        both = free[here] & free[there]
        a, b = index[here][both], index[there][both]
        rows += [a, b]
        cols += [b, a]
        weights += [np.full(a.size, math.hypot(dx, dy))] * 2
    return csr_matrix((np.concatenate(weights), (np.concatenate(rows), np.concatenate(cols))),
                      shape=(free.size, free.size))


def _visible(scenario: Scenario, start, goal, things) -> bool:
    """The target inside the eye's start view, nothing's footprint across the sight line."""
    bearing = math.degrees(math.atan2(goal[1] - start[1], goal[0] - start[0]))
    off = (bearing - scenario.robot.yaw_deg + 180.0) % 360.0 - 180.0
    if abs(off) > CAMERA_HFOV_DEG / 2:
        return False
    samples = np.linspace(0.0, 1.0, max(2, int(math.dist(start, goal) / 0.02)))
    xs = start[0] + samples * (goal[0] - start[0])
    ys = start[1] + samples * (goal[1] - start[1])
    tall = [t for t in things if t.size[2] > TARGET_POLE_TOP_M]
    return not _footprints(tall, xs, ys).any()
