"""One checker that holds every body to the Robot contract (sim/robot.py), as Gymnasium's
`utils.env_checker.check_env` holds every environment to its own.

`check_robot` drives a body, standing in open space (nothing within sonar range ahead),
through one sequence: units and ranges of every reading, the head's clamps, a base
command held with no further word, robot time that runs on, the odometry's reset, no echo
where nothing is, the camera's shape and dtype, and the ground truth present or declared
absent.  It returns what failed, one line each, with what the body did; [] is a pass.
"""

from __future__ import annotations

import math

import numpy as np

from sim.robot import (
    CAMERA_HEIGHT,
    CAMERA_WIDTH,
    HEAD_PAN_LIMIT_DEG,
    HEAD_TILT_MAX_DEG,
    HEAD_TILT_MIN_DEG,
    SONAR_MAX_M,
    SONAR_MIN_M,
    Odometry,
    TrackedRobot,
    settle,
)

HEAD_TOLERANCE_DEG = 2.0  # a servo settles within this of its target (PyBullet's: 0.1)
HEAD_TICKS = 60  # 3 s at 20 Hz: from one pan limit to the other at 1.17 rad/s takes 2 s
DRIVE_MPS, DRIVE_TICKS = 0.2, 20  # 1 s at 0.2 m/s after the firmware's 1 m/s^2 ramp
NO_ECHO_MARGIN_M = 0.05  # the SRF10 model's noise (1 cm sd) where nothing echoes


def check_robot(robot: TrackedRobot) -> list[str]:
    """What of the contract `robot` breaks, a line each ([]: none).  The body must stand
    in open space facing nothing within SONAR_MAX_M; it is settled, driven about 0.2 m
    straight ahead and stopped."""
    failures: list[str] = []

    def expect(condition: bool, what: str) -> None:
        if not condition:
            failures.append(what)

    expect(isinstance(robot.control_period_s, float) and robot.control_period_s > 0,
           f"control_period_s is {robot.control_period_s!r}, not a positive float")
    settle(robot)
    _check_odometry(robot.odometry(), expect, "after settle() (reset_odometry)", 1e-3)
    _check_clock(robot, expect)
    _check_head(robot, expect)
    _check_sensors(robot, expect)
    _check_held_command(robot, expect)
    _check_truth(robot, expect)
    try:
        robot.set_base_velocity(math.nan, 0.0)
        expect(False, "set_base_velocity(nan, 0) was taken: a non-finite command must raise")
    except ValueError:
        pass
    timing = robot.timing()
    expect(timing is None or isinstance(timing, dict), f"timing() is {timing!r}")
    return failures


def _check_odometry(odo: Odometry, expect, when: str, within: float) -> None:
    expect(isinstance(odo, Odometry), f"odometry() {when} is {odo!r}, not an Odometry")
    expect(math.hypot(odo.x_m, odo.y_m) <= within and abs(odo.heading_deg) <= 100 * within,
           f"odometry() {when} is {odo}, not at the origin")


def _check_clock(robot: TrackedRobot, expect, ticks: int = 10) -> None:
    """Robot time never runs back, and `ticks` ticks let at least ticks - 1 control
    periods pass: a free-running robot's tick that wakes late starts the next period at
    once (it does not wait for a slow controller), so one tick alone may let less pass."""
    times = [robot.time_s()]
    for _ in range(ticks):
        robot.tick()
        times.append(robot.time_s())
    expect(bool(np.all(np.diff(times) >= 0))
           and times[-1] - times[0] >= (ticks - 1) * robot.control_period_s - 1e-9,
           f"time_s() over {ticks} ticks went {[round(t, 4) for t in times]}: robot time "
           f"must run on, about control_period_s ({robot.control_period_s} s) a tick")


def _head_after(robot: TrackedRobot, pan: float, tilt: float) -> tuple[float, float]:
    robot.set_head(pan, tilt)
    for _ in range(HEAD_TICKS):
        robot.tick()
    return robot.head_position()


def _check_head(robot: TrackedRobot, expect) -> None:
    for asked, wanted in (((200.0, 200.0), (HEAD_PAN_LIMIT_DEG, HEAD_TILT_MAX_DEG)),
                          ((-200.0, -200.0), (-HEAD_PAN_LIMIT_DEG, HEAD_TILT_MIN_DEG)),
                          ((10.0, -5.0), (10.0, -5.0))):
        got = _head_after(robot, *asked)
        expect(all(math.isfinite(v) for v in got)
               and abs(got[0] - wanted[0]) <= HEAD_TOLERANCE_DEG
               and abs(got[1] - wanted[1]) <= HEAD_TOLERANCE_DEG,
               f"set_head{asked} left the head at {tuple(round(v, 2) for v in got)} deg, "
               f"not at {wanted} (the joints' ranges clamp it)")
    _head_after(robot, 0.0, 0.0)


def _check_sensors(robot: TrackedRobot, expect) -> None:
    sonar = robot.sonar_ranges()
    expect(len(sonar) == 2 and all(SONAR_MIN_M <= r <= SONAR_MAX_M for r in sonar),
           f"sonar_ranges() is {sonar}, not two ranges in [{SONAR_MIN_M}, {SONAR_MAX_M}] m")
    expect(all(r >= SONAR_MAX_M - NO_ECHO_MARGIN_M for r in sonar),
           f"sonar_ranges() in open space is {sonar}: where nothing echoes a sonar reads "
           f"SONAR_MAX_M ({SONAR_MAX_M} m)")
    image = robot.camera_image()
    expect(isinstance(image, np.ndarray) and image.dtype == np.uint8
           and image.shape == (CAMERA_HEIGHT, CAMERA_WIDTH, 3),
           f"camera_image() is {getattr(image, 'dtype', type(image))} "
           f"{getattr(image, 'shape', '')}, not uint8 {(CAMERA_HEIGHT, CAMERA_WIDTH, 3)}")
    expect(isinstance(image, np.ndarray) and int(image.max()) > int(image.min()),
           "camera_image() is one flat colour: the camera sees nothing")


def _check_held_command(robot: TrackedRobot, expect) -> None:
    robot.reset_odometry()
    _check_odometry(robot.odometry(), expect, "after reset_odometry()", 1e-3)
    robot.begin_action("forward_Qbo")
    robot.set_base_velocity(DRIVE_MPS, 0.0)
    xs = []
    for _ in range(DRIVE_TICKS):  # no further command: the base keeps the last one
        robot.tick()
        xs.append(robot.odometry().x_m)
    robot.set_base_velocity(0.0, 0.0)
    for _ in range(10):
        robot.tick()
    expect(0.5 * DRIVE_MPS * DRIVE_TICKS * robot.control_period_s < xs[-1]
           and xs[-1] - xs[-5] > 0.5 * DRIVE_MPS * 4 * robot.control_period_s,
           f"with {DRIVE_MPS} m/s held for {DRIVE_TICKS} ticks the odometry went "
           f"{[round(x, 3) for x in xs[::5]]} m: the base must keep its last command")


def _check_truth(robot: TrackedRobot, expect) -> None:
    truth, pose = robot.truth, robot.true_pose()
    if truth is None:
        expect(pose is None, f"truth is None (not known) but true_pose() is {pose}")
        return
    expect(pose is not None and len(pose) == 3 and all(math.isfinite(v) for v in pose),
           f"true_pose() is {pose}, not (x m, y m, yaw deg)")
    stamps = [point.t_s for point in truth.path]
    expect(len(stamps) > 0 and stamps == sorted(stamps),
           f"the truth's path has {len(truth.path)} points, or they go back in time")
    moved = robot.odometry().x_m
    expect(abs(truth.path_length_m - moved) < 0.1 + 0.2 * abs(moved),
           f"the true path is {truth.path_length_m:.3f} m long but the odometry says the "
           f"body drove {moved:.3f} m")
    expect(not truth.collisions and not truth.contacts,
           f"in open space the body touched {truth.collisions + truth.contacts}")
