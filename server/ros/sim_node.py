"""The simulated Q.bo as a ROS 1 node: sim/qbo.py's body behind the real robot's topics.

    python -m server.ros.sim_node --parent PID [--interface FILE] [--start-time S]
                           [--real-time-factor X]  < scenario.toml
    qbo sim-node SCENARIO [--real-time-factor X] [REMAPPINGS]   # on its own, time running
    roslaunch qbo_prolog qbo_sim.launch scenario:=experiment1    # the same, by roslaunch

server/ros/session.py starts it for a `--robot ros` run, with the scenario on standard
input.  On its own it runs until stopped: /clock all along, `/use_sim_time` set on the
master, the last /cmd_vel kept (as the real base does) and its `stop_base` service.

It obeys /cmd_vel and /cmd_joints and publishes what a Q.bo publishes, at its rates
(server/ros/interface.py: /odom 15 Hz, /joint_states 6 Hz, the sonars 5 Hz when they hear
an echo, the left eye 30 Hz; /tf, /tf_static, camera_info, /robot_description),
stamped in robot time, and /clock, which every node started with /use_sim_time follows.

Time: the world starts paused (as Gazebo's `-u`), publishing its sensors every few wall
milliseconds at a standing clock so that a controller can connect, and runs from the first
message on /qbo_sim/unpause.  Then it steps physics in ticks of 1/60 s robot time, as fast
as it can (or at most `--real-time-factor` times real time): a controller that is slow
sees the robot move on, as on a real one.  The camera is rendered only while someone
subscribes to it (as lazy ROS camera drivers do): a render costs some 12 ms of wall time,
so at 15x real time every frame of a 30 fps camera would halve the simulation's speed.  A
frame a controller asks for (/qbo_sim/camera_request) is rendered at the next camera
tick; a subscriber that has asked gets frames on request only (a controller stays
subscribed: with a subscription made anew for each image, the frame went in half the
looks to the connection being closed, and the next came 0.2 s of wall time later).  The
other subscribers (rviz, image_view, `rostopic hz`) get at most `~viewer_fps` frames per
wall second (a private parameter, default 5), shared by all of them, each stamped with
the robot time it shows.

Lockstep (`--lockstep`): the world moves only at the controller's requests
(server/ros/node_lockstep.py).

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
from sensor_msgs.msg import JointState
from std_msgs.msg import Empty, String
from std_srvs.srv import Empty as EmptyService
from std_srvs.srv import EmptyResponse, Trigger, TriggerResponse

from server.ros.interface import (
    ACTION_TOPIC,
    SIM_CAMERA_REQUEST,
    SIM_LOCKSTEP_REPLY,
    SIM_LOCKSTEP_REQUEST,
    SIM_PLACE_OBSTACLE,
    SIM_PUBLISHED,
    SIM_RESET_WORLD,
    SIM_UNPAUSE,
    RosInterface,
    advertise,
    box_from,
    joint_positions_of,
    load_interface,
    subscribe,
)
from server.ros.node_lockstep import LockstepReplies
from server.ros.node_topics import NodeTopics
from sim.disturbances import Disturbances
from sim.host.lifetime import end_with_parent
from sim.qbo import CONTROL_PERIOD_S, SimQbo
from sim.scenario_file import load_scenario, parse_scenario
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
        self.topics = NodeTopics(interface, self.tick_s, lockstep=lockstep,
                                 viewer_fps=float(rospy.get_param("~viewer_fps", VIEWER_FPS)))
        self._build()
        self.topics.publish_static(self.stamp())
        topic = interface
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
            success=True, message=json.dumps({"odom": self.topics.tick_odoms,
                                              "last_stamp_s": self.topics.last_tick_odom_s})))
        # base_controller.cpp's service: the base stops (and keeps the last /cmd_vel,
        # zero now, until the next: the real node has no command timeout either)
        self.stop_base = rospy.Service("stop_base", EmptyService, self._on_stop_base)
        self.topics.world(self.world)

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
        self._lockstep = LockstepReplies(self)
        self.topics.restart(self.now_s())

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
        self.topics.world(self.world)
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

    def _on_frame_asked(self, message) -> None:
        # rospy gives each message its connection's header: who asked
        self.topics.frame_requests.ask(message._connection_header["callerid"])

    def unpause(self) -> None:
        with self._lock:
            self._commands.unpaused = True

    def _unpaused(self) -> bool:
        with self._lock:
            return self._commands.unpaused

    def _take_commands(self) -> Commands:
        with self._lock:
            taken, self._commands = self._commands, Commands(
                velocity=self._commands.velocity, unpaused=self._commands.unpaused)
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
            self.topics.contacts(self.robot, self.world, self._ros_time)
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
            self.topics.world(self.world)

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
            self.replies.publish(String(json.dumps(self._lockstep.serve(request))))

    # ---------------------------------------------------------------- publishing

    def stamp(self):
        """The ROS time now, as a message's stamp."""
        return rospy.Time.from_sec(self.now_s())

    def tick_published(self, tick: int) -> None:
        """After a lockstep tick: its clock, its sensors but the sonars, its contacts."""
        self._publish_clock()
        self._publish_sensors(tick=tick, sonars=False)
        self.topics.contacts(self.robot, self.world, self._ros_time)

    def _publish_clock(self) -> None:
        self.topics.clock(self.stamp())

    def _publish_sensors(self, tick: int = 0, everything: bool = False,
                         sonars: bool = True) -> None:
        self.topics.sensors(self.robot, self.now_s(), tick=tick, everything=everything,
                            sonars=sonars)


def main(argv: list[str] | None = None) -> None:
    """Runs the node until SIGTERM or SIGINT, then ends the process (os._exit).  ROS
    remappings (`cmd_vel:=/qbo/cmd_vel`, `__name:=...`, as roslaunch passes) go to
    rospy; the rest are this parser's."""
    argv = sys.argv[1:] if argv is None else argv
    remaps = [arg for arg in argv if ":=" in arg]
    parser = argparse.ArgumentParser(prog="python -m server.ros.sim_node", description=__doc__,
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
