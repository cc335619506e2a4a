"""The Robot contract (sim/robot.py) over a Q.bo's ROS 1 topics, free-running: what drives
a real one, or a simulated node whose time runs on its own.

The atomic actions run on it unchanged.  Readings are the latest message of each topic
(client/link.py); a tick waits for ROS time to reach the next control period, so it
follows /clock where /use_sim_time is set and the wall clock on a real robot, and re-sends
the held base command.  The odometry is re-based on where the robot stood when the
mission began (client/readings.py).  An image is always one taken after it was asked
for: the head has stopped where it is looking.
"""

from __future__ import annotations

import math
import time

import numpy as np
import rospy

from server.ros.client.link import Record, RosLink, odom_delivery
from server.ros.client.readings import latency_summary, rebased, sonar_range
from server.ros.errors import RobotLost
from server.ros.interface import RosInterface, image_of
from sim.qbo import CONTROL_PERIOD_S
from sim.robot import Odometry
from sim.truth import TruthLog

# a sonar that has said nothing for this many of its periods heard no echo: the real
# driver publishes only echoes (srf10_controller.cpp); 2.5 periods, so that one reading
# lost on the way is not taken for no echo (0.5 s at the SRF10s' 5 Hz)
NO_ECHO_AFTER_PERIODS = 2.5
# wall seconds between requests for a frame (/qbo_sim/camera_request) while none comes:
# a simulated camera renders one in some 12 ms, and sends it at its next camera tick
FRAME_REASK_S = 0.25


class GroundTruth:
    """Where a body truly is, for the record, when someone knows (a simulated node):
    what RosQbo takes beside its topics (client/bodies.py's NodeTruth)."""

    log: TruthLog

    def true_pose(self) -> tuple[float, float, float] | None:
        """x m, y m, yaw deg; None until known."""

    def start(self, robot: RosQbo) -> None:
        """The robot's clock and odometry are known: the path is kept from now."""

    def close(self) -> None:
        """Leave its topics."""


class RosQbo:
    """A Q.bo (or any robot with its topics: RosInterface) seen through ROS.

    Lifecycle: construction makes its link (which waits for the robot, once); then any
    number of Robot calls, `tick()` letting one control period of ROS time pass;
    `close()` stops the base and leaves the topics (once)."""

    def __init__(self, interface: RosInterface, *, record: Record | None = None,
                 silence_s: float = 10.0, truth: GroundTruth | None = None):
        """`silence_s`: wall seconds a topic (or ROS time) may stay silent before the
        robot counts as lost; `truth`: the ground truth beside the topics (a simulated
        node's), None on a real robot."""
        self.interface = interface
        self.control_period_s = CONTROL_PERIOD_S
        self.silence_s = silence_s
        self.link = RosLink(interface, record=record, silence_s=silence_s)
        self.no_echo_after_s = NO_ECHO_AFTER_PERIODS / interface.sonar_hz
        self.wall_s = {"waiting_for_robot_time": 0.0, "camera": 0.0}
        self.late_ticks = 0  # ticks that woke a whole control period or more late
        self.ticks = 0
        self.t0 = self.link.started_s
        self._next_tick_s = self.t0 + self.control_period_s
        self._origin = self.link.pose()
        self._truth = truth
        self.truth = None if truth is None else truth.log
        if truth is not None:
            truth.start(self)

    # ---------------------------------------------------------------- commands

    def set_base_velocity(self, linear_mps: float, angular_radps: float) -> None:
        if (linear_mps, angular_radps) != self.link.command:
            self.link.send_velocity((linear_mps, angular_radps))

    def set_head(self, pan_deg: float, tilt_deg: float) -> None:
        self.link.send_head(pan_deg, tilt_deg)

    def begin_action(self, operator: str = "") -> None:
        self.link.say_action(operator)

    def head_position(self) -> tuple[float, float]:
        with self.link.lock:
            pan, tilt = self.link.joints
        return math.degrees(pan), math.degrees(tilt)

    # ---------------------------------------------------------------- time

    def time_s(self) -> float:
        return rospy.get_time() - self.t0

    def tick(self) -> None:
        """Wait for the next control period of ROS time; re-send the base command.  A
        tick that wakes a period late or more counts in `late_ticks` and starts the next
        period from now: the robot does not wait for a slow controller."""
        started = time.perf_counter()
        self._sleep_until(self._next_tick_s)
        now = rospy.get_time()
        if now >= self._next_tick_s + self.control_period_s:
            self.late_ticks += 1
            self._next_tick_s = now
        self._next_tick_s += self.control_period_s
        self.ticks += 1
        self.link.send_velocity()
        self.wall_s["waiting_for_robot_time"] += time.perf_counter() - started
        self.link.check_record()

    def _sleep_until(self, t_s: float) -> None:
        if rospy.rostime.is_wallclock():  # a real robot: ROS time is the wall clock
            time.sleep(max(0.0, t_s - rospy.get_time()))
            return
        clock = rospy.rostime.get_rostime_cond()  # notified at each /clock message
        give_up = time.monotonic() + self.silence_s
        with clock:  # checked under the lock: an update between check and wait wakes it
            while rospy.get_time() < t_s:
                if rospy.is_shutdown():
                    raise RobotLost("ROS shut down")
                if time.monotonic() > give_up:
                    raise RobotLost(f"ROS time stood still for {self.silence_s:g} s of wall "
                                    "time: nothing publishes /clock (the simulator stopped?)")
                clock.wait(0.1)

    # ---------------------------------------------------------------- readings

    def odometry(self) -> Odometry:
        """/odom, relative to where the robot stood when this RosQbo was made (or
        `reset_odometry` was called)."""
        return rebased(self.link.pose(), self._origin)

    def reset_odometry(self) -> None:
        """Make the present pose the odometry origin (the start of a mission)."""
        self._origin = self.link.pose()

    def sonar_ranges(self) -> tuple[float, float]:
        """The last echo of each sonar if it is at most no_echo_after_s old (ROS time),
        else SONAR_MAX_M: no echo, as a silent sonar means on the real robot."""
        now = rospy.get_time()
        with self.link.lock:
            left, right = self.link.sonars
        return (sonar_range(left, now, self.no_echo_after_s),
                sonar_range(right, now, self.no_echo_after_s))

    def camera_image(self) -> np.ndarray:
        """The first image stamped at or after now (wall-time bound: `silence_s`), the
        camera subscribed to for the whole run: on a real robot that costs the stream's
        transport (its 30 frames a second are received, one is used)."""
        started = time.perf_counter()
        asked = rospy.get_rostime()
        self.link.subscribe_camera()
        message = self.link.await_image(
            lambda: self.link.image is not None and self.link.image.header.stamp >= asked,
            again_every_s=FRAME_REASK_S)
        self.wall_s["camera"] += time.perf_counter() - started
        self.link.check_record()
        return image_of(message)

    # ---------------------------------------------------------------- truth (scoring only)

    def true_pose(self) -> tuple[float, float, float] | None:
        """World (x, y, yaw_deg) from the ground truth: for scoring, never for deciding."""
        return None if self._truth is None else self._truth.true_pose()

    def timing(self) -> dict:
        """How ROS time went for the record: ticks, late ticks, cmd_vel -> odom latency;
        on a simulated node also how many of its /odom this process heard."""
        said = {"ticks": self.ticks, "late_ticks": self.late_ticks,
                "odom_period_s": round(1.0 / self.interface.odom_hz, 4),
                "cmd_vel_to_odom_s": latency_summary(self.link.command_latencies_s)}
        return said if self._truth is None else {**said, "odom": odom_delivery(self.link)}

    # ---------------------------------------------------------------- the end

    def close(self) -> None:
        """Stop the base and leave the topics."""
        self.link.close()
        if self._truth is not None:
            self._truth.close()
