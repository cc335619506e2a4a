"""The Robot interface (sim/robot.py) over a Q.bo's ROS 1 topics: what drives a real one.

The atomic actions run on it unchanged.  Commands are published (/cmd_vel re-sent every
control tick, as a base driver's watchdog wants; /cmd_joints when the head is moved);
readings are the latest message of each topic; a tick waits for ROS time to reach the next
control period, so it follows /clock where /use_sim_time is set and the wall clock on a
real robot.  The odometry is made relative to where it stood when the mission began (a
real /odom starts wherever the driver was started).  The camera is subscribed to from the
first image on and each image is asked for (a simulated camera renders only those); an
image is always one taken after it was asked for: the head has stopped where it is
looking.

Whatever it receives and sends can be written to a rosbag (server/ros/bag.py).
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from collections.abc import Callable

import numpy as np
import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry as OdometryMsg
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud
from std_msgs.msg import Empty, String
from tf2_msgs.msg import TFMessage

from server.ros.errors import RobotLost, RosSetupError
from server.ros.interface import (
    ACTION_TOPIC,
    SIM_CAMERA_REQUEST,
    RosInterface,
    advertise,
    image_of,
    joint_message,
    joint_positions_of,
    pose_of,
    sonar_range_of,
    subscribe,
    twist_message,
)
from sim.geometry import normalize_degrees
from sim.qbo import CONTROL_PERIOD_S
from sim.robot import (
    HEAD_PAN_LIMIT_DEG,
    HEAD_SPEED_RADPS,
    HEAD_TILT_MAX_DEG,
    HEAD_TILT_MIN_DEG,
    SONAR_MAX_M,
    Odometry,
)

Record = Callable[[str, object, rospy.Time], None]  # (topic, message, time): the bag
IMAGE_BUFF_BYTES = 2 ** 24  # rospy's receive buffer: several 320x240 rgb8 images
# messages a sensor subscription holds while its callback (the bag's writer) is busy:
# rospy drops the oldest beyond it.  At 10 (its usual size) the server lost 36 of 2,700
# /odom beside two CPU burners (`qbo bench --part ros-loaded`); 1,000 /odom are a minute
# of robot time and under 1 MB
SENSOR_QUEUE = 1000
# a sonar that has said nothing for this many of its periods heard no echo: the real
# driver publishes only echoes (srf10_controller.cpp); 2.5 periods, so that one reading
# lost on the way is not taken for no echo (0.5 s at the SRF10s' 5 Hz)
NO_ECHO_AFTER_PERIODS = 2.5
# wall seconds between requests for a frame (/qbo_sim/camera_request) while none comes:
# a simulated camera renders one in some 12 ms, and sends it at its next camera tick
FRAME_REASK_S = 0.25


class RosQbo:
    """A Q.bo (or any robot with its topics: RosInterface) seen through ROS.

    Lifecycle: construction subscribes and waits until every sensor topic has spoken and
    the robot's driver listens to the commands (once); then any number of Robot calls,
    `tick()` letting one control period of ROS time pass; `close()` stops the base and
    unsubscribes (once)."""

    def __init__(self, interface: RosInterface, *, record: Record | None = None,
                 silence_s: float = 10.0):
        """`silence_s`: wall seconds a topic (or ROS time) may stay silent before the
        robot counts as lost."""
        self.interface = interface
        self.control_period_s = CONTROL_PERIOD_S
        self.silence_s = silence_s
        self._record = record
        self._lock = threading.Condition()
        self._odom: OdometryMsg | None = None
        self._joints: tuple[float, float] | None = None
        # each sonar's last echo: (range m, ROS time of the reading); no echo for longer
        # than no_echo_after_s is no echo (the driver says nothing when nothing echoes)
        self._sonar: list[tuple[float, float] | None] = [None, None]
        self.no_echo_after_s = NO_ECHO_AFTER_PERIODS / interface.sonar_hz
        self._image: Image | None = None
        self._command = (0.0, 0.0)
        self.wall_s = {"waiting_for_robot_time": 0.0, "camera": 0.0}
        self.late_ticks = 0  # ticks that woke a whole control period or more late
        self.ticks = 0
        # cmd_vel -> odom: from a command's publication to the arrival of the first /odom
        # stamped at or after it (ROS seconds): the odom period plus the transport
        self.command_latencies_s: list[float] = []
        # the stamps of the /odom messages heard after the start: a simulated node's
        # ticks each stamp one anew (a standing world repeats its last)
        self.odom_stamps: set[float] = set()
        self._odom_after_s = float("inf")  # until the start is known
        self._commands_sent: deque[float] = deque()
        self._cmd_vel = advertise(interface.cmd_vel, Twist)
        self._cmd_joints = advertise(interface.cmd_joints, JointState)
        self._actions = advertise(ACTION_TOPIC, String, queue_size=100)
        # a simulated camera renders a frame asked for here at once, others at a capped
        # rate (server/ros/sim_node.py); a real camera streams, and nobody hears this
        self._frame_request = advertise(SIM_CAMERA_REQUEST, Empty, queue_size=1)
        self._subscribers = [
            subscribe(interface.odom, OdometryMsg, self._on_odom, queue_size=SENSOR_QUEUE),
            subscribe(interface.joint_states, JointState, self._on_joints,
                      queue_size=SENSOR_QUEUE),
            *(subscribe(name, PointCloud, self._on_sonar, callback_args=index,
                        queue_size=SENSOR_QUEUE)
              for index, name in enumerate(interface.sonars))]
        if record is not None:  # for the bag only: what rviz needs to replay the run
            self._subscribers += [
                subscribe(name, kind, self._on_recorded, callback_args=name,
                          queue_size=SENSOR_QUEUE)
                for name, kind in (("/tf", TFMessage), ("/tf_static", TFMessage),
                                   (interface.camera_info, CameraInfo))]
        self._camera: rospy.Subscriber | None = None  # only while an image is awaited
        self._await_robot()
        self._t0 = rospy.get_time()
        self._odom_after_s = self._t0
        self._next_tick_s = self._t0 + self.control_period_s
        self._origin = pose_of(self._odom)

    # ---------------------------------------------------------------- the callbacks

    def _on_odom(self, message: OdometryMsg) -> None:
        arrived, stamp = rospy.get_time(), message.header.stamp.to_sec()
        with self._lock:
            self._odom = message
            while self._commands_sent and self._commands_sent[0] <= stamp:
                self.command_latencies_s.append(arrived - self._commands_sent.popleft())
            if stamp > self._odom_after_s:
                self.odom_stamps.add(stamp)
            self._lock.notify_all()
        self._write(self.interface.odom, message, message.header.stamp)

    def _on_joints(self, message: JointState) -> None:
        positions = joint_positions_of(message, (self.interface.pan_joint,
                                                 self.interface.tilt_joint))
        if positions is not None:  # a joint_states message of other joints says nothing
            with self._lock:
                self._joints = positions
                self._lock.notify_all()
        self._write(self.interface.joint_states, message, message.header.stamp)

    def _on_sonar(self, message: PointCloud, index: int) -> None:
        stamp = message.header.stamp.to_sec() or rospy.get_time()  # a stamp, else arrival
        with self._lock:
            self._sonar[index] = (sonar_range_of(message), stamp)
            self._lock.notify_all()
        self._write(self.interface.sonars[index], message, message.header.stamp)

    def _on_recorded(self, message, topic: str) -> None:
        stamp = message.header.stamp if hasattr(message, "header") else None
        if stamp is None and message.transforms:
            stamp = message.transforms[0].header.stamp
        self._write(topic, message, stamp)

    def _on_image(self, message: Image) -> None:
        with self._lock:
            self._image = message
            self._lock.notify_all()

    def _write(self, topic: str, message, stamp) -> None:
        if self._record is not None:
            self._record(topic, message, stamp if stamp else rospy.Time.now())

    def _await_robot(self) -> None:
        """Odometry and the joints have spoken, and the driver listens to both commands
        (the sonars may be silent: nothing echoes; the camera, which a simulated world
        renders only once it runs, is awaited when an action first asks for an image).
        A sensor topic of another type on the master is a RosSetupError at once."""
        self._check_topic_types()
        give_up = time.monotonic() + self.silence_s
        with self._lock:
            while time.monotonic() < give_up:
                silent = self._silent_topics()
                if not silent:
                    return
                self._lock.wait(0.05)
        raise RobotLost(f"no robot on this ROS master after {self.silence_s:g} s: "
                        + "; ".join(self._silent_topics()))

    def _check_topic_types(self) -> None:
        """rospy drops a connection of the wrong type with a log line only, and the
        topic would look silent: name the mismatch instead."""
        wanted = {self.interface.odom: OdometryMsg, self.interface.joint_states: JointState,
                  self.interface.image: Image,
                  **dict.fromkeys(self.interface.sonars, PointCloud)}
        published = dict(rospy.get_published_topics())
        wrong = [f"{name} is {published[name]}, not {kind._type}"
                 for name, kind in wanted.items()
                 if name in published and published[name] != kind._type]
        if wrong:
            raise RosSetupError("a robot topic of another type on this ROS master: "
                                + "; ".join(wrong) + " (--ros-interface names other topics)")

    def _silent_topics(self) -> list[str]:
        topic = self.interface
        silent = [f"nothing on {name}" for name, value in (
            (topic.odom, self._odom), (topic.joint_states, self._joints)) if value is None]
        silent += [f"nobody subscribes to {name}" for name, publisher in (
            (topic.cmd_vel, self._cmd_vel), (topic.cmd_joints, self._cmd_joints))
            if publisher.get_num_connections() == 0]
        return silent

    # ---------------------------------------------------------------- commands

    def set_base_velocity(self, linear_mps: float, angular_radps: float) -> None:
        if not (math.isfinite(linear_mps) and math.isfinite(angular_radps)):
            raise ValueError(f"non-finite base velocity ({linear_mps}, {angular_radps})")
        if (linear_mps, angular_radps) != self._command:
            self._command = (linear_mps, angular_radps)
            self._send_velocity()

    def _send_velocity(self) -> None:
        message = twist_message(*self._command)
        with self._lock:
            self._commands_sent.append(rospy.get_time())
        self._cmd_vel.publish(message)
        self._write(self.interface.cmd_vel, message, None)

    def set_head(self, pan_deg: float, tilt_deg: float) -> None:
        pan = min(max(pan_deg, -HEAD_PAN_LIMIT_DEG), HEAD_PAN_LIMIT_DEG)
        tilt = min(max(tilt_deg, HEAD_TILT_MIN_DEG), HEAD_TILT_MAX_DEG)
        message = joint_message((self.interface.pan_joint, self.interface.tilt_joint),
                                (math.radians(pan), math.radians(tilt)), rospy.Time.now(),
                                (HEAD_SPEED_RADPS, HEAD_SPEED_RADPS))
        self._cmd_joints.publish(message)
        self._write(self.interface.cmd_joints, message, None)

    def begin_action(self, operator: str = "") -> None:
        """An action begins: its operator said on /qbo/action, for the bag's reader (a
        simulator draws the next action's motor gains on it, as --robot sim does)."""
        message = String(operator or "action")
        self._actions.publish(message)
        self._write(ACTION_TOPIC, message, None)

    def head_position(self) -> tuple[float, float]:
        with self._lock:
            pan, tilt = self._joints
        return math.degrees(pan), math.degrees(tilt)

    # ---------------------------------------------------------------- time

    def time_s(self) -> float:
        return rospy.get_time() - self._t0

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
        self._send_velocity()
        self.wall_s["waiting_for_robot_time"] += time.perf_counter() - started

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
        with self._lock:
            x, y, yaw = pose_of(self._odom)
        x0, y0, yaw0 = self._origin
        dx, dy = x - x0, y - y0
        c, s = math.cos(-yaw0), math.sin(-yaw0)
        return Odometry(c * dx - s * dy, s * dx + c * dy,
                        normalize_degrees(math.degrees(yaw - yaw0)))

    def reset_odometry(self) -> None:
        """Make the present pose the odometry origin (the start of a mission)."""
        with self._lock:
            self._origin = pose_of(self._odom)

    def sonar_ranges(self) -> tuple[float, float]:
        """The last echo of each sonar if it is at most no_echo_after_s old (ROS time),
        else SONAR_MAX_M: no echo, as a silent sonar means on the real robot."""
        now = rospy.get_time()
        with self._lock:
            readings = list(self._sonar)
        return tuple(SONAR_MAX_M if reading is None or now - reading[1] > self.no_echo_after_s
                     else reading[0] for reading in readings)

    def camera_image(self) -> np.ndarray:
        """The first image stamped at or after now (wall-time bound: `silence_s`).  The
        camera is subscribed to from the first image on, until `close`: a subscription
        made anew for each image left the simulated camera sending to the one closing
        (a frame lost, 0.2 s of wall time in half the looks, 4-7 s of robot time at 20x
        real time).  On a real robot that costs the stream's transport (its 30 frames a
        second are received, only the one asked for is used)."""
        started = time.perf_counter()
        asked = rospy.get_rostime()
        give_up = time.monotonic() + self.silence_s  # for the subscription and the image
        self._subscribe_camera()
        ask_at = time.monotonic()
        with self._lock:  # notified at each message of any sensor
            while self._image is None or self._image.header.stamp < asked:
                now = time.monotonic()
                if now > give_up:
                    raise RobotLost(f"no image on {self.interface.image} within "
                                    f"{self.silence_s:g} s")
                if now >= ask_at:  # again while none comes: a request can cross a
                    # subscription that has not reached the camera's node yet
                    self._frame_request.publish(Empty())
                    ask_at = now + FRAME_REASK_S
                self._lock.wait(ask_at - now)
            message = self._image
        self._write(self.interface.image, message, message.header.stamp)
        self.wall_s["camera"] += time.perf_counter() - started
        return image_of(message)

    def _subscribe_camera(self) -> None:
        """Subscribe to the image (once, until `close`) and wait until its publisher has
        connected: a simulated camera sends a frame only on request, to the connections
        it has, and one sent before the connection stood would be lost."""
        if self._camera is not None:
            return
        self._camera = subscribe(self.interface.image, Image, self._on_image, queue_size=1,
                                 buff_size=IMAGE_BUFF_BYTES)
        give_up = time.monotonic() + self.silence_s
        while self._camera.get_num_connections() == 0:
            if time.monotonic() > give_up:
                raise RobotLost(f"nobody publishes {self.interface.image} after "
                                f"{self.silence_s:g} s")
            time.sleep(0.002)

    def timing(self) -> dict:
        """How ROS time went for the record: ticks, late ticks, cmd_vel -> odom latency."""
        latencies = sorted(self.command_latencies_s)

        def quantile(q: float) -> float | None:
            return round(latencies[min(len(latencies) - 1, int(q * len(latencies)))], 4) \
                if latencies else None

        return {"ticks": self.ticks, "late_ticks": self.late_ticks,
                "odom_period_s": round(1.0 / self.interface.odom_hz, 4),
                "cmd_vel_to_odom_s": {"n": len(latencies), "p50": quantile(0.5),
                                      "p95": quantile(0.95),
                                      "max": round(latencies[-1], 4) if latencies else None}}

    # ---------------------------------------------------------------- the end

    def close(self) -> None:
        """Stop the base and leave the topics."""
        self._command = (0.0, 0.0)
        self._send_velocity()
        for subscriber in [*self._subscribers, *([self._camera] if self._camera else [])]:
            subscriber.unregister()
        self._camera = None
        for publisher in (self._cmd_vel, self._cmd_joints, self._actions, self._frame_request):
            publisher.unregister()
