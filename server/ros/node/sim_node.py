"""The simulated Q.bo as a ROS 1 node: sim/qbo.py's body behind the real robot's topics.

It obeys /cmd_vel (keeping the last, as the real base does) and /cmd_joints, and publishes
what a Q.bo publishes at its rates, stamped in robot time (node/topics.py), with /clock for
every node that follows /use_sim_time.  A world starts paused (as Gazebo's `-u`) until
/qbo_sim/unpause, then steps in ticks of 1/60 s, as fast as it can or at most
`--real-time-factor` times real time; in `--lockstep` it moves only at the controller's
requests (node/lockstep.py), which carry the commands (it hears no command topic).  Its
services: `stop_base` (the real base's), /qbo_sim/reset_world (the scenario's world
anew, as the first one started: paused with --paused, else running; ROS time never runs
back) and /qbo_sim/published (how many stamps of /odom it sent).  For scoring only it
publishes the truth on /qbo_sim/* (interface.py) and takes an event's obstacles.

docs/tutorials/ros.md says how to run it and what a viewer gets of its camera.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass, field

import rosgraph
import rospy
from geometry_msgs.msg import Twist
from sensor_msgs.msg import JointState
from std_msgs.msg import Empty, String
from std_srvs.srv import Empty as EmptyService
from std_srvs.srv import EmptyResponse, Trigger, TriggerResponse

from server.ros.interface import (
    ACTION_TOPIC,
    NODE_READY,
    SIM_CAMERA_REQUEST,
    SIM_PLACE_OBSTACLE,
    SIM_PUBLISHED,
    SIM_RESET_WORLD,
    SIM_UNPAUSE,
    RosInterface,
    box_from,
    joint_positions_of,
    load_interface,
    subscribe,
)
from server.ros.node.lockstep import LockstepListener, LockstepReplies
from server.ros.node.topics import NodeTopics
from server.ros.node_protocol import NodeOptions, encode
from sim.bodies import in_process
from sim.host.lifetime import end_with_parent
from sim.qbo import CONTROL_PERIOD_S
from sim.robot import SETTLE_TICKS
from sim.scenario_file import load_scenario, parse_scenario

NODE_TICK_S = 1.0 / 60.0  # robot time a tick: 4 physics steps; 15, 5 and 30 Hz divide it
SETTLE_S = SETTLE_TICKS * CONTROL_PERIOD_S  # on the floor before the odometry starts
PAUSED_PERIOD_S = 0.02  # wall seconds between the sensors' messages while paused
# frames per wall second for subscribers other than the controller: each costs the node
# some 12 ms to render and more to send (230 kB), and the viewer as much to take in on a
# machine of two cores; at 10 a `rostopic hz` held experiment 1 to 0.62-0.81 of its
# speed without (`qbo bench --part ros-viewer`), so 5
VIEWER_FPS = 5.0
RESET_WITHIN_S = 30.0  # wall seconds a reset_world call waits for the new world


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
                 real_time_factor: float | None, *, lockstep: bool = False,
                 paused: bool = True):
        """`lockstep`: the world moves only when the controller asks (the module's
        docstring); it ticks at the control period, and the controller settles it.
        `paused`: each world (the first, and each reset_world's) starts paused until
        /qbo_sim/unpause; else its time runs at once, as a robot's does."""
        self.paused = paused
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
        if lockstep:  # the requests carry the commands, the action's beginning too
            self.listener = LockstepListener()
        else:
            subscribe(topic.cmd_vel, Twist, self._on_cmd_vel)
            subscribe(topic.cmd_joints, JointState, self._on_cmd_joints)
            subscribe(ACTION_TOPIC, String, self._on_action, queue_size=100)
        subscribe(SIM_PLACE_OBSTACLE, String, self._on_place)
        subscribe(SIM_UNPAUSE, Empty, self._on_unpause, queue_size=1)
        subscribe(SIM_CAMERA_REQUEST, Empty, self._on_frame_asked, queue_size=1)
        self.reset_world = rospy.Service(SIM_RESET_WORLD, EmptyService, self._on_reset_world)
        self.published = rospy.Service(SIM_PUBLISHED, Trigger, lambda _request: TriggerResponse(
            success=True, message=json.dumps({"odom": self.topics.odoms,
                                              "last_stamp_s": self.topics.last_odom_s})))
        # base_controller.cpp's service: the base stops (and keeps the last /cmd_vel,
        # zero now, until the next: the real node has no command timeout either)
        self.stop_base = rospy.Service("stop_base", EmptyService, self._on_stop_base)
        self.topics.world(self.world)

    def _build(self) -> None:
        """The scenario's world and body as at the start, paused; ROS time goes on from
        where it stood (a clock never runs back)."""
        scenario = self.scenario
        body = in_process(scenario, tick_s=self.tick_s)
        self.world, self.robot = body.world, body.robot
        if not self.lockstep:  # in lockstep the controller settles it, as --robot sim does
            for _ in range(round(SETTLE_S / NODE_TICK_S)):
                self.robot.tick()
            self.robot.reset_odometry()  # a Q.bo's /odom starts at 0 where its driver starts
        self.settled_s = self.robot.time_s()
        with self._lock:  # a reset world starts as the first did: paused, or running
            self._commands = Commands(unpaused=not self.paused)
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
        """Gazebo's reset_world: the scenario's world anew, as the first started (paused
        until the next unpause, or running; a lockstep world until the next request);
        returns once it stands."""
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
            request = self.listener.next_request(PAUSED_PERIOD_S)
            if request is None:
                self._publish_clock()
                self._publish_sensors(everything=True, sonars=False)
                continue
            self.listener.reply(encode(self._lockstep.serve(request)))
            self._lockstep.publish_after_reply()
        self.listener.close()

    # ---------------------------------------------------------------- publishing

    def stamp(self):
        """The ROS time now, as a message's stamp."""
        return rospy.Time.from_sec(self.now_s())

    def clock_published(self) -> None:
        """After a lockstep tick, before its reply: its clock."""
        self._publish_clock()

    def tick_published(self, tick: int) -> None:
        """After a lockstep tick's reply: its sensors but the sonars, its contacts."""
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
    rospy; the rest are NodeOptions' flags."""
    argv = sys.argv[1:] if argv is None else argv
    parser = argparse.ArgumentParser(prog="python -m server.ros.node",
                                     description=__doc__.split("\n\n")[0])
    NodeOptions.add_arguments(parser)
    options = NodeOptions.from_args(parser.parse_args([a for a in argv if ":=" not in a]))
    run_node(options, [arg for arg in argv if ":=" in arg])


def run_node(options: NodeOptions, remaps: list[str]) -> None:
    """The node of `options` until SIGTERM or SIGINT; then the process ends."""
    if options.parent is not None:  # the world is in memory: nothing to save
        end_with_parent(options.parent, signal.SIGKILL)
    interface = RosInterface() if options.interface_file is None \
        else load_interface(options.interface_file)
    scenario = parse_scenario(sys.stdin.read(), "<standard input>") \
        if options.scenario is None else load_scenario(options.scenario)
    if options.seed is not None:
        scenario = dataclasses.replace(scenario, seed=options.seed)
    # every node started after this follows /clock (those already up read it at their start)
    rosgraph.Master("/qbo_sim").setParam("/use_sim_time", True)
    # the node is the clock: following its own /clock would wake a thread of its own at
    # every tick, which then takes the interpreter from the tick's publishing
    rospy.init_node("qbo_sim", argv=["qbo_sim", *remaps], anonymous=False,
                    disable_signals=True, disable_rostime=True)
    stop = threading.Event()  # SIGTERM (a stop by pid) and SIGINT end the loop
    for stopping in (signal.SIGTERM, signal.SIGINT):
        signal.signal(stopping, lambda *_: stop.set())
    node = SimQboNode(scenario, interface, options.start_time_s, options.real_time_factor,
                      lockstep=options.lockstep, paused=options.paused)
    print(NODE_READY, flush=True)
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
