"""Lockstep over ROS: the controller's side of server/ros/sim_node.py's `--lockstep`.

A free-running robot moves on while its controller thinks, so a run over ROS depends on
how busy the machine is.  In lockstep (as CARLA's synchronous mode) the simulated node's
world stands until the controller asks: one control tick, one sonar reading, one image,
the odometry's reset.  Each request carries the commands that hold from then on (the
base's velocity, a new head target, the beginning of an action); each reply carries what
the body reads then, as exact numbers (JSON keeps every bit of a float, a quaternion or a
radian would not).  The node still publishes all of it on the robot's topics (the bag
and rviz see the run as they would any other), and it draws its noise at the same calls
as `--robot sim`, so both make the same decisions.

`LockstepChannel` is the request/reply pair of topics; `LockstepQbo` the Robot on it.
"""

from __future__ import annotations

import json
import threading
import time

import numpy as np
import rospy
from nav_msgs.msg import Odometry as OdometryMsg
from sensor_msgs.msg import Image
from std_msgs.msg import String

from server.ros.bodies import odom_delivery
from server.ros.errors import RobotLost, RosError
from server.ros.interface import (
    SIM_CONTACTS,
    SIM_GROUND_TRUTH,
    SIM_LOCKSTEP_REPLY,
    SIM_LOCKSTEP_REQUEST,
    RosInterface,
    advertise,
    image_of,
    subscribe,
)
from server.ros.robot import Record, RosQbo
from sim.robot import Odometry


class LockstepChannel:
    """Requests to a lockstep node, each answered by one reply, one at a time."""

    def __init__(self, silence_s: float):
        """Waits (at most `silence_s` wall seconds) until the node hears the requests
        and this process its replies: a request sent before would be lost."""
        self.silence_s = silence_s
        self._lock = threading.Condition()
        self._replies: dict[int, dict] = {}
        self._seq = 0
        self._requests = advertise(SIM_LOCKSTEP_REQUEST, String, queue_size=None)
        self._subscriber = subscribe(SIM_LOCKSTEP_REPLY, String, self._on_reply, queue_size=100)
        give_up = time.monotonic() + silence_s
        while self._requests.get_num_connections() == 0 \
                or self._subscriber.get_num_connections() == 0:
            if time.monotonic() > give_up:
                raise RobotLost(f"no lockstep node on this ROS master after {silence_s:g} s "
                                f"(nothing on {SIM_LOCKSTEP_REPLY}): start it with --lockstep")
            time.sleep(0.005)

    def _on_reply(self, message: String) -> None:
        reply = json.loads(message.data)
        with self._lock:
            self._replies[reply["seq"]] = reply
            self._lock.notify_all()

    def ask(self, request: dict) -> dict:
        """Send `request` (its "seq" is added) and return the node's reply to it."""
        with self._lock:
            self._seq += 1
            seq = self._seq
        self._requests.publish(String(json.dumps({"seq": seq, **request})))
        give_up = time.monotonic() + self.silence_s
        with self._lock:
            while seq not in self._replies:
                if rospy.is_shutdown():
                    raise RobotLost("ROS shut down")
                if time.monotonic() > give_up:
                    raise RobotLost(f"the lockstep node did not answer {request['do']!r} "
                                    f"within {self.silence_s:g} s (it stopped?)")
                self._lock.wait(0.1)
            reply = self._replies.pop(seq)
        if "error" in reply:
            raise RosError(f"the lockstep node refused a request: {reply['error']}")
        return reply

    def close(self) -> None:
        self._subscriber.unregister()
        self._requests.unregister()


class LockstepQbo(RosQbo):
    """A RosQbo on a lockstep node: its readings are the replies' exact numbers.

    Lifecycle: construction waits for the robot's topics (RosQbo's), the lockstep channel
    and the camera's connection, then asks for the present state (once); each Robot call
    that moves or senses is one request; `close()` as RosQbo's, and leaves the channel.

    With `truth` (a simulated node started for the run) it keeps the record a simulated
    body keeps (true_pose, path, path_length_m, contacts, collisions); without, it knows
    none, as a real robot's body."""

    def __init__(self, interface: RosInterface, *, record: Record | None = None,
                 silence_s: float = 10.0, truth: bool = True):
        super().__init__(interface, record=record, silence_s=silence_s)
        self._truth = truth
        self._channel = LockstepChannel(silence_s)
        self._velocity = (0.0, 0.0)
        self._head_target: tuple[float, float] | None = None  # until the next request
        self._begins_action = False
        self._images = 0  # received, against the node's count in an image's reply
        self.path: list[tuple[float, float, float, float, float]] = []  # t, true xy, odo xy
        self.collisions: list[tuple[float, str]] = []  # (robot time, what): a contact began
        self.contacts: list[tuple[float, str, str]] = []  # (robot time, part, what)
        if record is not None and truth:  # the node's truth on its topics, for the bag
            self._subscribers += [subscribe(name, kind, self._on_recorded_truth,
                                            callback_args=name, queue_size=100)
                                  for name, kind in ((SIM_GROUND_TRUTH, OdometryMsg),
                                                     (SIM_CONTACTS, String))]
        self._subscribe_camera()  # for the whole run, before the first request
        self._state = self._ask("sense")

    def _on_image(self, message: Image) -> None:
        with self._lock:
            self._image = message
            self._images += 1
            self._lock.notify_all()

    def _on_recorded_truth(self, message, topic: str) -> None:
        self._write(topic, message, message.header.stamp if hasattr(message, "header")
                    else rospy.Time.now())

    def _ask(self, do: str) -> dict:
        reply = self._channel.ask({"do": do, "velocity": list(self._velocity),
                                   "head": self._head_target,
                                   "begin_action": self._begins_action})
        self._head_target, self._begins_action = None, False
        self._state = reply
        if self._truth:
            self.collisions += [(t, what) for t, what in reply["collisions"]]
            self.contacts += [(t, part, what) for t, part, what in reply["contacts"]]
        return reply

    # ---------------------------------------------------------------- commands

    def set_base_velocity(self, linear_mps: float, angular_radps: float) -> None:
        super().set_base_velocity(linear_mps, angular_radps)  # on /cmd_vel, for the bag
        self._velocity = (linear_mps, angular_radps)

    def set_head(self, pan_deg: float, tilt_deg: float) -> None:
        super().set_head(pan_deg, tilt_deg)  # on /cmd_joints, for the bag
        self._head_target = (pan_deg, tilt_deg)  # the node limits it, as --robot sim does

    def begin_action(self, operator: str = "") -> None:
        super().begin_action(operator)  # on /qbo/action, for the bag
        self._begins_action = True

    def head_position(self) -> tuple[float, float]:
        pan, tilt = self._state["head"]
        return pan, tilt

    # ---------------------------------------------------------------- time

    def time_s(self) -> float:
        return self._state["time_s"]

    def tick(self) -> None:
        """One control tick of the node's world, then the base command on /cmd_vel as
        RosQbo sends it every tick."""
        started = time.perf_counter()
        state = self._ask("tick")
        self.ticks += 1
        self._send_velocity()
        if self._truth:
            x, y, _ = state["truth"]
            odo_x, odo_y, _ = state["odometry"]
            self.path.append((state["time_s"], x, y, odo_x, odo_y))
        self.wall_s["waiting_for_robot_time"] += time.perf_counter() - started

    # ---------------------------------------------------------------- readings

    def odometry(self) -> Odometry:
        return Odometry(*self._state["odometry"])

    def reset_odometry(self) -> None:
        self._ask("reset_odometry")

    def sonar_ranges(self) -> tuple[float, float]:
        left, right = self._ask("sonar")["sonar"]
        return left, right

    def camera_image(self) -> np.ndarray:
        started = time.perf_counter()
        sent = self._ask("image")["images"]
        give_up = time.monotonic() + self.silence_s
        with self._lock:
            while self._images < sent:
                if time.monotonic() > give_up:
                    raise RobotLost(f"no image on {self.interface.image} within "
                                    f"{self.silence_s:g} s")
                self._lock.wait(0.05)
            message = self._image
        self._write(self.interface.image, message, message.header.stamp)
        self.wall_s["camera"] += time.perf_counter() - started
        return image_of(message)

    # ---------------------------------------------------------------- truth (scoring only)

    def true_pose(self) -> tuple[float, float, float] | None:
        if not self._truth:
            return None
        x, y, yaw = self._state["truth"]
        return x, y, yaw

    @property
    def path_length_m(self) -> float | None:
        return self._state["path_length_m"] if self._truth else None

    def timing(self) -> dict:
        return {**super().timing(), "odom": odom_delivery(self)}

    def close(self) -> None:
        super().close()
        self._channel.close()
