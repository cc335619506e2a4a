"""What the simulated Q.bo node publishes, and when: its topics at the real robot's rates.

server/ros/node/sim_node.py owns the world and the body and calls these from its physics loop
(one thread: PyBullet is not thread-safe, and neither are the counters here).  Each
message is stamped with the ROS time the node gives; the rates come from the robot's
interface (server/ros/interface.py: /odom 15 Hz, /joint_states 6 Hz, the sonars 5 Hz,
the left eye 30 Hz), each due at the ticks in which one of its periods begins.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Callable

import rospy
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud
from std_msgs.msg import String
from tf2_msgs.msg import TFMessage

from server.ros.interface import (
    SIM_CONTACTS,
    SIM_GROUND_TRUTH,
    SIM_WORLD,
    WORLD_FRAME,
    RosInterface,
    advertise,
    box_fields,
    camera_info_message,
    image_message,
    joint_message,
    odometry_message,
    odometry_transform,
    sonar_message,
    transforms_message,
)
from server.ros.model import joint_rotation, joints, robot_description
from sim.qbo import SimQbo
from sim.robot import SONAR_MAX_M
from sim.world import World


class FrameRequests:
    """Who asked the camera for a frame: the controllers (/qbo_sim/camera_request, by
    caller id).  `ask` runs in a subscriber's callback thread, `take` and `viewers` in
    the physics loop's.  A controller stays subscribed to the image and gets its frames
    on request only: the capped stream is for the other subscribers (rviz, `rostopic
    hz`), the viewers."""

    def __init__(self):
        self._lock = threading.Lock()
        self._waiting: set[str] = set()
        self._askers: set[str] = set()  # every caller id that ever asked

    def ask(self, caller_id: str) -> None:
        with self._lock:
            self._waiting.add(caller_id)
            self._askers.add(caller_id)

    def take(self, subscribers: set[str]) -> bool:
        """The waiting askers among the image's `subscribers` are served by the next
        frame (and forgotten): True if there are any.  One whose subscription has not
        reached this node yet keeps waiting (a frame sent now would miss it)."""
        with self._lock:
            served = self._waiting & subscribers
            self._waiting -= served
        return bool(served)

    def viewers(self, subscribers: set[str]) -> set[str]:
        with self._lock:
            return subscribers - self._askers


class NodeTopics:
    """The node's publishers, the model on the parameter server, and what was sent."""

    def __init__(self, interface: RosInterface, tick_s: float, *, lockstep: bool,
                 viewer_fps: float):
        """`tick_s`: the robot time of one of the node's ticks; `viewer_fps`: frames per
        wall second for subscribers other than the controller."""
        self.interface = topic = interface
        self.lockstep = lockstep
        self.viewer_fps = viewer_fps
        # periods of a topic a tick spans: a lockstep tick (1/20 s) is 0.75 of /odom's
        # 15 Hz, which is then due at 3 ticks of 4, not at every tick (20 Hz)
        self._periods_a_tick = {name: hz * tick_s for name, hz in (
            ("odom", interface.odom_hz), ("sonar", interface.sonar_hz),
            ("joints", interface.joint_states_hz), ("camera", interface.camera_hz))}
        self._last_sent_wall = {"frame": -math.inf, "info": -math.inf}
        self.frame_requests = FrameRequests()
        # The small messages are written at once, in this thread.  rospy's queues hand
        # each to a writer thread and yield to it (time.sleep(0) in QueuedConnection.
        # write_data): in lockstep 1.9 ms a sonar request instead of 0.6; free-running, a
        # quarter of the node's wall time (cProfile: 2.3 of 9.9 s in experiment 1), and
        # `qbo run experiment1|2 --robot ros`, seeds 1-3, ran 14.3x real time instead of
        # 10.3x (medians of six runs each, alternated with the queued publishers, 2-core
        # Xeon, 2026-12-18).  The price: a subscriber that stops reading (a suspended
        # `rostopic echo`) holds the world once its socket's buffers are full, some
        # megabytes later.  The image keeps its queue: a slow viewer of the dearest
        # message must not hold the world
        at_once = {"queue_size": None}
        self._clock = advertise("/clock", Clock, **at_once)
        self._odom = advertise(topic.odom, Odometry, **at_once)
        self._joints = advertise(topic.joint_states, JointState, **at_once)
        self._sonars = [advertise(name, PointCloud, **at_once) for name in topic.sonars]
        self._camera = advertise(topic.image, Image, queue_size=1)
        self._camera_info = advertise(topic.camera_info, CameraInfo, queue_size=1)
        self._tf = advertise("/tf", TFMessage, **at_once)
        # the model and its joints' frames, as a robot's bring-up gives them (model.py)
        description = robot_description(interface)
        rospy.set_param("/robot_description", description)
        self._model = joints(description)
        self._head_joints = {j.name: j for j in self._model
                             if j.name in (topic.pan_joint, topic.tilt_joint)}
        self._tf_static = advertise("/tf_static", TFMessage, queue_size=1, latch=True)
        self._truth = advertise(SIM_GROUND_TRUTH, Odometry, **at_once)
        self._contacts = advertise(SIM_CONTACTS, String, queue_size=100)
        self._world = advertise(SIM_WORLD, String, queue_size=1, latch=True)
        self.restart(0.0)

    def restart(self, now_s: float) -> None:
        """A new world stands at ROS time `now_s`: nothing of it was sent yet."""
        self._contacts_sent = 0
        self._collisions_sent = 0
        self.images_sent = 0  # a lockstep controller counts them from its start
        # /odom messages of this world's stamps after its start (a standing world repeats
        # the last tick's, or gives one to a tick that published none), the last's stamp
        self.odoms = 0
        self.last_odom_s = now_s
        self._last_odometry = (0.0, 0.0, 0.0, now_s)

    def publish_static(self, stamp) -> None:
        """The fixed joints' transforms, once (latched)."""
        self._tf_static.publish(transforms_message(stamp, [
            (j.parent, j.child, j.xyz, joint_rotation(j))
            for j in self._model if j.kind == "fixed"]))

    def clock(self, stamp) -> None:
        self._clock.publish(Clock(clock=stamp))

    def sensors(self, robot: SimQbo, now_s: float, *, tick: int = 0,
                everything: bool = False, sonars: bool = True) -> None:
        """What is due at node tick `tick`, at ROS time `now_s` (`everything`: all but
        the camera, for a standing world; `sonars` False: no reading, which would draw
        noise)."""
        def due(name: str) -> bool:
            return everything or _period_begins(tick, self._periods_a_tick[name])

        topic = self.interface
        stamp = rospy.Time.from_sec(now_s)
        if due("odom"):
            odo = robot.odometry()
            x0, y0, yaw0, t0 = self._last_odometry
            yaw = math.radians(odo.heading_deg)
            dt = now_s - t0
            linear = math.dist((odo.x_m, odo.y_m), (x0, y0)) / dt if dt > 0 else 0.0
            angular = math.remainder(yaw - yaw0, 2 * math.pi) / dt if dt > 0 else 0.0
            self._last_odometry = (odo.x_m, odo.y_m, yaw, now_s)
            self._odom.publish(odometry_message(odo.x_m, odo.y_m, yaw, stamp, topic.odom_frame,
                                                topic.base_frame, linear, angular))
            if stamp.to_sec() > self.last_odom_s:
                self.odoms += 1
                self.last_odom_s = stamp.to_sec()
            self._tf.publish(odometry_transform(odo.x_m, odo.y_m, yaw, stamp, topic.odom_frame,
                                                topic.base_frame))
            x, y, true_yaw = robot.true_pose()
            self._truth.publish(odometry_message(x, y, math.radians(true_yaw), stamp,
                                                 WORLD_FRAME, topic.base_frame))
        if due("joints"):
            pan, tilt = (math.radians(a) for a in robot.head_position())
            self._joints.publish(joint_message((topic.pan_joint, topic.tilt_joint),
                                               (pan, tilt), stamp))
            self._tf.publish(transforms_message(stamp, [
                (joint.parent, joint.child, joint.xyz, joint_rotation(joint, angle))
                for joint, angle in ((self._head_joints[topic.pan_joint], pan),
                                     (self._head_joints[topic.tilt_joint], tilt))]))
        if sonars and due("sonar"):
            self.sonar_readings(robot.sonar_ranges(), stamp)
        if not everything and due("camera"):
            if self._frame_wanted():
                self.image(robot.camera_image(), stamp)
            elif self._camera_info.get_num_connections() and self._viewer_due("info"):
                # for the bag, `rostopic echo`
                self._camera_info.publish(camera_info_message(stamp, topic.camera_frame))

    def _frame_wanted(self) -> bool:
        """A frame at this camera tick: asked for by a controller, or due to the viewers
        by the wall-clock cap (in lockstep only by a lockstep request)."""
        if self.lockstep or self._camera.get_num_connections() == 0:
            return False
        subscribers = _subscribers(self._camera)
        if self.frame_requests.take(subscribers):
            self._last_sent_wall["frame"] = time.perf_counter()  # the viewers get it too
            return True
        return bool(self.frame_requests.viewers(subscribers)) and self._viewer_due("frame")

    def _viewer_due(self, what: str) -> bool:
        """`what` (a frame, camera_info alone) is due to its viewers: 1/viewer_fps wall
        seconds after the last one."""
        now = time.perf_counter()
        if now - self._last_sent_wall[what] >= 1.0 / self.viewer_fps:
            self._last_sent_wall[what] = now
            return True
        return False

    def sonar_readings(self, readings, stamp) -> None:
        """The two sonars' readings (m); silent without an echo, as the real driver's."""
        topic = self.interface
        frames = (topic.sonar_left_frame, topic.sonar_right_frame)
        for publisher, reading, frame in zip(self._sonars, readings, frames, strict=True):
            if reading < SONAR_MAX_M or not topic.sonars_silent_without_echo:
                publisher.publish(sonar_message(reading, stamp, frame))

    def image(self, image, stamp) -> None:
        """The frame and its camera_info, as image_transport's CameraPublisher pairs
        them (rviz's Camera display matches the two by stamp)."""
        frame = self.interface.camera_frame
        self._camera.publish(image_message(image, stamp, frame))
        self._camera_info.publish(camera_info_message(stamp, frame))
        self.images_sent += 1

    def contacts(self, robot: SimQbo, world: World,
                 ros_time: Callable[[float], float]) -> None:
        """The collisions and contacts begun since the last call, stamped in ROS time."""
        truth = robot.truth
        if len(truth.contacts) == self._contacts_sent \
                and len(truth.collisions) == self._collisions_sent:
            return
        record = {
            "collisions": [{"ros_time_s": ros_time(t), "with": world.body_name(body)}
                           for t, body in truth.collisions[self._collisions_sent:]],
            "contacts": [{"ros_time_s": ros_time(t), "part": part,
                          "with": world.body_name(body)}
                         for t, part, body in truth.contacts[self._contacts_sent:]]}
        self._contacts_sent, self._collisions_sent = len(truth.contacts), len(truth.collisions)
        self._contacts.publish(String(json.dumps(record)))

    def world(self, world: World) -> None:
        """The world's obstacles (latched), after each change."""
        obstacles = [{"name": world.body_name(body), "box": box_fields(box),
                      "placed": placed} for body, box, placed in world.obstacles]
        self._world.publish(String(json.dumps({"obstacles": obstacles})))


def _period_begins(tick: int, periods_a_tick: float) -> bool:
    """A topic's period begins in tick `tick` (tick 0 begins the first): so a topic is
    published at its own rate on average, whether or not its period is a whole number of
    ticks (the 1e-9 keeps 12 ticks of 1/12 period one whole period)."""
    return math.floor(tick * periods_a_tick + 1e-9) > math.floor((tick - 1) * periods_a_tick
                                                                 + 1e-9)


def _subscribers(publisher) -> set[str]:
    """The caller ids of a publisher's subscribers, as the node's getBusInfo (what
    `rosnode info` shows) reports them; rospy's Publisher has no public call for them."""
    return {endpoint for _id, endpoint, *_rest in publisher.impl.get_stats_info()}
