"""The planner's occupancy grid: echoes in, inflated obstacles, A* round them."""

from __future__ import annotations

from server.baselines.gridmap import CELL_M, INFLATION_M, NO_ECHO_M, GridMap


def _wall(grid: GridMap, x_m: float, half_length_m: float) -> None:
    """Echoes off a wall across the x axis at x_m, seen from the y axis."""
    steps = int(2 * half_length_m / 0.02) + 1
    for y in [i * 0.02 - half_length_m for i in range(steps)]:
        grid.add_echo(0.0, y, 0.0, x_m)


def test_an_echo_marks_its_range_and_frees_the_beam_before_it():
    grid = GridMap((0.0, 0.0))
    grid.add_echo(0.0, 0.01, 0.0, 1.02)  # points inside cells, off their edges
    occupied = grid.occupied()
    assert (occupied[grid.cell(1.02, 0.01)], occupied[grid.cell(0.51, 0.01)]) == (True, False)
    assert grid.free_votes[grid.cell(0.51, 0.01)] >= 1


def test_no_echo_frees_the_beam_and_marks_nothing():
    grid = GridMap((0.0, 0.0))
    grid.add_echo(0.0, 0.0, 90.0, NO_ECHO_M + 0.1)
    assert not grid.occupied().any()
    assert grid.free_votes[grid.cell(0.01, 1.51)] >= 1


def test_blocked_grows_the_obstacles_by_the_inflation():
    grid = GridMap((0.0, 0.0))
    grid.add_echo(0.0, 0.0, 0.0, 1.0)
    blocked = grid.blocked()
    assert blocked[grid.cell(1.0 - INFLATION_M + CELL_M, 0.0)]
    assert not blocked[grid.cell(1.0 - INFLATION_M - 2 * CELL_M, 0.0)]
    assert grid.near_occupied(1.05, 0.0, 0.1) and not grid.near_occupied(0.5, 0.0, 0.1)


def test_the_grid_planner_goes_round_a_wall_it_has_seen():
    grid = GridMap((0.0, 0.0))
    _wall(grid, 1.0, 0.6)
    path = grid.plan((0.0, 0.0), (2.0, 0.0), 0.2)
    assert path is not None
    assert max(abs(y) for _, y in path) > 0.6, path  # round the end of the wall
    assert all(not grid.blocked()[grid.cell(x, y)] for x, y in path), path


def test_a_free_grid_plans_a_straight_line():
    path = GridMap((0.0, 0.0)).plan((0.0, 0.0), (2.0, 0.0), 0.3)
    assert len(path) == 1 and abs(path[0][1]) < CELL_M, path


def test_an_enclosed_goal_has_no_plan():
    grid = GridMap((0.0, 0.0))
    for beam in range(0, 360, 2):  # a ring of echoes 1 m round the goal at (2, 0)
        grid.add_echo(2.0, 0.0, beam, 1.0)
    assert grid.plan((0.0, 0.0), (2.0, 0.0), 0.2) is None
