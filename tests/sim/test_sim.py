"""The simulated body: motion, odometry, sonars, head, camera, determinism."""

import hashlib
import math

import numpy as np
import pytest

from sim.robot import HEAD_PAN_LIMIT_DEG, HEAD_TILT_MAX_DEG, HEAD_TILT_MIN_DEG
from sim.scenario import Box
from tests.support.bodies import drive, make_robot, odometry_error


def test_ideal_robot_moves_as_commanded():
    world, robot = make_robot(0.0)
    drive(robot, 0.2, 0.0, 3.0)
    x, y, yaw = robot.true_pose()
    # 0.2 m/s for 3 s, ramped at 1 m/s^2 both ways: 0.6 m (the ramps cancel out)
    assert x == pytest.approx(0.6, abs=0.03), robot.true_pose()
    assert abs(y) < 0.01 and abs(yaw) < 1.0, robot.true_pose()
    position_error, heading_error = odometry_error(robot)
    assert position_error < 0.01 and heading_error < 0.5, robot.odometry()
    drive(robot, 0.0, 0.3, math.pi / 2 / 0.3)
    assert robot.true_pose()[2] == pytest.approx(90.0, abs=3.0), robot.true_pose()
    assert odometry_error(robot)[1] < 2.0, (robot.true_pose(), robot.odometry())
    world.close()


def test_disturbed_robot_differs_but_odometry_tracks_within_drift_bounds():
    finals = []
    for scale in (0.0, 1.0):
        world, robot = make_robot(scale, seed=7)
        drive(robot, 0.2, 0.0, 3.0)
        drive(robot, 0.0, 0.3, 2.0)
        drive(robot, 0.2, 0.0, 2.0)
        finals.append(robot.true_pose())
        position_error, heading_error = odometry_error(robot)
        assert position_error < 0.08, (scale, robot.true_pose(), robot.odometry())
        assert heading_error < 8.0, (scale, robot.true_pose(), robot.odometry())
        world.close()
    assert math.dist(finals[0][:2], finals[1][:2]) > 0.003, finals


def test_sonar_reads_a_box_at_a_known_distance():
    world, robot = make_robot(0.0, obstacles=[Box(1.0, 0.0, (0.3, 0.6, 0.4))])
    left, right = robot.sonar_ranges()
    # the box's face is at x = 0.85; the sonars sit 0.156 m ahead of the axle, and
    # each fan has one ray straight ahead
    axle_x = robot.true_pose()[0]
    expected = 0.85 - (axle_x + 0.1556)
    assert left == pytest.approx(expected, abs=0.01)
    assert right == pytest.approx(expected, abs=0.01)
    world.close()


def test_sonar_sees_nothing_in_an_empty_direction():
    world, robot = make_robot(0.0, target=(-2.0, 0.0))
    assert robot.sonar_ranges() == (2.1, 2.1)
    world.close()


def test_a_sonar_reading_read_ahead_is_the_one_read_then_taken_or_not():
    """Lockstep's tick replies carry the sonar reading ahead (server/ros/node/lockstep.py):
    taken, it is the reading and leaves the noise where reading it would; left, the
    noise stands as if it had never been made."""
    def readings(take_ahead: bool) -> list:
        world, robot = make_robot(3.0, obstacles=[Box(1.0, 0.0, (0.3, 0.6, 0.4))], seed=4)
        seen = []
        for tick in range(40):
            robot.tick()
            ahead, after = robot.sonar_ranges_ahead()
            if take_ahead:
                robot.take_sonar_ranges_ahead(after)
                seen.append(ahead)
            elif tick % 3 == 0:  # not taken: the next reading is drawn as if never made
                seen.append(robot.sonar_ranges())
            else:
                seen.append(None)
        world.close()
        return seen

    def plain(every_tick: bool) -> list:
        world, robot = make_robot(3.0, obstacles=[Box(1.0, 0.0, (0.3, 0.6, 0.4))], seed=4)
        seen = []
        for tick in range(40):
            robot.tick()
            seen.append(robot.sonar_ranges() if every_tick or tick % 3 == 0 else None)
        world.close()
        return seen

    taken = readings(True)
    assert taken == plain(True)
    assert len(set(taken)) > 5  # noisy: the same reading twice would prove nothing
    assert readings(False) == plain(False)


def test_head_sweeps_and_stops_at_its_limits():
    world, robot = make_robot(0.0)
    for pan, tilt, expected in ((100.0, 50.0, (HEAD_PAN_LIMIT_DEG, HEAD_TILT_MAX_DEG)),
                                (-100.0, -50.0, (-HEAD_PAN_LIMIT_DEG, HEAD_TILT_MIN_DEG)),
                                (30.0, 0.0, (30.0, 0.0))):
        robot.set_head(pan, tilt)
        for _ in range(60):  # 3 s: the head turns at about 67 deg/s
            robot.tick()
        measured = robot.head_position()
        assert measured == pytest.approx(expected, abs=0.5), (pan, tilt, measured)
    world.close()


def red_and_white_rows(image):
    """Rows that show both target red and white: the target's bands."""
    r, g, b = (image[:, :, i].astype(int) for i in range(3))
    red = (r > 100) & (r > 3 * g) & (r > 3 * b)
    white = (r > 150) & (abs(r - g) < 20) & (abs(r - b) < 20) & (r < 250)  # not the sky
    return int(np.count_nonzero(red.any(axis=1))), int(np.count_nonzero(white.any(axis=1)))


def test_camera_shows_the_target_when_facing_it_and_not_when_facing_away():
    world, robot = make_robot(0.0)
    image = robot.camera_image()
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    red_rows, _ = red_and_white_rows(image)
    assert red_rows >= 10, "the target's red bands should be in view"
    world.close()
    world, robot = make_robot(0.0, yaw_deg=180.0)
    assert red_and_white_rows(robot.camera_image())[0] == 0
    world.close()


def run_fingerprint(seed):
    world, robot = make_robot(1.0, obstacles=[Box(1.0, 0.2, (0.3, 0.5, 0.3))], seed=seed)
    digest = hashlib.sha256()
    for linear, angular in ((0.2, 0.0), (0.0, 0.5), (0.25, -0.2)):
        robot.begin_action()
        drive(robot, linear, angular, 1.5)
        digest.update(repr((robot.true_pose(), robot.odometry(), robot.sonar_ranges())).encode())
        digest.update(robot.camera_image().tobytes())
    world.close()
    return digest.hexdigest()


def test_same_scenario_and_seed_is_bit_for_bit_identical():
    assert run_fingerprint(3) == run_fingerprint(3)
    assert run_fingerprint(3) != run_fingerprint(4)
