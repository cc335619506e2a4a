"""The echo memory and the body's questions to it (server/actions/echoes.py), and the
atomic actions that use it: a scan pictures where echoes came from, a move stops before
the body meets what the sonars cannot see, a turn does not sweep over an echo."""

from __future__ import annotations

import math

import numpy as np

from server.actions.atomic import forward_qbo, scan
from server.actions.clearance import TURN_MARGIN_M, reverse_before_turning
from server.actions.echoes import (
    CARVE_HALF_CONE_DEG,
    CARVE_MARGIN_M,
    EchoMemory,
    Reading,
    _arc_points,
    _looked_through,
    _sonar_rays,
    arcs,
    corridor_hits,
    in_outline,
    turn_sweeps,
)
from server.actions.executor import ActionEnd
from sim.robot import SONAR_MAX_M, Odometry
from sim.scenario import Box
from tests.support.bodies import make_robot


def _distance_to_box(points: np.ndarray, box: Box) -> np.ndarray:
    """Each point's distance from an axis-aligned box's outline (0 inside)."""
    half_x, half_y = box.size[0] / 2, box.size[1] / 2
    dx = np.maximum(np.abs(points[:, 0] - box.x) - half_x, 0.0)
    dy = np.maximum(np.abs(points[:, 1] - box.y) - half_y, 0.0)
    return np.hypot(dx, dy)


def test_a_scan_pictures_a_box_where_it_is_not_across_the_cones():
    box = Box(0.8, 0.0, (0.3, 0.6, 0.4))
    world, robot = make_robot(0.0, obstacles=[box])
    readings = scan(robot)
    memory = EchoMemory()
    memory.remember_scan(readings)
    points = memory.points(robot.time_s())
    raw_arcs = arcs(readings)
    world.close()
    kept = _distance_to_box(points, box) <= 0.05
    raw = _distance_to_box(raw_arcs, box) <= 0.05
    assert len(points) >= 20, len(points)
    assert kept.mean() >= 0.9, f"{kept.mean():.2f} of {len(points)} points on the box"
    assert raw.mean() < kept.mean() - 0.2, \
        f"the cones' arcs alone: {raw.mean():.2f} on the box; carving should sharpen them"


def _readings_of_a_wall(count: int, range_m: float) -> list[Reading]:
    return [Reading(0.0, 0.0, heading, (range_m, range_m), 1.0)
            for heading in np.linspace(-5.0, 5.0, count)]


def _looked_through_pair_by_pair(points, origins, axes, ranges) -> np.ndarray:
    """The carving's definition, every (point, reading) pair tested exactly."""
    dx = points[:, None, 0] - origins[None, :, 0]
    dy = points[:, None, 1] - origins[None, :, 1]
    off_axis = np.abs((np.arctan2(dy, dx) - axes[None, :] + np.pi) % (2 * np.pi) - np.pi)
    through = (off_axis <= math.radians(CARVE_HALF_CONE_DEG)) \
        & (np.hypot(dx, dy) < ranges[None, :] - CARVE_MARGIN_M)
    return through.sum(axis=1)


def test_the_carving_counts_what_testing_every_pair_counts():
    box = Box(0.8, 0.2, (0.3, 0.6, 0.4))
    world, robot = make_robot(0.0, obstacles=[box, Box(-0.3, -0.7, (0.5, 0.2, 0.4))])
    rays = _sonar_rays(scan(robot))
    world.close()
    rng = np.random.default_rng(7)
    # a scan's own candidates, points on the cones' edges and all about (the cut's margins)
    edges = [rays[0] + r * np.stack([np.cos(rays[1] + s), np.sin(rays[1] + s)], axis=1)
             for r in (0.3, 1.0) for s in (-math.radians(CARVE_HALF_CONE_DEG), 0.0)]
    for points in (arcs([]), np.concatenate([arcs([]), _arc_points(*rays)]), *edges,
                   rng.uniform(-3, 3, (3000, 2)), rays[0]):
        fast, exact = _looked_through(points, *rays), _looked_through_pair_by_pair(points, *rays)
        assert fast.tolist() == exact.tolist(), \
            f"{int((fast != exact).sum())} of {len(points)} points counted differently"


def test_one_missed_echo_does_not_erase_what_others_saw():
    wall = _readings_of_a_wall(10, 0.6)
    missed = Reading(0.0, 0.0, 0.0, (SONAR_MAX_M, SONAR_MAX_M), 1.0)
    memory = EchoMemory()
    memory.remember_scan([*wall, missed])
    assert len(memory.points(1.0)) > 0, "a single dropout erased the wall"
    memory = EchoMemory()
    memory.remember_scan([*wall, missed, missed])
    bearing = np.degrees(np.abs(np.arctan2(*memory.points(1.0)[:, ::-1].T)))
    # the sonars look 15 degrees to either side: two readings that saw through the wall
    # there clear it there
    assert not ((bearing > 6) & (bearing < 22)).any(), np.sort(bearing)


def test_echoes_are_short_lived_and_bounded():
    memory = EchoMemory()
    memory.remember_scan(_readings_of_a_wall(50, 0.6))
    assert len(memory.points(1.0)) > 0
    assert len(memory.points(1000.0)) == 0, "a minute later the picture is gone"
    for t in range(20):
        memory.remember_scan([Reading(10.0 * t, 0.0, h, (0.6, 0.6), 2.0)
                              for h in np.linspace(0, 350, 140)])
    assert len(memory) <= 20000
    cells = {tuple(np.round(point / 0.01).astype(int)) for point in memory.points(2.0)}
    assert len(cells) == len(memory), "one point per 1 cm cell"


def test_the_body_outline_and_its_sweep():
    beside = np.array([[0.0, 0.20]])  # left of the tyres, inside the turning disc
    assert not in_outline(np.array([0.0]), np.array([0.20]), 0.03).any()
    assert in_outline(np.array([0.15]), np.array([0.0]), 0.03).all(), "the shell's nose"
    assert turn_sweeps(beside, 0.0, 0.0, 0.0, 90.0, 0.03), "turning left swings a corner"
    assert not turn_sweeps(beside, 0.0, 0.0, 0.0, -20.0, 0.03), "a little right does not"
    assert corridor_hits(np.array([[0.5, 0.1], [0.5, 0.3]]), 0.0, 0.0, 0.0, behind_m=0.0,
                         ahead_m=0.6, half_width_m=0.19).tolist() == [True, False]


def test_before_a_turn_that_would_sweep_an_echo_the_robot_reverses_just_enough():
    here = Odometry(0.0, 0.0, 0.0)
    reverse = reverse_before_turning(np.array([[0.05, 0.20]]), here, 90.0)
    # and with something close behind
    cramped = reverse_before_turning(np.array([[0.05, 0.20], [-0.30, 0.0]]), here, 90.0)
    echo = np.array([[0.05, 0.20]])
    assert turn_sweeps(echo, 0.0, 0.0, 0.0, 90.0, TURN_MARGIN_M), "from here it would"
    assert 0 < reverse <= 0.05, reverse
    assert not turn_sweeps(echo, -reverse, 0.0, 0.0, 90.0, TURN_MARGIN_M), \
        f"from {reverse} m back the turn should clear the echo"
    assert cramped < 0.30 - 0.102 - 0.04 + 1e-9, "never into what is behind"


# a 6 cm post whose near corner (0.24, 0.14) is in the tyres' path, outside both sonar
# cones all the way
BESIDE_THE_PATH = Box(0.27, 0.17, (0.06, 0.06, 0.4))


def test_without_a_memory_forward_scrapes_what_the_sonars_cannot_see():
    world, robot = make_robot(0.0, obstacles=[BESIDE_THE_PATH])
    outcome = forward_qbo(robot, 0.0)
    contacts = list(robot.truth.contacts)
    _, _, yaw = robot.true_pose()
    world.close()
    assert outcome.ended_by == ActionEnd.DISTANCE and contacts, (outcome, contacts)
    assert abs(yaw) > 10, "the scrape turned the body, which the odometry does not see"


def test_with_the_last_scan_remembered_forward_stops_before_the_body_touches():
    world, robot = make_robot(0.0, obstacles=[BESIDE_THE_PATH])
    memory = EchoMemory()
    memory.remember_scan(scan(robot))
    outcome = forward_qbo(robot, 0.0, memory)
    contacts = list(robot.truth.contacts)
    x, _, _ = robot.true_pose()
    world.close()
    assert outcome.ended_by == ActionEnd.OBSTACLE, outcome
    assert contacts == [], contacts
    assert x + 0.102 < 0.24, f"the tyres' fronts ({x + 0.102:.3f} m) reached the post"
    assert math.isfinite(outcome.moved_m)
