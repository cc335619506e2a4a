"""Simulated Q.bo bodies for the tests: a robot in a small world, and driving it.

Shared by the tests of the body (test_sim), the actions (test_experiments, test_echoes)
and the property test (test_actions_end); plain functions, not fixtures, because several
tests build more than one world or a world of their own.
"""

from __future__ import annotations

import math

from sim.bodies import in_process
from sim.robot import SETTLE_TICKS
from sim.scenario import Box, Pose, Scenario, Target

# Walls on all four sides, their faces 0.37 m from the centre: no step of the body (its
# nose 0.16 m ahead of the axle, 0.3 m and a 0.1 m margin) fits in any direction, even
# after backing off 0.15 m, whatever the sonar noise.  (At 0.40 m a 0.3 m step straight
# ahead just fits after the back-off, and at 3x noise search_Qbo found it.)
BOXED_IN_WALLS = (Box(0.42, 0.0, (0.1, 1.0, 0.5)), Box(-0.42, 0.0, (0.1, 1.0, 0.5)),
                  Box(0.0, 0.42, (1.0, 0.1, 0.5)), Box(0.0, -0.42, (1.0, 0.1, 0.5)))


def make_robot(noise_scale=0.0, obstacles=(), target=(2.0, 0.0), yaw_deg=0.0, seed=1):
    scenario = Scenario(name="test", seed=seed, robot=Pose(0.0, 0.0, yaw_deg),
                        targets=(Target("red", *target),),
                        obstacles=tuple(obstacles), noise_scale=noise_scale)
    body = in_process(scenario)
    for _ in range(SETTLE_TICKS):  # on the floor
        body.robot.tick()
    return body.world, body.robot


def drive(robot, linear, angular, seconds):
    robot.set_base_velocity(linear, angular)
    for _ in range(round(seconds / robot.control_period_s)):
        robot.tick()
    robot.set_base_velocity(0.0, 0.0)
    for _ in range(10):
        robot.tick()


def odometry_error(robot):
    x, y, yaw = robot.true_pose()
    odo = robot.odometry()
    heading_error = math.remainder(odo.heading_deg - yaw, 360.0)
    return math.dist((x, y), (odo.x_m, odo.y_m)), abs(heading_error)
