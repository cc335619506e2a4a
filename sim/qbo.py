"""The simulated Q.bo: sim/urdf/qbo.urdf in a World, behind the Robot interface.

Drive: a differential drive on the two rear wheels, the commanded (v, w) turned into
wheel speeds, ramped at the firmware's 1 m/s^2 and disturbed by per-action motor
gains and floor friction (slip).  Odometry integrates the wheel encoders (1440 ticks a
revolution) with a believed radius that is slightly wrong and a heading that drifts.
Sonars: each SRF10 is a fan of rays; the reading is the nearest echo, noisy and
sometimes missed.  Camera: the left eye, rendered with the tiny renderer.
"""

from __future__ import annotations

import math
import time
from pathlib import Path

import numpy as np

from sim.disturbances import Disturbances
from sim.geometry import normalize_degrees
from sim.host.quiet import silenced
from sim.robot import (
    BODY_RADIUS_M,
    CAMERA_HEIGHT,
    CAMERA_HFOV_DEG,
    CAMERA_WIDTH,
    ENCODER_TICKS_PER_REV,
    HEAD_SPEED_RADPS,
    MAX_ACCEL_MPS2,
    SHELL_AXIS_AHEAD_M,
    SONAR_HALF_CONE_DEG,
    SONAR_MAX_M,
    SONAR_MIN_M,
    WHEEL_RADIUS_M,
    WHEEL_SEPARATION_M,
    Odometry,
    clamp_head,
)
from sim.scenario import Pose
from sim.truth import TruthLog
from sim.world import FLOOR_GROUP, PHYSICS_STEP_S, WHEEL_GROUP, World, p

URDF = Path(__file__).parent / "urdf" / "qbo.urdf"
CONTROL_PERIOD_S = 0.05  # 20 Hz control tick (the real /odom is 15 Hz, sonars 5-10 Hz)
HEAD_TORQUE_NM = 10.0  # a servo that holds its position (the sim head has no backlash)
WHEEL_TORQUE_NM = 4.0  # enough for 1 m/s^2 on 8 kg with 0.102 m wheels, with margin
# the SRF10 beam, a cone some 30 deg wide, as five rays
SONAR_FAN_DEG = tuple(SONAR_HALF_CONE_DEG * k for k in (-1.0, -0.5, 0.0, 0.5, 1.0))
CAMERA_NEAR_M, CAMERA_FAR_M = 0.02, 15.0
SHELL_FRICTION = 0.3  # the moulded plastic shell slides along what it scrapes (estimate)
START_HEIGHT_M = WHEEL_RADIUS_M + 0.001  # the axle, just above resting height


def camera_intrinsics(width: int = 0, height: int = 0,
                      hfov_deg: float = 0.0) -> tuple[float, float, float, float]:
    """The eye's pinhole model (fx, fy, cx, cy) in pixels, from the projection the
    simulated camera renders with (CAMERA_HFOV_DEG over CAMERA_WIDTH x CAMERA_HEIGHT,
    square pixels); the principal point at the image's centre in the convention of
    ROS's camera_info and Foxglove's CameraCalibration (pixel centres at integers)."""
    width, height = width or CAMERA_WIDTH, height or CAMERA_HEIGHT
    focal = (width / 2) / math.tan(math.radians(hfov_deg or CAMERA_HFOV_DEG) / 2)
    return focal, focal, (width - 1) / 2, (height - 1) / 2


def vertical_fov_deg(hfov_deg: float, width: int, height: int) -> float:
    """PyBullet's projection takes the vertical field of view."""
    return math.degrees(2 * math.atan(math.tan(math.radians(hfov_deg) / 2) * height / width))


class SimQbo:
    """A Q.bo in `world`, starting at `start`, disturbed by `disturbances`."""

    def __init__(self, world: World, start: Pose, disturbances: Disturbances, *,
                 tick_s: float = CONTROL_PERIOD_S):
        """`tick_s`: the robot time one tick() lets pass, a whole number of physics
        steps (the ROS node, server/ros/node/sim_node.py, ticks finer than the control period to
        publish at the real robot's rates)."""
        steps = round(tick_s / PHYSICS_STEP_S)
        if steps < 1 or abs(steps * PHYSICS_STEP_S - tick_s) > 1e-9:
            raise ValueError(f"tick_s {tick_s} s is not a whole number of physics steps "
                             f"({PHYSICS_STEP_S:.6f} s)")
        self.control_period_s = tick_s
        self.steps_per_tick = steps
        self.world = world
        self.disturbances = disturbances
        b = self.bullet = world.bullet
        with silenced():  # URDF warnings are printed from C to fd 1
            self.body = b.loadURDF(
                str(URDF), [start.x, start.y, START_HEIGHT_M],
                b.getQuaternionFromEuler([0, 0, math.radians(start.yaw_deg)]),
                flags=p.URDF_USE_INERTIA_FROM_FILE)
        world.robot_body = self.body
        joints = {b.getJointInfo(self.body, j)[1].decode(): j
                  for j in range(b.getNumJoints(self.body))}
        self.left_wheel, self.right_wheel = joints["left_wheel_joint"], joints["right_wheel_joint"]
        self._wheels = [self.left_wheel, self.right_wheel]
        # what odometry believes the wheels' radii are (a run's, drawn once)
        self._believed_radius_m = tuple(WHEEL_RADIUS_M * f
                                        for f in disturbances.odometry_radius_factors)
        self.pan_joint, self.tilt_joint = joints["head_pan_joint"], joints["head_tilt_joint"]
        # a wheel's contact sphere (r 0.102 m) sticks out 0.09 m beyond the real tyre's
        # side: it may touch the floor only (sim/world.py: the filter bits), and the
        # base's box stands for the wheels
        for wheel in (self.left_wheel, self.right_wheel):
            b.setCollisionFilterGroupMask(self.body, wheel, WHEEL_GROUP, FLOOR_GROUP)
        b.changeDynamics(self.body, -1, lateralFriction=SHELL_FRICTION)
        self.eye_link = joints["left_eye_joint"]  # a fixed joint's index is its child link's
        self.sonar_links = (joints["front_left_srf10_joint"], joints["front_right_srf10_joint"])
        inertial_offset = b.getDynamicsInfo(self.body, -1)[3]
        self._com_to_axle = [-v for v in inertial_offset]
        self._steps = 0
        self._command = (0.0, 0.0)
        self._wheel_speed = [0.0, 0.0]  # rad/s, ramped toward the command
        self._gains = (1.0, 1.0)
        self.begin_action()
        self._head_target = (0.0, 0.0)
        self.set_head(0.0, 0.0)
        self._ticks = self._encoder_ticks()
        self._odometry = Odometry(0.0, 0.0, 0.0)
        self._heading_rad = 0.0
        self._link_parts = {-1: "base", **{j: b.getJointInfo(self.body, j)[12].decode()
                                           for j in range(b.getNumJoints(self.body))}}
        self.truth = TruthLog(start_xy=self.true_pose()[:2])  # things touched: body ids
        # where the wall time went: stepping, the tick's odometry and truth, the eye
        self.wall_s = {"physics": 0.0, "bookkeeping": 0.0, "camera": 0.0}
        fov = vertical_fov_deg(CAMERA_HFOV_DEG, CAMERA_WIDTH, CAMERA_HEIGHT)
        self._projection = b.computeProjectionMatrixFOV(fov, CAMERA_WIDTH / CAMERA_HEIGHT,
                                                        CAMERA_NEAR_M, CAMERA_FAR_M)

    # ---------------------------------------------------------------- commands

    def begin_action(self, operator: str = "") -> None:
        """Draw the motor gains and floor friction that hold for the next action
        (`operator`, what it is, matters to a ROS body only: it says it on a topic)."""
        self._gains = self.disturbances.wheel_gains()
        friction = self.disturbances.wheel_friction()
        for wheel in (self.left_wheel, self.right_wheel):
            self.bullet.changeDynamics(self.body, wheel, lateralFriction=friction)

    def set_base_velocity(self, linear_mps: float, angular_radps: float) -> None:
        if not (math.isfinite(linear_mps) and math.isfinite(angular_radps)):
            raise ValueError(f"non-finite base velocity ({linear_mps}, {angular_radps})")
        self._command = (linear_mps, angular_radps)

    def set_head(self, pan_deg: float, tilt_deg: float) -> None:
        pan, tilt = clamp_head(pan_deg, tilt_deg)
        self._head_target = (pan, tilt)
        for joint, angle in ((self.pan_joint, pan), (self.tilt_joint, tilt)):
            self.bullet.setJointMotorControl2(self.body, joint, p.POSITION_CONTROL,
                                              targetPosition=math.radians(angle),
                                              force=HEAD_TORQUE_NM, positionGain=0.5,
                                              maxVelocity=HEAD_SPEED_RADPS)

    def head_position(self) -> tuple[float, float]:
        pan, tilt = (self.bullet.getJointState(self.body, j)[0]
                     for j in (self.pan_joint, self.tilt_joint))
        return math.degrees(pan), math.degrees(tilt)

    # ---------------------------------------------------------------- time

    def tick(self) -> None:
        started = time.perf_counter()
        self.step_physics()
        stepped = time.perf_counter()
        self._integrate_odometry()
        self._track_truth()
        self.wall_s["physics"] += stepped - started
        self.wall_s["bookkeeping"] += time.perf_counter() - stepped

    def step_physics(self) -> None:
        """A tick's physics alone: the wheel motors' targets and the steps, without the
        odometry and the truth that tick() keeps (`qbo bench` holds tick() to this)."""
        self._drive()
        step = self.bullet.stepSimulation
        for _ in range(self.steps_per_tick):
            step()
        self._steps += self.steps_per_tick

    def time_s(self) -> float:
        return self._steps * PHYSICS_STEP_S

    def _drive(self) -> None:
        linear, angular = self._command
        half_track = WHEEL_SEPARATION_M / 2
        wanted = ((linear - angular * half_track) / WHEEL_RADIUS_M,
                  (linear + angular * half_track) / WHEEL_RADIUS_M)
        max_change = MAX_ACCEL_MPS2 * self.control_period_s / WHEEL_RADIUS_M
        for i in range(2):
            change = min(max(wanted[i] - self._wheel_speed[i], -max_change), max_change)
            self._wheel_speed[i] += change
        self.bullet.setJointMotorControlArray(
            self.body, self._wheels, p.VELOCITY_CONTROL,
            targetVelocities=[self._wheel_speed[0] * self._gains[0],
                              self._wheel_speed[1] * self._gains[1]],
            forces=[WHEEL_TORQUE_NM, WHEEL_TORQUE_NM])

    # ---------------------------------------------------------------- odometry

    def _encoder_ticks(self) -> tuple[int, int]:
        left, right = self.bullet.getJointStates(self.body, self._wheels)
        return (math.floor(left[0] / (2 * math.pi) * ENCODER_TICKS_PER_REV),
                math.floor(right[0] / (2 * math.pi) * ENCODER_TICKS_PER_REV))

    def _integrate_odometry(self) -> None:
        ticks = self._encoder_ticks()
        radius = self._believed_radius_m
        left, right = ((ticks[i] - self._ticks[i]) / ENCODER_TICKS_PER_REV * 2 * math.pi
                       * radius[i] for i in range(2))
        self._ticks = ticks
        distance = (left + right) / 2
        turn = (right - left) / WHEEL_SEPARATION_M
        mid_heading = self._heading_rad + turn / 2
        odo = self._odometry
        self._heading_rad += turn + math.radians(
            self.disturbances.heading_drift_deg(self.control_period_s))
        self._odometry = Odometry(odo.x_m + distance * math.cos(mid_heading),
                                  odo.y_m + distance * math.sin(mid_heading),
                                  normalize_degrees(math.degrees(self._heading_rad)))

    def odometry(self) -> Odometry:
        return self._odometry

    def reset_odometry(self) -> None:
        """Make the present pose the odometry origin (the start of a run)."""
        self._ticks = self._encoder_ticks()
        self._heading_rad = 0.0
        self._odometry = Odometry(0.0, 0.0, 0.0)

    # ---------------------------------------------------------------- sensors

    def sonar_ranges(self) -> tuple[float, float]:
        b = self.bullet
        starts, ends = [], []
        for link in self.sonar_links:
            position, orientation = b.getLinkState(self.body, link)[4:6]
            yaw = b.getEulerFromQuaternion(orientation)[2]
            for offset in SONAR_FAN_DEG:
                angle = yaw + math.radians(offset)
                direction = (math.cos(angle), math.sin(angle), 0.0)
                starts.append([position[k] + 0.01 * direction[k] for k in range(3)])
                ends.append([position[k] + SONAR_MAX_M * direction[k] for k in range(3)])
        hits = b.rayTestBatch(starts, ends)
        fan = len(SONAR_FAN_DEG)
        readings = []
        for s in range(2):
            nearest = min((hit[2] for hit in hits[s * fan:(s + 1) * fan] if hit[0] >= 0),
                          default=1.0)
            true_range = 0.01 + nearest * (SONAR_MAX_M - 0.01)
            reading = self.disturbances.sonar(true_range, SONAR_MAX_M)
            readings.append(min(max(reading, SONAR_MIN_M), SONAR_MAX_M))
        return readings[0], readings[1]

    def sonar_ranges_ahead(self) -> tuple[tuple[float, float], dict]:
        """What `sonar_ranges()` would read now, its noise left undrawn, and the noise
        state to give `take_sonar_ranges_ahead` if it is taken before the next tick."""
        return self.disturbances.read_ahead("sonar", self.sonar_ranges)

    def take_sonar_ranges_ahead(self, after: dict) -> None:
        """The reading of `sonar_ranges_ahead` is taken: as if read now."""
        self.disturbances.take_ahead("sonar", after)

    def eye_matrices(self) -> tuple[list[float], list[float]]:
        """The left eye's view and projection matrices."""
        b = self.bullet
        position, orientation = b.getLinkState(self.body, self.eye_link,
                                               computeForwardKinematics=True)[4:6]
        rotation = np.array(b.getMatrixFromQuaternion(orientation)).reshape(3, 3)
        forward, up = rotation[:, 0], rotation[:, 2]
        view = b.computeViewMatrix(position, (np.array(position) + forward).tolist(),
                                   up.tolist())
        return view, self._projection

    def camera_image(self) -> np.ndarray:
        started = time.perf_counter()
        view, projection = self.eye_matrices()
        image, _ = self.world.render(view, projection, CAMERA_WIDTH, CAMERA_HEIGHT)
        image = self.disturbances.camera(image)
        self.wall_s["camera"] += time.perf_counter() - started
        return image

    # ---------------------------------------------------------------- truth (scoring only)

    def timing(self) -> None:
        """Nothing to say of its time: it is this process's own (sim/robot.py)."""
        return None

    def true_pose(self) -> tuple[float, float, float]:
        """World (x, y, yaw_deg): for scoring, events and pictures; never for deciding."""
        b = self.bullet
        com, orientation = b.getBasePositionAndOrientation(self.body)
        # PyBullet gives the base's centre of mass; the robot's point is the axle's middle
        position, _ = b.multiplyTransforms(com, orientation, self._com_to_axle, [0, 0, 0, 1])
        yaw = b.getEulerFromQuaternion(orientation)[2]
        return position[0], position[1], math.degrees(yaw)

    def _track_truth(self) -> None:
        x, y, _ = self.true_pose()
        now = self.time_s()
        self.truth.pose(now, x, y, (self._odometry.x_m, self._odometry.y_m))
        # one query for every contact of the body (the floor's too, left out here) rather
        # than one per solid body: the same points (bodyB is the thing touched)
        solid = self.world.solid_ids
        self.truth.touching(now, {(self._part(point), point[2])
                                  for point in self.bullet.getContactPoints(bodyA=self.body)
                                  if point[2] in solid})

    def _part(self, point) -> str:
        """Which part of the body a contact point is on: `shell` or `tyres` (the base
        link's two collision shapes, told apart by the point's distance from the shell's
        axis: the tyres stick out beside it, sim/urdf/qbo.urdf), else the link's name
        (caster, head_pan_link, ...)."""
        link, on_robot = point[3], point[5]
        if link != -1:
            return self._link_parts[link]
        com, orientation = self.bullet.getBasePositionAndOrientation(self.body)
        inverse_position, inverse_orientation = self.bullet.invertTransform(com, orientation)
        local, _ = self.bullet.multiplyTransforms(inverse_position, inverse_orientation,
                                                  on_robot, [0, 0, 0, 1])
        x, y = local[0] + self._com_to_axle[0], local[1] + self._com_to_axle[1]
        return "shell" if math.hypot(x - SHELL_AXIS_AHEAD_M, y) <= BODY_RADIUS_M + 0.005 \
            else "tyres"
