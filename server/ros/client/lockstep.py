"""Lockstep over ROS: the controller's side of `qbo sim-node --lockstep`.

A free-running robot moves on while its controller thinks, so a run over ROS depends on
how busy the machine is.  In lockstep (as CARLA's synchronous mode) the node's world
stands until the controller asks (server/ros/node_protocol.py's LockstepRequest): one
control tick, one sonar reading, one image, the odometry's reset, each with the commands
that hold from then on.  Each reply carries what the body reads then, as exact numbers;
a tick's, the sonar reading ahead, which the next request says was taken (if it was).
The node still publishes all of it on the robot's topics, and this side still sends its
commands on them (the bag and rviz see the run as any other), and the node draws its noise
at the same calls as `--robot sim`, so both make the same decisions.
"""

from __future__ import annotations

import contextlib
import socket
import time
from collections.abc import Callable

import numpy as np
import rospy
from nav_msgs.msg import Odometry as OdometryMsg
from std_msgs.msg import String

from server.ros.client.link import Record, RosLink, odom_delivery
from server.ros.client.readings import latency_summary
from server.ros.errors import RobotLost, RosError
from server.ros.interface import (
    SIM_CONTACTS,
    SIM_GROUND_TRUTH,
    SIM_LOCKSTEP_ADDRESS,
    RosInterface,
    image_of,
)
from server.ros.node_protocol import (
    Lines,
    LockstepReply,
    LockstepRequest,
    decode_reply,
    encode,
)
from sim.qbo import CONTROL_PERIOD_S
from sim.robot import Odometry
from sim.truth import TruthLog

CLOSING_S = 0.5  # wall seconds the last request of all (at close) waits for its reply


class _NoReply(RobotLost):
    """A request's reply did not come in time."""


class LockstepChannel:
    """Requests to a lockstep node, each answered by one reply, one at a time, on the TCP
    connection the node names on the parameter server (server/ros/node/lockstep.py).

    Lifecycle: construction connects (once); `ask` any number of times; `close()` (once)."""

    def __init__(self, silence_s: float):
        """Connects within `silence_s` wall seconds: the node names its address once it
        stands (a name left by a node gone refuses, and is tried again)."""
        self.silence_s = silence_s
        self._seq = 0
        give_up = time.monotonic() + silence_s
        while True:
            try:
                host, port = str(rospy.get_param(SIM_LOCKSTEP_ADDRESS)).rsplit(":", 1)
                self._lines = Lines(socket.create_connection((host, int(port)),
                                                             timeout=silence_s))
                return
            except (KeyError, ValueError, OSError) as error:
                if time.monotonic() > give_up:
                    raise RobotLost(f"no lockstep node on this ROS master after "
                                    f"{silence_s:g} s (no {SIM_LOCKSTEP_ADDRESS} that "
                                    f"answers: {error!r}): start it with --lockstep") from None
                time.sleep(0.05)

    def ask(self, do: str, velocity: tuple[float, float], head: tuple[float, float] | None,
            begin_action: bool, wait_s: float | None = None, *, took_sonar: bool = False,
            meanwhile: Callable[[], None] | None = None) -> LockstepReply:
        """Send one request, call `meanwhile` (while the node does it), and return the
        node's reply; _NoReply (a RobotLost) when none comes within silence_s, or
        `wait_s` when given."""
        self._seq += 1
        seq = self._seq
        try:
            self._lines.send(encode(LockstepRequest(seq, do, velocity, head, begin_action,
                                                    took_sonar)))
        except OSError as error:
            raise RobotLost(f"the lockstep node is gone ({error})") from error
        if meanwhile is not None:
            meanwhile()
        waited = self.silence_s if wait_s is None else wait_s
        give_up = time.monotonic() + waited
        while True:
            if rospy.is_shutdown():
                raise RobotLost("ROS shut down")
            left = give_up - time.monotonic()
            if left <= 0:
                raise _NoReply(f"the lockstep node did not answer {do!r} "
                               f"within {waited:g} s (it stopped?)")
            try:
                line = self._lines.receive(min(0.1, left))
            except (EOFError, OSError) as error:
                raise RobotLost(f"the lockstep node closed its connection ({error})"
                                " (it stopped?)") from error
            if line is not None and (reply := decode_reply(line)).seq == seq:
                break  # (a late reply to a request given up on is dropped)
        if reply.error is not None:
            raise RosError(f"the lockstep node refused a request: {reply.error}")
        return reply

    def close(self) -> None:
        self._lines.close()


class LockstepQbo:
    """The Robot contract on a lockstep node: its readings are the replies' exact numbers.

    Lifecycle: construction makes its link (which waits for the robot's topics), the
    lockstep channel and the camera's connection, then asks for the present state
    (once); each Robot call that moves or senses is one request; `close()` stops the base
    and leaves the topics and the channel (once).

    With `truth` (a simulated node started for the run) it keeps the record a simulated
    body keeps (sim/truth.py's TruthLog); without, it knows none, as a real robot's body."""

    def __init__(self, interface: RosInterface, *, record: Record | None = None,
                 silence_s: float = 10.0, truth: bool = True):
        self.interface = interface
        self.control_period_s = CONTROL_PERIOD_S
        self.silence_s = silence_s
        self.link = RosLink(interface, record=record, silence_s=silence_s, commanded=False)
        self.wall_s = {"waiting_for_robot_time": 0.0, "camera": 0.0}
        self.ticks = 0
        self._channel = LockstepChannel(silence_s)
        self._velocity = (0.0, 0.0)
        self._head_target: tuple[float, float] | None = None  # until the next request
        self._begins_action = False
        self._sonar_ahead: tuple[float, float] | None = None  # the last tick's, untaken
        self._took_sonar = False  # until the next request says so
        if record is not None and truth:  # the node's truth on its topics, for the bag
            self.link.record_topics([(SIM_GROUND_TRUTH, OdometryMsg), (SIM_CONTACTS, String)])
        self.truth = TruthLog() if truth else None
        self.link.subscribe_camera()  # for the whole run, before the first request
        self._state = self._ask("sense")
        if self.truth is not None:  # the path's length counts from where it stands now
            self.truth.moved(*self._state.truth[:2])

    def _ask(self, do: str, meanwhile: Callable[[], None] | None = None) -> LockstepReply:
        reply = self._channel.ask(do, self._velocity, self._head_target, self._begins_action,
                                  took_sonar=self._took_sonar, meanwhile=meanwhile)
        self._head_target, self._begins_action, self._took_sonar = None, False, False
        if do in ("tick", "sonar"):  # a new reading ahead, or none: this one drew its noise
            self._sonar_ahead = reply.sonar_ahead
        self._state = reply
        if self.truth is not None:
            self.truth.began(reply.collisions, reply.contacts)
        return reply

    # ---------------------------------------------------------------- commands

    def set_base_velocity(self, linear_mps: float, angular_radps: float) -> None:
        if (linear_mps, angular_radps) != self.link.command:  # on /cmd_vel, for the bag
            self.link.send_velocity((linear_mps, angular_radps))
        self._velocity = (linear_mps, angular_radps)

    def set_head(self, pan_deg: float, tilt_deg: float) -> None:
        self.link.send_head(pan_deg, tilt_deg)  # on /cmd_joints, for the bag
        self._head_target = (pan_deg, tilt_deg)  # the node limits it, as --robot sim does

    def begin_action(self, operator: str = "") -> None:
        self.link.say_action(operator)  # on /qbo/action, for the bag
        self._begins_action = True

    def head_position(self) -> tuple[float, float]:
        return self._state.head

    # ---------------------------------------------------------------- time

    def time_s(self) -> float:
        return self._state.time_s

    def tick(self) -> None:
        """One control tick of the node's world, and the base command on /cmd_vel as a
        free-running robot sends it every tick: sent (and written to the bag) while the
        node steps, which this process would only wait for (0.36 ms a tick after the
        reply, in the GIL's contest with the tick's sensors arriving then)."""
        started = time.perf_counter()
        state = self._ask("tick", meanwhile=self.link.send_velocity)
        self.ticks += 1
        if self.truth is not None:
            x, y, _ = state.truth
            self.truth.pose(state.time_s, x, y, state.odometry[:2])
        self.wall_s["waiting_for_robot_time"] += time.perf_counter() - started
        self.link.check_record()

    # ---------------------------------------------------------------- readings

    def odometry(self) -> Odometry:
        return Odometry(*self._state.odometry)

    def reset_odometry(self) -> None:
        self._ask("reset_odometry")

    def sonar_ranges(self) -> tuple[float, float]:
        """The reading the last tick read ahead (taken, at the next request), or one asked
        for: a second in the same tick draws noise anew, as --robot sim's would."""
        if self._sonar_ahead is None:
            return self._ask("sonar").sonar
        reading, self._sonar_ahead, self._took_sonar = self._sonar_ahead, None, True
        return reading

    def camera_image(self) -> np.ndarray:
        started = time.perf_counter()
        sent = self._ask("image").images
        message = self.link.await_image(lambda: self.link.images_received >= sent)
        self.wall_s["camera"] += time.perf_counter() - started
        self.link.check_record()
        return image_of(message)

    # ---------------------------------------------------------------- truth (scoring only)

    def true_pose(self) -> tuple[float, float, float] | None:
        return None if self.truth is None else self._state.truth

    def timing(self) -> dict:
        """The ticks asked for (none is late: the world waits), the cmd_vel -> odom
        latency of the topics, and how many of the node's /odom this process heard."""
        return {"ticks": self.ticks, "late_ticks": 0,
                "odom_period_s": round(1.0 / self.interface.odom_hz, 4),
                "cmd_vel_to_odom_s": latency_summary(self.link.command_latencies_s),
                "odom": odom_delivery(self.link)}

    def close(self) -> None:
        if self._took_sonar:  # the last reading out on the sonar topics too, for the bag
            with contextlib.suppress(RobotLost, RosError):  # a node gone: nothing to say
                self._channel.ask("sense", self._velocity, None, False, wait_s=CLOSING_S,
                                  took_sonar=True)
        self.link.close()
        self._channel.close()
