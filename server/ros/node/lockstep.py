"""The node's side of lockstep (`qbo sim-node --lockstep`): a request in, a reply out.

As CARLA's synchronous mode, the world stands until the controller asks for one control
tick (1/20 s), a sonar reading, an image or the odometry's reset, each with the commands
that hold from then on (server/ros/node_protocol.py's LockstepRequest), on a TCP
connection of its own (LockstepListener: the simulator's control channel, not a robot's
topic, is one line each way, read and written by the node's loop).  The node does it,
publishes what it sensed on the robot's topics and replies with the readings as exact
numbers (a LockstepReply).  A tick's reply carries the sonar reading ahead, its noise
undrawn until a request says it was taken, so the reading a move or a scan asks for at
every tick costs no trip of its own.  The body ticks at the control period and draws its
noise at the same calls as `--robot sim`'s, so a run over ROS makes the same decisions as
one in the server's own process.  The controller's side is server/ros/client/lockstep.py.
"""

from __future__ import annotations

import contextlib
import select
import socket
import time
from typing import Protocol

import rosgraph
import rospy

from server.ros.interface import SIM_LOCKSTEP_ADDRESS
from server.ros.node.topics import NodeTopics
from server.ros.node_protocol import (
    Lines,
    LockstepMessageError,
    LockstepReply,
    decode_request,
)
from sim.qbo import SimQbo
from sim.truth import Collision, Contact
from sim.world import World


class LockstepNode(Protocol):
    """What of the node (server/ros/node/sim_node.py's SimQboNode) a request uses."""

    robot: SimQbo
    world: World
    topics: NodeTopics

    def stamp(self):
        """The ROS time now, as a message's stamp."""

    def clock_published(self) -> None:
        """After a tick, before its reply: its time on /clock."""

    def tick_published(self, tick: int) -> None:
        """After a tick's reply: its sensors but the sonars, its contacts."""


class LockstepListener:
    """The node's end of the lockstep connection: a TCP socket on the address rospy binds
    its own to (ROS_IP, ROS_HOSTNAME), named on the parameter server for the controller
    (SIM_LOCKSTEP_ADDRESS, `host:port`); one controller at a time, the newest.

    Lifecycle: construction listens and names the address (once); `next_request` and
    `reply` in the node's loop, in turn; `close()` at the node's end (once)."""

    def __init__(self):
        family = socket.AF_INET6 if rosgraph.network.use_ipv6() else socket.AF_INET
        self._listening = socket.create_server((rosgraph.network.get_bind_address(), 0),
                                               family=family)
        port = self._listening.getsockname()[1]
        rospy.set_param(SIM_LOCKSTEP_ADDRESS, f"{rosgraph.network.get_host_name()}:{port}")
        self._controller: Lines | None = None

    def next_request(self, timeout_s: float) -> str | None:
        """The next request's line, or None when none came within `timeout_s` (the
        standing world's sensors are due); a controller that connects replaces the last."""
        give_up = time.monotonic() + timeout_s
        while self._controller is None or (line := self._controller.buffered()) is None:
            left = give_up - time.monotonic()
            if left <= 0:
                return None
            watched = [self._listening] if self._controller is None \
                else [self._listening, self._controller.socket]
            readable, _, _ = select.select(watched, [], [], left)
            if self._listening in readable:
                connected, _ = self._listening.accept()
                self._drop()
                self._controller = Lines(connected)
            elif readable:
                try:
                    self._controller.read_some(0.0)
                except (EOFError, OSError):  # the controller left: wait for the next
                    self._drop()
        return line

    def reply(self, text: str) -> None:
        """To the controller whose request it answers; nothing if it has left."""
        if self._controller is not None:
            try:
                self._controller.send(text)
            except OSError:
                self._drop()

    def _drop(self) -> None:
        if self._controller is not None:
            self._controller.close()
            self._controller = None

    def close(self) -> None:
        self._drop()
        with contextlib.suppress(OSError):
            self._listening.close()


class LockstepReplies:
    """Serves one world's requests; a new world (reset_world) gets a new one."""

    def __init__(self, node: LockstepNode):
        self._node = node
        self._replied = (0, 0)  # collisions, contacts already in a reply
        self._ticks = 0
        self._ahead: tuple[tuple[float, float], dict] | None = None  # the last tick's
        self._unpublished: int | None = None  # a tick whose sensors await its reply
        self._sonar_unpublished: list[tuple[tuple[float, float], object]] = []  # and stamps

    def serve(self, text: str) -> LockstepReply:
        """The reply to one request's JSON (one with `error` for a bad request)."""
        try:
            request = decode_request(text)
        except LockstepMessageError as error:
            return LockstepReply(seq=error.seq, error=str(error))
        node = self._node
        robot = node.robot
        if request.took_sonar:
            if self._ahead is None:
                return LockstepReply(seq=request.seq, error="took a sonar reading that no "
                                                            "tick's reply read ahead")
            (sonar, after), self._ahead = self._ahead, None
            robot.take_sonar_ranges_ahead(after)
            self._sonar_unpublished.append((sonar, node.stamp()))
        robot.set_base_velocity(*request.velocity)
        if request.head is not None:
            robot.set_head(*request.head)
        if request.begin_action:
            robot.begin_action()
        sonar = images = ahead = None
        if request.do == "tick":
            robot.tick()
            self._ticks += 1
            node.clock_published()
            self._unpublished = self._ticks
            self._ahead = robot.sonar_ranges_ahead()
            ahead = self._ahead[0]
        elif request.do == "sonar":
            self._ahead = None  # its noise is drawn now: the one read ahead is not it
            sonar = robot.sonar_ranges()
            self._sonar_unpublished.append((sonar, node.stamp()))
        elif request.do == "image":
            node.topics.image(robot.camera_image(), node.stamp())
            images = node.topics.images_sent
        elif request.do == "reset_odometry":
            robot.reset_odometry()
        odo, truth = robot.odometry(), robot.truth
        collisions, contacts = self._replied
        self._replied = (len(truth.collisions), len(truth.contacts))
        name = node.world.body_name
        return LockstepReply(
            request.seq, robot.time_s(), (odo.x_m, odo.y_m, odo.heading_deg),
            robot.head_position(), robot.true_pose(), truth.path_length_m,
            [Collision(t, name(thing)) for t, thing in truth.collisions[collisions:]],
            [Contact(t, part, name(thing)) for t, part, thing in truth.contacts[contacts:]],
            sonar, images, sonar_ahead=ahead)

    def publish_after_reply(self) -> None:
        """The sonar readings the last request took and its tick's sensors and contacts,
        once its reply is sent: the controller thinks while they go out (its clock went
        before the reply, as the stamps of what it sends follow /clock)."""
        for sonar, stamp in self._sonar_unpublished:
            self._node.topics.sonar_readings(sonar, stamp)
        self._sonar_unpublished.clear()
        if self._unpublished is not None:
            self._node.tick_published(self._unpublished)
            self._unpublished = None
