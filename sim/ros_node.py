"""The simulated Q.bo as a ROS 1 node: sim/qbo.py's body behind the real robot's topics.

    python -m sim.ros_node --parent PID [--interface FILE] [--start-time S]
                           [--real-time-factor X]  < scenario.toml
    qbo sim-node SCENARIO [--real-time-factor X] [REMAPPINGS]   # on its own, time running
    roslaunch qbo_prolog qbo_sim.launch scenario:=experiment1    # the same, by roslaunch

server/ros/session.py starts it for a `--robot ros` run, with the scenario on standard
input.  On its own it runs until stopped: /clock all along, `/use_sim_time` set on the
master, the last /cmd_vel kept (as the real base does) and its `stop_base` service.

It obeys /cmd_vel and /cmd_joints and publishes what a Q.bo publishes, at its rates
(sim/ros_interface.py: /odom 15 Hz, /joint_states 6 Hz, the sonars 5 Hz when they hear
an echo, the left eye 30 Hz; /tf, /tf_static, camera_info, /robot_description),
stamped in robot time, and /clock, which every node started with /use_sim_time follows.

Time: the world starts paused (as Gazebo's `-u`), publishing its sensors every few wall
milliseconds at a standing clock so that a controller can connect, and runs from the first
message on /qbo_sim/unpause.  Then it steps physics in ticks of 1/60 s robot time, as fast
as it can (or at most `--real-time-factor` times real time): a controller that is slow
sees the robot move on, as on a real one.  The camera is rendered only while someone
subscribes to it (as lazy ROS camera drivers do): a render costs some 12 ms of wall time,
so at 15x real time every frame of a 30 fps camera would halve the simulation's speed.  A
frame the controller asks for (/qbo_sim/camera_request) is rendered at the next camera
tick; other subscribers (rviz, image_view, `rostopic hz`) get at most `~viewer_fps`
frames per wall second (a private parameter, default 5), shared by all of them, each
stamped with the robot time it shows.

Lockstep (`--lockstep`, as CARLA's synchronous mode): the world stands until the
controller asks, on /qbo_sim/lockstep/request, for one control tick (1/20 s), a sonar
reading, an image or the odometry's reset, each with the commands that hold from then on;
the node does it, publishes what it sensed on the robot's topics and replies on
/qbo_sim/lockstep/reply with the readings as exact numbers.  The body ticks at the
control period and draws its noise at the same calls as `--robot sim`'s, so a run over
ROS makes the same decisions as one in the server's own process.

Its services: `stop_base` (the real base's), `/qbo_sim/reset_world` (std_srvs/Empty, as
Gazebo's: the scenario's world anew, paused, ROS time going on; `qbo serve --robot ros`
calls it before each mission but the first) and `/qbo_sim/published` (std_srvs/Trigger:
how many /odom messages its ticks published, for the server to check it heard them all).

Also, for scoring only (a real robot has none of these): the true pose on
/qbo_sim/ground_truth, the contacts that begin on /qbo_sim/contacts, the obstacles on the
latched /qbo_sim/world, and the scenario's events' obstacles taken on
/qbo_sim/place_obstacle.  A message on /qbo/action draws the next action's motor gains and
floor friction, as `--robot sim` draws them per action.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import queue
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import rosgraph
import rospy
from geometry_msgs.msg import Twist
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud
from std_msgs.msg import Empty, String
from std_srvs.srv import Empty as EmptyService
from std_srvs.srv import EmptyResponse, Trigger, TriggerResponse
from tf2_msgs.msg import TFMessage

from sim.disturbances import Disturbances
from sim.lifetime import end_with_parent
from sim.qbo import CONTROL_PERIOD_S, SimQbo
from sim.robot import SONAR_MAX_M
from sim.ros_interface import (
    ACTION_TOPIC,
    SIM_CAMERA_REQUEST,
    SIM_CONTACTS,
    SIM_GROUND_TRUTH,
    SIM_LOCKSTEP_REPLY,
    SIM_LOCKSTEP_REQUEST,
    SIM_PLACE_OBSTACLE,
    SIM_PUBLISHED,
    SIM_RESET_WORLD,
    SIM_UNPAUSE,
    SIM_WORLD,
    WORLD_FRAME,
    RosInterface,
    advertise,
    box_fields,
    box_from,
    camera_info_message,
    image_message,
    joint_message,
    joint_positions_of,
    load_interface,
    odometry_message,
    odometry_transform,
    sonar_message,
    subscribe,
    transforms_message,
)
from sim.ros_model import joint_rotation, joints, robot_description
from sim.scenario import load_scenario, parse_scenario
from sim.world import World

NODE_TICK_S = 1.0 / 60.0  # robot time a tick: 4 physics steps; 15, 5 and 30 Hz divide it
SETTLE_S = 5 * CONTROL_PERIOD_S  # on the floor before the odometry starts, as --robot sim
PAUSED_PERIOD_S = 0.02  # wall seconds between the sensors' messages while paused
# frames per wall second for subscribers other than the controller: each costs the node
# some 12 ms to render and more to send (230 kB), and the viewer as much to take in on a
# machine of two cores; at 10 a `rostopic hz` held experiment 1 to 0.62-0.81 of its
# speed without (`qbo bench --part ros-viewer`), so 5
VIEWER_FPS = 5.0
RESET_WITHIN_S = 30.0  # wall seconds a reset_world call waits for the new world
READY = "qbo_sim: ready"  # the line on stdout once the node publishes


@dataclass
class Commands:
    """What the callbacks received, taken by the physics loop once a tick."""

    velocity: tuple[float, float] = (0.0, 0.0)
    head_deg: tuple[float, float] | None = None
    new_action: bool = False
    placements: list = field(default_factory=list)  # boxes to add to the world
    unpaused: bool = False
    frame_asked: bool = False  # the controller wants the next frame


class SimQboNode:
    """Owns the world, the body and the node's topics; `spin()` runs it until shutdown."""

    def __init__(self, scenario, interface: RosInterface, start_time_s: float,
                 real_time_factor: float | None, *, lockstep: bool = False):
        """`lockstep`: the world moves only when the controller asks (the module's
        docstring); it ticks at the control period, and the controller settles it."""
        self.interface = interface
        self.scenario = scenario
        self.start_time_s = start_time_s
        self.real_time_factor = real_time_factor
        self.lockstep = lockstep
        self.tick_s = CONTROL_PERIOD_S if lockstep else NODE_TICK_S
        self._lock = threading.Lock()
        self._reset_asked = threading.Event()
        self._reset_done = threading.Event()
        self._build()
        self._every = {name: max(1, round(1.0 / (hz * self.tick_s))) for name, hz in (
            ("odom", interface.odom_hz), ("sonar", interface.sonar_hz),
            ("joints", interface.joint_states_hz), ("camera", interface.camera_hz))}
        self.viewer_fps = float(rospy.get_param("~viewer_fps", VIEWER_FPS))
        self._last_sent_wall = {"frame": -math.inf, "info": -math.inf}
        topic = interface
        # in lockstep the small messages are written at once, in this thread (rospy's
        # queues hand each to a thread of its own: 1.9 ms a sonar request instead of
        # 0.6); the world waits for the controller anyway.  The image keeps its queue: a
        # slow viewer must not hold the world
        at_once = {"queue_size": None} if lockstep else {}
        self.clock = advertise("/clock", Clock, **at_once)
        self.odom = advertise(topic.odom, Odometry, **at_once)
        self.joints = advertise(topic.joint_states, JointState, **at_once)
        self.sonars = [advertise(name, PointCloud, **at_once) for name in topic.sonars]
        self.camera = advertise(topic.image, Image, queue_size=1)
        self.camera_info = advertise(topic.camera_info, CameraInfo, queue_size=1)
        self.tf = advertise("/tf", TFMessage, **(at_once or {"queue_size": 100}))
        # the model and its joints' frames, as a robot's bring-up gives them (sim/ros_model.py)
        description = robot_description(interface)
        rospy.set_param("/robot_description", description)
        model = joints(description)
        self._head_joints = {j.name: j for j in model if j.name in (topic.pan_joint,
                                                                  topic.tilt_joint)}
        self.tf_static = advertise("/tf_static", TFMessage, queue_size=1, latch=True)
        self.tf_static.publish(transforms_message(self._stamp(), [
            (j.parent, j.child, j.xyz, joint_rotation(j)) for j in model if j.kind == "fixed"]))
        self.truth = advertise(SIM_GROUND_TRUTH, Odometry, **at_once)
        self.contacts = advertise(SIM_CONTACTS, String, queue_size=100)
        self.world_topic = advertise(SIM_WORLD, String, queue_size=1, latch=True)
        subscribe(topic.cmd_vel, Twist, self._on_cmd_vel)
        subscribe(topic.cmd_joints, JointState, self._on_cmd_joints)
        if lockstep:  # the requests carry the commands, the action's beginning too
            self._requests: queue.Queue[str] = queue.Queue()
            self.replies = advertise(SIM_LOCKSTEP_REPLY, String, queue_size=None)
            subscribe(SIM_LOCKSTEP_REQUEST, String,
                      lambda message: self._requests.put(message.data), queue_size=100)
        else:
            subscribe(ACTION_TOPIC, String, self._on_action, queue_size=100)
        subscribe(SIM_PLACE_OBSTACLE, String, self._on_place)
        subscribe(SIM_UNPAUSE, Empty, self._on_unpause, queue_size=1)
        subscribe(SIM_CAMERA_REQUEST, Empty, self._on_frame_asked, queue_size=1)
        self.reset_world = rospy.Service(SIM_RESET_WORLD, EmptyService, self._on_reset_world)
        self.published = rospy.Service(SIM_PUBLISHED, Trigger, lambda _request: TriggerResponse(
            success=True, message=json.dumps({"odom": self._tick_odoms,
                                              "last_stamp_s": self._last_tick_odom_s})))
        # base_controller.cpp's service: the base stops (and keeps the last /cmd_vel,
        # zero now, until the next: the real node has no command timeout either)
        self.stop_base = rospy.Service("stop_base", EmptyService, self._on_stop_base)
        self._publish_world()

    def _build(self) -> None:
        """The scenario's world and body as at the start, paused; ROS time goes on from
        where it stood (a clock never runs back)."""
        scenario = self.scenario
        self.world = World(scenario)
        self.robot = SimQbo(self.world, scenario.robot,
                            Disturbances(scenario.seed, scenario.noise_scale), tick_s=self.tick_s)
        if not self.lockstep:  # in lockstep the controller settles it, as --robot sim does
            for _ in range(round(SETTLE_S / NODE_TICK_S)):
                self.robot.tick()
            self.robot.reset_odometry()  # a Q.bo's /odom starts at 0 where its driver starts
        self.settled_s = self.robot.time_s()
        with self._lock:
            self._commands = Commands()
        self._contacts_sent = 0
        self._collisions_sent = 0
        self._replied = (0, 0)  # collisions, contacts already in a lockstep reply
        self._ticks = 0
        self._images_sent = 0  # a lockstep controller counts them from its start
        self._tick_odoms = 0  # /odom messages of ticks (not of a standing world's repeats)
        self._last_tick_odom_s = 0.0  # the last one's stamp
        self._last_odometry = (0.0, 0.0, 0.0, self.now_s())

    def _reset_if_asked(self) -> bool:
        """In the physics loop's thread (PyBullet is not thread-safe): a new world if
        `reset_world` was called; True when it was."""
        if not self._reset_asked.is_set():
            return False
        self._reset_asked.clear()
        time_went_on_to = self.now_s() + self.tick_s
        self.world.close()
        self.start_time_s = time_went_on_to
        self._build()
        self._publish_world()
        self._reset_done.set()
        return True

    # ---------------------------------------------------------------- callbacks

    def _on_reset_world(self, _request) -> EmptyResponse:
        """Gazebo's reset_world: the scenario's world anew, paused until the next
        unpause (a lockstep world until the next request); returns once it stands."""
        self._reset_done.clear()
        self._reset_asked.set()
        if not self._reset_done.wait(RESET_WITHIN_S):
            raise rospy.ServiceException(f"the world was not rebuilt within {RESET_WITHIN_S} s")
        return EmptyResponse()

    def _on_cmd_vel(self, message) -> None:
        with self._lock:
            self._commands.velocity = (message.linear.x, message.angular.z)

    def _on_stop_base(self, _request) -> EmptyResponse:
        with self._lock:
            self._commands.velocity = (0.0, 0.0)
        return EmptyResponse()

    def _on_cmd_joints(self, message) -> None:
        positions = joint_positions_of(message, (self.interface.pan_joint,
                                                 self.interface.tilt_joint))
        if positions is not None:
            with self._lock:
                self._commands.head_deg = tuple(math.degrees(a) for a in positions)

    def _on_action(self, _message) -> None:
        with self._lock:
            self._commands.new_action = True

    def _on_place(self, message) -> None:
        with self._lock:
            self._commands.placements.append(box_from(json.loads(message.data)))

    def _on_unpause(self, _message) -> None:
        self.unpause()

    def _on_frame_asked(self, _message) -> None:
        with self._lock:
            self._commands.frame_asked = True

    def unpause(self) -> None:
        with self._lock:
            self._commands.unpaused = True

    def _unpaused(self) -> bool:
        with self._lock:
            return self._commands.unpaused

    def _take_commands(self) -> Commands:
        with self._lock:
            taken, self._commands = self._commands, Commands(
                velocity=self._commands.velocity, unpaused=self._commands.unpaused,
                frame_asked=self._commands.frame_asked)  # until a frame is sent
        return taken

    # ---------------------------------------------------------------- time

    def now_s(self) -> float:
        """ROS time: the start time plus the robot time since the odometry started."""
        return self._ros_time(self.robot.time_s())

    def _ros_time(self, robot_time_s: float) -> float:
        return self.start_time_s + robot_time_s - self.settled_s

    def spin(self, stop: threading.Event) -> None:
        """Publish while paused, then step and publish, until `stop` is set; a reset
        makes a new world, paused again."""
        if self.lockstep:
            self._spin_lockstep(stop)
            return
        while not stop.is_set() and not rospy.is_shutdown():
            self._spin_once(stop)

    def _spin_once(self, stop: threading.Event) -> None:
        """One world's run: paused until unpaused, then free until a reset or the end."""
        while not stop.is_set() and not rospy.is_shutdown() and not self._unpaused():
            if self._reset_if_asked():
                continue
            self._publish_clock()
            self._publish_sensors(everything=True)
            time.sleep(PAUSED_PERIOD_S)
        started_wall, started_s = time.perf_counter(), self.now_s()
        tick = 0
        while not stop.is_set() and not rospy.is_shutdown():
            if self._reset_if_asked():
                return
            self._step(self._take_commands())
            tick += 1
            self._publish_clock()
            self._publish_sensors(tick=tick)
            self._publish_contacts()
            if self.real_time_factor is not None:
                ahead = (self.now_s() - started_s) / self.real_time_factor \
                    - (time.perf_counter() - started_wall)
                if ahead > 0:
                    time.sleep(ahead)

    def _step(self, commands: Commands) -> None:
        if commands.new_action:
            self.robot.begin_action()
        self._place(commands.placements)
        self.robot.set_base_velocity(*commands.velocity)
        if commands.head_deg is not None:
            self.robot.set_head(*commands.head_deg)
        self.robot.tick()

    def _place(self, boxes: list) -> None:
        for box in boxes:
            self.world.add_obstacle(box, placed=True)
            self._publish_world()

    # ---------------------------------------------------------------- lockstep

    def _spin_lockstep(self, stop: threading.Event) -> None:
        """Serve the controller's requests one by one; between them, place what was
        sent to be placed and publish the standing world's clock and sensors (no sonar:
        a reading draws its noise, and only the controller's requests may)."""
        while not stop.is_set() and not rospy.is_shutdown():
            self._reset_if_asked()
            self._place(self._take_commands().placements)
            try:
                request = self._requests.get(timeout=PAUSED_PERIOD_S)
            except queue.Empty:
                self._publish_clock()
                self._publish_sensors(everything=True, sonars=False)
                continue
            self.replies.publish(String(json.dumps(self._serve(request))))

    def _serve(self, text: str) -> dict:
        """One request: {"seq", "do": tick|sonar|image|reset_odometry|sense, "velocity":
        [m/s, rad/s], "head": [pan deg, tilt deg] or null, "begin_action": bool}; the
        reply: {"seq", "time_s", "odometry": [x m, y m, heading deg], "head": [pan, tilt
        deg], "truth": [x m, y m, yaw deg], "path_length_m", "collisions", "contacts"
        (those begun since the last reply, robot time), "sonar" or "images" (the count
        published so far) for those requests}, or {"seq", "error"} for a bad one."""
        try:
            request = json.loads(text)
            seq, do = request["seq"], request["do"]
            velocity, head = request["velocity"], request.get("head")
        except (ValueError, KeyError, TypeError) as exc:
            return {"seq": None, "error": f"not a lockstep request ({exc}): {text[:200]}"}
        if do not in ("tick", "sonar", "image", "reset_odometry", "sense"):
            return {"seq": seq, "error": f"no such lockstep request: {do!r}"}
        robot = self.robot
        robot.set_base_velocity(*velocity)
        if head is not None:
            robot.set_head(*head)
        if request.get("begin_action"):
            robot.begin_action()
        reply: dict = {"seq": seq}
        if do == "tick":
            robot.tick()
            self._ticks += 1
            self._publish_clock()
            self._publish_sensors(tick=self._ticks, sonars=False)
            self._publish_contacts()
        elif do == "sonar":
            reply["sonar"] = list(robot.sonar_ranges())
            self._publish_sonars(reply["sonar"], self._stamp())
        elif do == "image":
            self._publish_image(robot.camera_image(), self._stamp())
            reply["images"] = self._images_sent
        elif do == "reset_odometry":
            robot.reset_odometry()
        odo = robot.odometry()
        collisions, contacts = self._replied
        self._replied = (len(robot.collisions), len(robot.contacts))
        reply.update(
            time_s=robot.time_s(), odometry=[odo.x_m, odo.y_m, odo.heading_deg],
            head=list(robot.head_position()), truth=list(robot.true_pose()),
            path_length_m=robot.path_length_m,
            collisions=[[t, self.world.body_name(body)]
                        for t, body in robot.collisions[collisions:]],
            contacts=[[t, part, self.world.body_name(body)]
                      for t, part, body in robot.contacts[contacts:]])
        return reply

    # ---------------------------------------------------------------- publishing

    def _stamp(self):
        return rospy.Time.from_sec(self.now_s())

    def _publish_clock(self) -> None:
        self.clock.publish(Clock(clock=self._stamp()))

    def _publish_sensors(self, tick: int = 0, everything: bool = False,
                         sonars: bool = True) -> None:
        def due(name: str) -> bool:
            return everything or tick % self._every[name] == 0

        stamp = self._stamp()
        topic = self.interface
        if due("odom"):
            odo = self.robot.odometry()
            x0, y0, yaw0, t0 = self._last_odometry
            yaw = math.radians(odo.heading_deg)
            dt = self.now_s() - t0
            linear = math.dist((odo.x_m, odo.y_m), (x0, y0)) / dt if dt > 0 else 0.0
            angular = math.remainder(yaw - yaw0, 2 * math.pi) / dt if dt > 0 else 0.0
            self._last_odometry = (odo.x_m, odo.y_m, yaw, self.now_s())
            self.odom.publish(odometry_message(odo.x_m, odo.y_m, yaw, stamp, topic.odom_frame,
                                               topic.base_frame, linear, angular))
            if not everything:
                self._tick_odoms += 1
                self._last_tick_odom_s = stamp.to_sec()
            self.tf.publish(odometry_transform(odo.x_m, odo.y_m, yaw, stamp, topic.odom_frame,
                                               topic.base_frame))
            x, y, true_yaw = self.robot.true_pose()
            self.truth.publish(odometry_message(x, y, math.radians(true_yaw), stamp,
                                                WORLD_FRAME, topic.base_frame))
        if due("joints"):
            pan, tilt = (math.radians(a) for a in self.robot.head_position())
            self.joints.publish(joint_message((topic.pan_joint, topic.tilt_joint), (pan, tilt),
                                              stamp))
            self.tf.publish(transforms_message(stamp, [
                (joint.parent, joint.child, joint.xyz, joint_rotation(joint, angle))
                for joint, angle in ((self._head_joints[topic.pan_joint], pan),
                                     (self._head_joints[topic.tilt_joint], tilt))]))
        if sonars and due("sonar"):
            self._publish_sonars(self.robot.sonar_ranges(), stamp)
        if not everything and due("camera"):
            if self._frame_wanted():
                self._publish_image(self.robot.camera_image(), stamp)
            elif self._viewer_due("info", self.camera_info):  # for the bag, `rostopic echo`
                self.camera_info.publish(camera_info_message(stamp, topic.camera_frame))

    def _frame_wanted(self) -> bool:
        """A frame at this camera tick: asked for by the controller, or due to the
        other subscribers by the wall-clock cap (in lockstep only by a request)."""
        if self.lockstep or self.camera.get_num_connections() == 0:
            return False
        with self._lock:
            asked, self._commands.frame_asked = self._commands.frame_asked, False
        return self._viewer_due("frame", self.camera, asked)

    def _viewer_due(self, what: str, publisher, asked: bool = False) -> bool:
        """`what` (a frame, camera_info alone) is due to `publisher`'s subscribers:
        asked for, or 1/viewer_fps wall seconds after the last one."""
        if publisher.get_num_connections() == 0:
            return False
        now = time.perf_counter()
        if asked or now - self._last_sent_wall[what] >= 1.0 / self.viewer_fps:
            self._last_sent_wall[what] = now
            return True
        return False

    def _publish_sonars(self, readings, stamp) -> None:
        topic = self.interface
        frames = (topic.sonar_left_frame, topic.sonar_right_frame)
        for publisher, reading, frame in zip(self.sonars, readings, frames, strict=True):
            if reading < SONAR_MAX_M or not topic.sonars_silent_without_echo:
                publisher.publish(sonar_message(reading, stamp, frame))

    def _publish_image(self, image, stamp) -> None:
        """The frame and its camera_info, as image_transport's CameraPublisher pairs
        them (rviz's Camera display matches the two by stamp)."""
        frame = self.interface.camera_frame
        self.camera.publish(image_message(image, stamp, frame))
        self.camera_info.publish(camera_info_message(stamp, frame))
        self._images_sent += 1

    def _publish_contacts(self) -> None:
        robot = self.robot
        if len(robot.contacts) == self._contacts_sent \
                and len(robot.collisions) == self._collisions_sent:
            return
        record = {
            "collisions": [{"ros_time_s": self._ros_time(t), "with": self.world.body_name(body)}
                           for t, body in robot.collisions[self._collisions_sent:]],
            "contacts": [{"ros_time_s": self._ros_time(t), "part": part,
                          "with": self.world.body_name(body)}
                         for t, part, body in robot.contacts[self._contacts_sent:]]}
        self._contacts_sent, self._collisions_sent = len(robot.contacts), len(robot.collisions)
        self.contacts.publish(String(json.dumps(record)))

    def _publish_world(self) -> None:
        obstacles = [{"name": self.world.body_name(body), "box": box_fields(box),
                      "placed": placed} for body, box, placed in self.world.obstacles]
        self.world_topic.publish(String(json.dumps({"obstacles": obstacles})))


def main(argv: list[str] | None = None) -> None:
    """Runs the node until SIGTERM or SIGINT, then ends the process (os._exit).  ROS
    remappings (`cmd_vel:=/qbo/cmd_vel`, `__name:=...`, as roslaunch passes) go to
    rospy; the rest are this parser's."""
    argv = sys.argv[1:] if argv is None else argv
    remaps = [arg for arg in argv if ":=" in arg]
    parser = argparse.ArgumentParser(prog="python -m sim.ros_node", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--parent", type=int, default=None,
                        help="the pid of the process that started it: it ends with it")
    parser.add_argument("--scenario", default=None, metavar="NAME|FILE.toml",
                        help="the world (default: a scenario's TOML on standard input)")
    parser.add_argument("--interface", type=Path, default=None, metavar="FILE.toml")
    parser.add_argument("--seed", type=int, default=None,
                        help="the disturbances' seed instead of the scenario's")
    parser.add_argument("--start-time", type=float, default=1.0, metavar="S",
                        help="ROS time (s) at the start; 0 means 'no clock yet' to rospy")
    parser.add_argument("--real-time-factor", type=float, default=None, metavar="X")
    parser.add_argument("--running", action="store_true",
                        help="start unpaused: a stand-in for a real robot, whose time runs")
    parser.add_argument("--lockstep", action="store_true",
                        help="the world moves only at the controller's requests (reproducible)")
    args = parser.parse_args([arg for arg in argv if ":=" not in arg])
    if args.parent is not None:  # the world is in memory: nothing to save
        end_with_parent(args.parent, signal.SIGKILL)
    interface = RosInterface() if args.interface is None else load_interface(args.interface)
    scenario = parse_scenario(sys.stdin.read(), "<standard input>") if args.scenario is None \
        else load_scenario(args.scenario)
    if args.seed is not None:
        scenario = dataclasses.replace(scenario, seed=args.seed)
    # every node started after this follows /clock (those already up read it at their start)
    rosgraph.Master("/qbo_sim").setParam("/use_sim_time", True)
    rospy.init_node("qbo_sim", argv=["qbo_sim", *remaps], anonymous=False,
                    disable_signals=True)
    stop = threading.Event()  # SIGTERM (a stop by pid) and SIGINT end the loop
    for stopping in (signal.SIGTERM, signal.SIGINT):
        signal.signal(stopping, lambda *_: stop.set())
    node = SimQboNode(scenario, interface, args.start_time, args.real_time_factor,
                      lockstep=args.lockstep)
    if args.running:
        node.unpause()
    print(READY, flush=True)
    node.spin(stop)
    node.world.close()
    # rospy's shutdown unregisters from the master, then joins its connection threads
    # with a timeout each, which was seen to take over 10 s: it gets half a second
    leaving = threading.Thread(target=rospy.signal_shutdown, args=("stopped",), daemon=True)
    leaving.start()
    leaving.join(0.5)
    sys.stdout.flush()
    os._exit(0)


if __name__ == "__main__":
    main()
