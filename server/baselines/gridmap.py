"""An occupancy grid built from sonar rays, and A* on it: the planner baseline's model.

The grid lives in the odometry frame (where the robot believes it is), like the world
model of any planner without external localisation.  A sonar echo votes "occupied" for
the cells on an arc at its range; the cells its beam crossed vote "free".  Cells never
seen count as free (the usual optimistic assumption).  Planning inflates the obstacles
by the robot's radius plus a margin and searches the 8-connected grid.
"""

from __future__ import annotations

import heapq
import math

import numpy as np

from sim.robot import BODY_RADIUS_M, SONAR_MAX_M

CELL_M = 0.05
ECHO_ARC_DEG = 7.5  # half-width of the arc an echo marks: the middle of the SRF10 cone
INFLATION_M = BODY_RADIUS_M + 0.12  # the body, and room for open-loop motion error
NO_ECHO_M = SONAR_MAX_M - 0.05  # a reading this far is "nothing seen"


class GridMap:
    """Occupancy votes over a square area around `centre` (metres, odometry frame)."""

    def __init__(self, centre: tuple[float, float], half_size_m: float = 5.0):
        self.size = int(2 * half_size_m / CELL_M)
        self.origin = (centre[0] - half_size_m, centre[1] - half_size_m)
        self.occupied_votes = np.zeros((self.size, self.size), dtype=np.int32)
        self.free_votes = np.zeros((self.size, self.size), dtype=np.int32)

    # ----------------------------------------------------------------- cells

    def cell(self, x: float, y: float) -> tuple[int, int]:
        return (int((x - self.origin[0]) / CELL_M), int((y - self.origin[1]) / CELL_M))

    def centre_of(self, cell: tuple[int, int]) -> tuple[float, float]:
        return (self.origin[0] + (cell[0] + 0.5) * CELL_M,
                self.origin[1] + (cell[1] + 0.5) * CELL_M)

    def inside(self, cell: tuple[int, int]) -> bool:
        return 0 <= cell[0] < self.size and 0 <= cell[1] < self.size

    # ----------------------------------------------------------------- sensing

    def add_echo(self, x: float, y: float, beam_deg: float, range_m: float) -> None:
        """One sonar reading from a sensor at (x, y) pointing at `beam_deg`."""
        beam = math.radians(beam_deg)
        seen_to = min(range_m, NO_ECHO_M)
        for step in np.arange(0.0, seen_to - CELL_M, CELL_M):  # along the beam: free
            cell = self.cell(x + step * math.cos(beam), y + step * math.sin(beam))
            if self.inside(cell):
                self.free_votes[cell] += 1
        if range_m >= NO_ECHO_M:
            return
        arc = math.radians(ECHO_ARC_DEG)
        for offset in np.linspace(-arc, arc, max(3, int(2 * arc * range_m / CELL_M) + 1)):
            cell = self.cell(x + range_m * math.cos(beam + offset),
                             y + range_m * math.sin(beam + offset))
            if self.inside(cell):
                self.occupied_votes[cell] += 2  # an echo outweighs one beam that missed it

    def occupied(self) -> np.ndarray:
        return self.occupied_votes > self.free_votes

    def blocked(self) -> np.ndarray:
        """The occupied cells grown by INFLATION_M: where the robot's centre may not go."""
        occupied = self.occupied()
        reach = math.ceil(INFLATION_M / CELL_M)
        blocked = np.zeros_like(occupied)
        rows, cols = np.nonzero(occupied)
        offsets = [(dx, dy) for dx in range(-reach, reach + 1) for dy in range(-reach, reach + 1)
                   if dx * dx + dy * dy <= reach * reach]
        for dx, dy in offsets:
            r, c = rows + dx, cols + dy
            keep = (r >= 0) & (r < self.size) & (c >= 0) & (c < self.size)
            blocked[r[keep], c[keep]] = True
        return blocked

    def near_occupied(self, x: float, y: float, within_m: float) -> bool:
        """Is an occupied cell within `within_m` of the point?"""
        reach = math.ceil(within_m / CELL_M)
        cx, cy = self.cell(x, y)
        occupied = self.occupied()
        window = occupied[max(0, cx - reach):cx + reach + 1, max(0, cy - reach):cy + reach + 1]
        return bool(window.any())

    # ----------------------------------------------------------------- planning

    def plan(self, start: tuple[float, float], goal: tuple[float, float],
             goal_radius_m: float) -> list[tuple[float, float]] | None:
        """Waypoints from start to within `goal_radius_m` of the goal, or None.

        A* over the free cells (8-connected, Euclidean cost and heuristic), then the
        path pruned to the corners a straight line cannot skip.  The robot's own cell
        and the goal's surroundings are allowed even when inflation covers them: the
        robot may start near an obstacle, and the target itself echoes.
        """
        blocked = self.blocked()
        start_cell, goal_cell = self.cell(*start), self.cell(*goal)
        if not (self.inside(start_cell) and self.inside(goal_cell)):
            return None
        _clear_disc(blocked, start_cell, BODY_RADIUS_M)
        goal_reach = goal_radius_m / CELL_M
        came_from: dict[tuple[int, int], tuple[int, int]] = {}
        cost = {start_cell: 0.0}
        frontier = [(0.0, start_cell)]
        end = None
        while frontier:
            _, here = heapq.heappop(frontier)
            if math.dist(here, goal_cell) <= goal_reach:
                end = here
                break
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    there = (here[0] + dx, here[1] + dy)
                    if (dx, dy) == (0, 0) or not self.inside(there) or blocked[there]:
                        continue
                    new_cost = cost[here] + math.hypot(dx, dy)
                    if new_cost < cost.get(there, math.inf):
                        cost[there] = new_cost
                        came_from[there] = here
                        heapq.heappush(frontier, (new_cost + math.dist(there, goal_cell), there))
        if end is None:
            return None
        cells = [end]
        while cells[-1] != start_cell:
            cells.append(came_from[cells[-1]])
        cells.reverse()
        return [self.centre_of(c) for c in _prune(cells, blocked)[1:]]


def _clear_disc(blocked: np.ndarray, centre: tuple[int, int], radius_m: float) -> None:
    reach = math.ceil(radius_m / CELL_M)
    blocked[max(0, centre[0] - reach):centre[0] + reach + 1,
            max(0, centre[1] - reach):centre[1] + reach + 1] = False


def _prune(cells: list[tuple[int, int]], blocked: np.ndarray) -> list[tuple[int, int]]:
    """Keep the first cell, then each cell the last kept one cannot see the next past."""
    kept = [cells[0]]
    for i in range(1, len(cells) - 1):
        if not _line_free(kept[-1], cells[i + 1], blocked):
            kept.append(cells[i])
    kept.append(cells[-1])
    return kept


def _line_free(a: tuple[int, int], b: tuple[int, int], blocked: np.ndarray) -> bool:
    steps = int(max(abs(b[0] - a[0]), abs(b[1] - a[1]))) * 2 + 1
    for t in np.linspace(0.0, 1.0, steps):
        cell = (round(a[0] + t * (b[0] - a[0])), round(a[1] + t * (b[1] - a[1])))
        if blocked[cell]:
            return False
    return True
