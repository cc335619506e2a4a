"""A snapshot rendered in a copy of the world from the run's pose is the picture the
run's own world renders at that moment, pixel for pixel (sim/snapshots.py)."""

from __future__ import annotations

import numpy as np

from sim.scenario import Box
from sim.snapshots import SnapshotWorld
from tests.support.bodies import drive, make_robot


def test_a_pose_rendered_in_a_copy_is_the_picture_of_the_world_itself():
    world, robot = make_robot(0.0, obstacles=[Box(1.0, 0.5, (0.3, 0.3, 0.4))])
    copy = SnapshotWorld(world.scenario)
    try:
        moments = []
        drive(robot, 0.2, 0.4, 2.0)
        robot.set_head(30.0, -10.0)
        drive(robot, 0.0, 0.0, 1.0)
        moments.append((world.picture(), world.snapshot()))
        world.add_obstacle(Box(0.6, -0.4, (0.2, 0.4, 0.3), 20.0), placed=True)
        drive(robot, 0.2, -0.5, 2.0)
        moments.append((world.picture(), world.snapshot()))
        for here, pose in moments:
            there = copy.picture(pose)
            assert np.array_equal(here, there), \
                f"{int((here != there).any(axis=2).sum())} pixels differ"
    finally:
        copy.close()
        world.close()


def test_a_world_without_a_robot_has_no_pose():
    world, _ = make_robot(0.0)
    world.robot_body = None
    assert world.snapshot() is None
    world.close()
