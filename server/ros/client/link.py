"""A robot's ROS topics, both ways: the commands published, the readings heard, the bag told.

Every robot over ROS (robot.py's free-running RosQbo, lockstep.py's LockstepQbo) is made
of one `RosLink`: it publishes /cmd_vel, /cmd_joints (the head clamped to its ranges) and
the action's operator, subscribes to /odom, /joint_states, the sonars and the camera (all
at construction, until `close`), keeps the latest of each, and writes whatever it sends
and hears to the run's rosbag (client/bag.py) when it has one.
"""

from __future__ import annotations

import contextlib
import json
import math
import struct
import threading
import time
from collections import deque
from collections.abc import Callable

import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry as OdometryMsg
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud
from std_msgs.msg import Empty, String
from tf2_msgs.msg import TFMessage

from server.ros.client.bag import Raw
from server.ros.errors import RobotLost, RosSetupError
from server.ros.interface import (
    ACTION_TOPIC,
    SIM_CAMERA_REQUEST,
    SIM_PUBLISHED,
    RosInterface,
    advertise,
    joint_message,
    joint_positions_of,
    pose_of,
    sonar_range_of,
    subscribe,
    twist_message,
)
from sim.errors import RecordError
from sim.robot import HEAD_SPEED_RADPS, clamp_head

Record = Callable[[str, object, rospy.Time], None]  # (topic, message, time): the bag
IMAGE_BUFF_BYTES = 2 ** 24  # rospy's receive buffer: several 320x240 rgb8 images
# messages a sensor subscription holds while its callback (the bag's writer) is busy:
# rospy drops the oldest beyond it.  At 10 (its usual size) the server lost 36 of 2,700
# /odom beside two CPU burners (`qbo bench --part ros-loaded`); 1,000 /odom are a minute
# of robot time and under 1 MB
SENSOR_QUEUE = 1000


class RosLink:
    """The topics of one robot, for one mission.

    Lifecycle: construction advertises and subscribes, then waits until odometry and the
    joints have spoken and the driver listens to both commands (once); the sends and reads
    any number of times; `close()` stops the base and leaves every topic (once)."""

    def __init__(self, interface: RosInterface, *, record: Record | None = None,
                 silence_s: float = 10.0, commanded: bool = True):
        """`silence_s`: wall seconds a topic may stay silent before the robot is lost;
        `commanded`: the robot obeys /cmd_vel and /cmd_joints, so someone must listen to
        them (a lockstep node takes its commands in its requests instead)."""
        self.interface = interface
        self.silence_s = silence_s
        self.commanded = commanded
        self._record = record
        self.lock = threading.Condition()  # notified at each message of any sensor
        self.odom: OdometryMsg | None = None
        self.joints: tuple[float, float] | None = None  # pan, tilt in radians
        self.sonars: list[tuple[float, float] | None] = [None, None]  # (range m, stamp s)
        self.image: Image | None = None
        self.images_received = 0
        self.record_error: RecordError | None = None  # a bag write that failed
        self.command = (0.0, 0.0)  # the base's, held until changed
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
        self.actions = advertise(ACTION_TOPIC, String, queue_size=100)
        # a simulated camera renders a frame asked for here at once, others at a capped
        # rate (server/ros/node/topics.py); a real camera streams, and nobody hears this
        self._frame_request = advertise(SIM_CAMERA_REQUEST, Empty, queue_size=1)
        self._subscribers = [
            subscribe(interface.odom, OdometryMsg, self._on_odom, queue_size=SENSOR_QUEUE),
            subscribe(interface.joint_states, JointState, self._on_joints,
                      queue_size=SENSOR_QUEUE),
            *(subscribe(name, PointCloud, self._on_sonar, callback_args=index,
                        queue_size=SENSOR_QUEUE)
              for index, name in enumerate(interface.sonars))]
        if record is not None:  # for the bag only: what rviz needs to replay the run
            self.record_topics([("/tf", TFMessage), ("/tf_static", TFMessage),
                                (interface.camera_info, CameraInfo)])
        self._await_robot()
        # the camera too, now: rospy registers a topic with the master in the caller's
        # thread and retries for ever, so one made mid-run (at the first look) hung the
        # run whose master had gone; its connection is awaited at the first image
        self._camera = subscribe(interface.image, Image, self._on_image, queue_size=1,
                                 buff_size=IMAGE_BUFF_BYTES)
        self._camera_connected = False
        self.started_s = rospy.get_time()  # ROS time when the robot was there
        self._odom_after_s = self.started_s

    # ---------------------------------------------------------------- heard

    def _on_odom(self, message: OdometryMsg) -> None:
        arrived, stamp = rospy.get_time(), message.header.stamp.to_sec()
        with self.lock:
            self.odom = message
            while self._commands_sent and self._commands_sent[0] <= stamp:
                self.command_latencies_s.append(arrived - self._commands_sent.popleft())
            if stamp > self._odom_after_s:
                self.odom_stamps.add(stamp)
            self.lock.notify_all()
        self.write(self.interface.odom, message, message.header.stamp)

    def _on_joints(self, message: JointState) -> None:
        positions = joint_positions_of(message, (self.interface.pan_joint,
                                                 self.interface.tilt_joint))
        if positions is not None:  # a joint_states message of other joints says nothing
            with self.lock:
                self.joints = positions
                self.lock.notify_all()
        self.write(self.interface.joint_states, message, message.header.stamp)

    def _on_sonar(self, message: PointCloud, index: int) -> None:
        stamp = message.header.stamp.to_sec() or rospy.get_time()  # a stamp, else arrival
        with self.lock:
            self.sonars[index] = (sonar_range_of(message), stamp)
            self.lock.notify_all()
        self.write(self.interface.sonars[index], message, message.header.stamp)

    def _on_image(self, message: Image) -> None:
        with self.lock:
            self.image = message
            self.images_received += 1
            self.lock.notify_all()

    def _on_recorded(self, message: rospy.AnyMsg, topic_kind: tuple[str, type]) -> None:
        topic, kind = topic_kind
        # /tf_static is latched: stamped when the node started, maybe minutes before this
        # mission, it goes into the bag when it is heard (as `rosbag record` writes it),
        # or the bag would seem to begin then (`rosbag info`: 4:30 for a 75 s run)
        stamp = None if topic == "/tf_static" else stamp_of(kind, message._buff)
        self.write(topic, Raw(kind, message._buff), stamp)

    def record_topics(self, topics: list[tuple[str, type]]) -> None:
        """Subscribe to `topics` (name, type) for the bag alone: their bytes, unread."""
        self._subscribers += [subscribe(name, rospy.AnyMsg, self._on_recorded,
                                        callback_args=(name, kind), queue_size=SENSOR_QUEUE)
                              for name, kind in topics]

    def write(self, topic: str, message, stamp) -> None:
        """To the bag, if the run has one; stamped now when the message has no stamp.  A
        bag that cannot be written (a full disk) is kept in `record_error`, for the
        robot's next tick or reading to raise in the main thread (a callback's thread
        would only log it), and the bag is written no more."""
        if self._record is not None and self.record_error is None:
            try:
                self._record(topic, message, stamp if stamp else rospy.Time.now())
            except RecordError as error:
                self.record_error = error

    def check_record(self) -> None:
        """Raise the bag's RecordError, if a write failed: the run ends at once."""
        if self.record_error is not None:
            raise self.record_error

    def pose(self) -> tuple[float, float, float]:
        """The last /odom's pose: x m, y m, yaw rad."""
        with self.lock:
            return pose_of(self.odom)

    # ---------------------------------------------------------------- sent

    def send_velocity(self, command: tuple[float, float] | None = None) -> None:
        """Publish the base's command (`command`, which holds from now; None: the held
        one again, as a base driver's watchdog wants it every control period)."""
        if command is not None:
            linear, angular = command
            if not (math.isfinite(linear) and math.isfinite(angular)):
                raise ValueError(f"non-finite base velocity ({linear}, {angular})")
            self.command = command
        message = twist_message(*self.command)
        with self.lock:
            self._commands_sent.append(rospy.get_time())
        self._cmd_vel.publish(message)
        self.write(self.interface.cmd_vel, message, None)

    def send_head(self, pan_deg: float, tilt_deg: float) -> None:
        """Publish a head target, clamped to the joints' ranges, at the servos' speed."""
        pan, tilt = clamp_head(pan_deg, tilt_deg)
        message = joint_message((self.interface.pan_joint, self.interface.tilt_joint),
                                (math.radians(pan), math.radians(tilt)), rospy.Time.now(),
                                (HEAD_SPEED_RADPS, HEAD_SPEED_RADPS))
        self._cmd_joints.publish(message)
        self.write(self.interface.cmd_joints, message, None)

    def say_action(self, operator: str) -> None:
        """An action begins: its operator on /qbo/action, for the bag's reader (a
        simulator draws the next action's motor gains on it, as --robot sim does)."""
        message = String(operator or "action")
        self.actions.publish(message)
        self.write(ACTION_TOPIC, message, None)

    def _stop_base(self) -> None:
        with contextlib.suppress(rospy.ROSException, rospy.ServiceException, OSError):
            _stop_base_service()

    def ask_frame(self) -> None:
        self._frame_request.publish(Empty())

    # ---------------------------------------------------------------- the camera

    def subscribe_camera(self) -> None:
        """Wait (once) until the image's publisher has connected to the subscription the
        link holds until `close`: a simulated camera sends a frame only on request, to the
        connections it has, and one sent before the connection stood would be lost.  A
        subscription made anew for each image left the simulated camera sending to the one
        closing (a frame lost, 0.2 s of wall time in half the looks)."""
        if self._camera_connected:
            return
        give_up = time.monotonic() + self.silence_s
        while self._camera.get_num_connections() == 0:
            if time.monotonic() > give_up:
                raise RobotLost(f"nobody publishes {self.interface.image} after "
                                f"{self.silence_s:g} s")
            time.sleep(0.002)
        self._camera_connected = True

    def await_image(self, arrived: Callable[[], bool], *, again_every_s: float | None = None
                    ) -> Image:
        """The image once `arrived()` holds (checked under the lock at each message), at
        most `silence_s` wall seconds; asking for a frame every `again_every_s` seconds
        meanwhile (None: never).  It goes to the bag."""
        give_up = time.monotonic() + self.silence_s
        ask_at = time.monotonic() if again_every_s is not None else math.inf
        with self.lock:
            while not arrived():
                now = time.monotonic()
                if now > give_up:
                    raise RobotLost(f"no image on {self.interface.image} within "
                                    f"{self.silence_s:g} s")
                if now >= ask_at:  # again while none comes: a request can cross a
                    # subscription that has not reached the camera's node yet
                    self.ask_frame()
                    ask_at = now + again_every_s
                self.lock.wait(min(ask_at, give_up) - now)
            message = self.image
        self.write(self.interface.image, message, message.header.stamp)
        return message

    # ---------------------------------------------------------------- set-up and end

    def _await_robot(self) -> None:
        """Odometry and the joints have spoken, and the driver listens to both commands
        if it takes them from topics (the sonars may be silent: nothing echoes; the
        camera, which a simulated world renders only once it runs, is awaited at the
        first image).  A sensor topic of another type on the master is a RosSetupError
        at once."""
        self._check_topic_types()
        give_up = time.monotonic() + self.silence_s
        with self.lock:
            while time.monotonic() < give_up:
                if not self._silent_topics():
                    return
                self.lock.wait(0.05)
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
            (topic.odom, self.odom), (topic.joint_states, self.joints)) if value is None]
        if self.commanded:
            silent += [f"nobody subscribes to {name}" for name, publisher in (
                (topic.cmd_vel, self._cmd_vel), (topic.cmd_joints, self._cmd_joints))
                if publisher.get_num_connections() == 0]
        return silent

    def close(self) -> None:
        """Stop the base (a zero /cmd_vel, and the driver's stop_base where it is
        offered: base_controller.cpp's, the simulated node's) and leave the topics."""
        self.send_velocity((0.0, 0.0))
        self._stop_base()
        for subscriber in [*self._subscribers, self._camera]:
            subscriber.unregister()
        for publisher in (self._cmd_vel, self._cmd_joints, self.actions, self._frame_request):
            publisher.unregister()


STOP_BASE = "stop_base"  # the real base's service (std_srvs/Empty), and the node's
STOP_BASE_WAIT_S = 0.5  # wall seconds to find it; a robot without it is stopped by /cmd_vel


def _stop_base_service() -> None:
    from std_srvs.srv import Empty as EmptyService

    rospy.wait_for_service(STOP_BASE, timeout=STOP_BASE_WAIT_S)
    rospy.ServiceProxy(STOP_BASE, EmptyService)()


def stamp_of(kind: type, data: bytes) -> rospy.Time | None:
    """The stamp of a serialized message of `kind`: its header's, or for a TFMessage its
    first transform's; None for one without.  ROS 1 serializes a Header first as seq,
    secs, nsecs (little-endian uint32), and an array after its uint32 length."""
    if kind is TFMessage:
        offset = 8 if len(data) >= 20 and struct.unpack_from("<I", data)[0] > 0 else None
    else:
        offset = 4 if kind.__slots__[:1] == ["header"] and len(data) >= 12 else None
    if offset is None:
        return None
    return rospy.Time(*struct.unpack_from("<II", data, offset))


def odom_delivery(link: RosLink, within_s: float = 5.0) -> dict:
    """How many /odom messages a simulated node's ticks published and how many of them
    this link heard (and so wrote to the bag): asked of the node (/qbo_sim/published),
    then the ones still on the way awaited (at most `within_s` wall seconds)."""
    from std_srvs.srv import Trigger

    try:
        rospy.wait_for_service(SIM_PUBLISHED, timeout=within_s)
        said = json.loads(rospy.ServiceProxy(SIM_PUBLISHED, Trigger)().message)
    except (rospy.ROSException, rospy.ServiceException) as exc:
        return {"published": None, "heard": len(link.odom_stamps), "error": str(exc)}

    def heard() -> int:  # a free-running node publishes on: up to the count's last
        return sum(stamp <= said["last_stamp_s"] for stamp in list(link.odom_stamps))

    give_up = time.monotonic() + within_s
    while heard() < said["odom"] and time.monotonic() < give_up:
        time.sleep(0.01)
    return {"published": said["odom"], "heard": heard()}
