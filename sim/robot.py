"""The robot contract, in one place, and the Q.bo's figures.

`Robot` is what every body senses and does, and all that what decides may read: a
simulated Q.bo (sim/qbo.py's SimQbo) and the robots over ROS 1 (server/ros/client: the
topics of docs/reference/qbo-facts.md) implement it.  `TrackedRobot` adds what a mission's
record reads of the body: its ground truth (sim/truth.py's TruthLog, which only a simulator
knows: None on a real robot) and where the wall time went.  `MissionWorld` is the world the
body stands in (sim/world.py's, or one over ROS); `Body` the two as one object.
sim/checker.py holds a body to this contract.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from sim.scenario import Box
from sim.truth import TruthLog

# docs/reference/qbo-facts.md, with the source of each figure
WHEEL_RADIUS_M = 0.102  # firmware ArduBot QBO(0.102, 0.2736, 1440)
WHEEL_SEPARATION_M = 0.2736  # same firmware line
ENCODER_TICKS_PER_REV = 1440  # same
BODY_RADIUS_M = 0.13  # community URDF
HEAD_PAN_LIMIT_DEG = 66.0  # Dynamixel head config
HEAD_TILT_MIN_DEG, HEAD_TILT_MAX_DEG = -37.8, 20.0  # same
HEAD_SPEED_RADPS = 1.17  # dynamixel joint_speed
CAMERA_WIDTH, CAMERA_HEIGHT = 320, 240  # qbo_camera launch
CAMERA_HFOV_DEG = 62.0  # calibrations give about 60-70 deg horizontally
SONAR_MIN_M, SONAR_MAX_M = 0.03, 2.1  # SRF10, firmware range register 48
# (forward, left) of each sonar from the base centre in metres, and its yaw in degrees:
# front left then front right, as sim/urdf/qbo.urdf mounts them (community URDF figures)
SONAR_MOUNTS = ((0.1556, 0.0336, 15.0), (0.1556, -0.0336, -15.0))
MAX_ACCEL_MPS2 = 1.0  # motor firmware limit (motores.h)
SONAR_HALF_CONE_DEG = 15.0  # the SRF10 beam as the simulation models it (sim/qbo.py's fan)
# control ticks a body stands on the floor before a mission's odometry starts (the shell
# and caster settle a few millimetres from where the URDF puts them)
SETTLE_TICKS = 5

# The body's outline seen from above, metres from the axle's middle (x forward, y left),
# from sim/urdf/qbo.urdf (community URDF figures): the shell, r = BODY_RADIUS_M about an
# axis 0.03 m ahead of the axle, and the tyres, r = WHEEL_RADIUS_M, 0.025 m wide, beside it.
SHELL_AXIS_AHEAD_M = 0.03
BODY_FRONT_M = SHELL_AXIS_AHEAD_M + BODY_RADIUS_M  # 0.16: the shell's nose
BODY_REAR_M = WHEEL_RADIUS_M  # 0.102: the tyres' backs (the shell's ends at 0.10)
BODY_HALF_WIDTH_M = WHEEL_SEPARATION_M / 2 + 0.025 / 2  # 0.149: the tyres' outer faces
# what the body sweeps turning in place about the axle: the tyres' outer corners
TURN_RADIUS_M = (WHEEL_RADIUS_M ** 2 + BODY_HALF_WIDTH_M ** 2) ** 0.5  # 0.181


@dataclass(frozen=True)
class Odometry:
    """Wheel odometry: where the robot believes it is (metres, degrees CCW)."""

    x_m: float
    y_m: float
    heading_deg: float


def clamp_head(pan_deg: float, tilt_deg: float) -> tuple[float, float]:
    """A head target within the joints' ranges, as the Dynamixel driver limits it."""
    return (min(max(pan_deg, -HEAD_PAN_LIMIT_DEG), HEAD_PAN_LIMIT_DEG),
            min(max(tilt_deg, HEAD_TILT_MIN_DEG), HEAD_TILT_MAX_DEG))


class Robot(Protocol):
    control_period_s: float  # one control tick

    def set_base_velocity(self, linear_mps: float, angular_radps: float) -> None:
        """Command the base, as /cmd_vel does; held until changed."""

    def set_head(self, pan_deg: float, tilt_deg: float) -> None:
        """Command the head joints, as /cmd_joints does (clamped to their ranges)."""

    def head_position(self) -> tuple[float, float]:
        """Measured (pan, tilt) in degrees, as /joint_states reports."""

    def tick(self) -> None:
        """Let one control period pass (simulation steps here, wall time on a robot)."""

    def time_s(self) -> float:
        """The robot's clock, seconds since the run began."""

    def odometry(self) -> Odometry:
        """Integrated from the wheel encoders (/odom), not ground truth."""

    def sonar_ranges(self) -> tuple[float, float]:
        """(front left, front right) SRF10 ranges in metres; SONAR_MAX_M when no echo."""

    def camera_image(self) -> np.ndarray:
        """The left eye's image, RGB uint8, CAMERA_HEIGHT x CAMERA_WIDTH x 3."""


class TrackedRobot(Robot, Protocol):
    """A Robot with the record keeping of a mission (actions/mission.py)."""

    truth: TruthLog | None  # the true path, collisions and contacts; None: not known
    wall_s: dict[str, float]  # wall seconds spent, per part (physics, camera, ROS waits)

    def true_pose(self) -> tuple[float, float, float] | None:
        """Where the body truly is (x m, y m, yaw deg CCW); None without ground truth."""

    def begin_action(self, operator: str = "") -> None:
        """An atomic action begins: the disturbances draw its motor gains and floor."""

    def reset_odometry(self) -> None:
        """The odometry starts again at 0 where the robot stands (a mission's start)."""

    def timing(self) -> dict | None:
        """How the robot's time went, for the summary (ROS: latencies, lost messages);
        None when there is nothing to say (the simulator in this process)."""


class MissionWorld(Protocol):
    """The world a mission's body stands in."""

    obstacles: Sequence[tuple[object, Box, bool]]  # (body, box, placed by an event)

    def body_name(self, body) -> str:
        """A body's name for records (an obstacle's, a target's, the floor's)."""

    def add_obstacle(self, box: Box, *, placed: bool = False) -> object:
        """Put an obstacle into the world (an event's); its body (a PyBullet id, a name)."""

    def snapshot(self):
        """What a picture of the world now needs (sim/world.py's WorldPose, rendered by
        the drawing process), or None where the world renders elsewhere (a ROS node)."""

    def close(self) -> None:
        """The world, and what it holds, released."""


@dataclass(frozen=True)
class Body:
    """A mission's world and the robot in it, when they are not this process's PyBullet
    (server/ros: a simulated Q.bo node over ROS, or a real robot)."""

    world: MissionWorld
    robot: TrackedRobot


def settle(robot: TrackedRobot) -> None:
    """Let a new body stand on the floor (SETTLE_TICKS control ticks), its odometry then
    zeroed where it stands: every body's start, before a mission's first sensor block."""
    for _ in range(SETTLE_TICKS):
        robot.tick()
    robot.reset_odometry()
