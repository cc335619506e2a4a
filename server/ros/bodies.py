"""A mission's body over ROS (sim/robot.py's Body): a world and a robot.

On a simulated Q.bo node (server/ros/sim_node.py), which publishes its ground truth, contacts and
obstacles on topics of its own (server/ros/interface.py's SIM_*): `SimTruthQbo` is a RosQbo
with that truth beside it, in the shape Mission reads from a simulated body (true_pose,
path, path_length_m, contacts, collisions), and `SimNodeWorld` the world as it reads it
(its obstacles, an event's obstacle placed, body names).  On a real robot: `RealQbo` and
`RealWorld`, which know no truth (None), so the episode ends by what the robot senses.
The truth is never used to decide: the atomic actions see the RosQbo only.
"""

from __future__ import annotations

import json
import math
import threading
import time
from collections.abc import Callable

import rospy
from nav_msgs.msg import Odometry as OdometryMsg
from std_msgs.msg import Empty, String

from server.ros.errors import RobotLost
from server.ros.interface import (
    SIM_CONTACTS,
    SIM_GROUND_TRUTH,
    SIM_PLACE_OBSTACLE,
    SIM_PUBLISHED,
    SIM_UNPAUSE,
    SIM_WORLD,
    RosInterface,
    advertise,
    box_fields,
    box_from,
    pose_of,
    subscribe,
)
from server.ros.robot import SENSOR_QUEUE, Record, RosQbo
from sim.scenario import Box


class SimTruthQbo(RosQbo):
    """A RosQbo on a simulated Q.bo node, with the node's ground truth for the record.

    Construction waits for the node's sensors and truth, then unpauses its world."""

    def __init__(self, interface: RosInterface, *, record: Record | None = None,
                 silence_s: float = 10.0):
        self._truth_lock = threading.Lock()
        self._truth: tuple[float, float, float] | None = None  # x m, y m, yaw deg
        self.path: list[tuple[float, float, float, float, float]] = []  # t, true xy, odo xy
        self.path_length_m = 0.0
        self.collisions: list[tuple[float, str]] = []  # (robot time, what): a contact began
        self.contacts: list[tuple[float, str, str]] = []  # (robot time, part, what)
        self._record_truth = record
        self._started = False  # the odometry origin and the clock's start are known
        self._unpause = advertise(SIM_UNPAUSE, Empty, queue_size=1)
        self._truth_subscribers = [
            subscribe(SIM_GROUND_TRUTH, OdometryMsg, self._on_truth, queue_size=SENSOR_QUEUE),
            subscribe(SIM_CONTACTS, String, self._on_contacts, queue_size=100)]
        super().__init__(interface, record=record, silence_s=silence_s)
        self._started = True
        _await(lambda: self._truth is not None and self._actions.get_num_connections() > 0
               and self._unpause.get_num_connections() > 0, silence_s,
               f"the simulator publishes nothing on {SIM_GROUND_TRUTH}")
        self._unpause.publish(Empty())

    def _on_truth(self, message: OdometryMsg) -> None:
        x, y, yaw = pose_of(message)
        odo = self.odometry() if self._started else None
        with self._truth_lock:
            if self._truth is not None:
                self.path_length_m += math.dist((x, y), self._truth[:2])
            self._truth = (x, y, math.degrees(yaw))
            if odo is not None:
                self.path.append((self.time_s(), x, y, odo.x_m, odo.y_m))
        if self._record_truth is not None:
            self._record_truth(SIM_GROUND_TRUTH, message, message.header.stamp)

    def _on_contacts(self, message: String) -> None:
        record = json.loads(message.data)
        with self._truth_lock:
            # the node stamps them in ROS time; the record counts robot time from the start
            self.collisions += [(c["ros_time_s"] - self._t0, c["with"])
                                for c in record["collisions"]]
            self.contacts += [(c["ros_time_s"] - self._t0, c["part"], c["with"])
                              for c in record["contacts"]]
        if self._record_truth is not None:
            self._record_truth(SIM_CONTACTS, message, rospy.Time.now())

    def timing(self) -> dict:
        return {**super().timing(), "odom": odom_delivery(self)}

    def true_pose(self) -> tuple[float, float, float]:
        """World (x, y, yaw_deg) from the simulator: for scoring, never for deciding."""
        with self._truth_lock:
            return self._truth

    def close(self) -> None:
        super().close()
        for subscriber in self._truth_subscribers:
            subscriber.unregister()
        self._unpause.unregister()


class RealQbo(RosQbo):
    """A RosQbo on a real robot: no ground truth, so no path, contacts or collisions."""

    path_length_m = None

    def __init__(self, interface: RosInterface, *, record: Record | None = None,
                 silence_s: float = 10.0):
        super().__init__(interface, record=record, silence_s=silence_s)
        self.path: list = []
        self.collisions: list = []
        self.contacts: list = []

    def true_pose(self) -> None:
        return None


class RealWorld:
    """A real world: nothing about it is known but what the robot senses.  Its
    obstacles are placed by hand; a scenario event's is asked for on
    /qbo_sim/place_obstacle as well, which a simulated Q.bo standing on its own (`qbo
    sim-node`, attached with `--no-ros-sim`) honours as the room's operator would."""

    obstacles: list = []  # noqa: RUF012  (read only: none known)

    def __init__(self, on_close: Callable[[], None], *, record: Record | None = None,
                 silence_s: float = 10.0):
        """`record`: the bag's writer, told each request as it is sent."""
        self._on_close = on_close
        self._record = record
        self.silence_s = silence_s
        # advertised now, so that a standing simulator is connected when the request goes
        # out; written at once (no queue's thread), ahead of the lockstep request after it
        self._place = advertise(SIM_PLACE_OBSTACLE, String, queue_size=None)

    def body_name(self, name: str) -> str:
        return name

    def add_obstacle(self, box: Box, *, placed: bool = False) -> str:
        """Ask for `box` (world frame, as the robot believes it) and return: the robot
        finds out whether it stands by its sonars, as on a real floor.  A subscriber the
        master knows of (a standing simulator) is waited for, up to `silence_s`, until
        it is connected: rospy drops a message published before, and in lockstep the
        first look, which may see the target, comes a fraction of a wall second after
        the start (a fresh clone's make test, an idle machine: the obstacle was never
        placed).  With nobody subscribed (a real room) it goes out at once."""
        message = String(json.dumps(box_fields(box)))
        subscribers = _subscribers_of(SIM_PLACE_OBSTACLE)
        _wait_until(lambda: self._place.get_num_connections() >= subscribers, self.silence_s)
        self._place.publish(message)
        if self._record is not None:
            self._record(SIM_PLACE_OBSTACLE, message, rospy.Time.now())
        return "requested"

    def snapshot(self) -> None:
        return None

    def close(self) -> None:
        self._place.unregister()
        self._on_close()


class SimNodeWorld:
    """The world of a simulated Q.bo node, as a mission reads it: the obstacles standing
    (from the latched /qbo_sim/world), an event's obstacle placed through the node."""

    def __init__(self, scenario, on_close: Callable[[], None], silence_s: float = 10.0, *,
                 record: Record | None = None):
        """`record`: the bag's writer, told the world as the node reports it and an
        event's obstacle as it is sent."""
        self.scenario = scenario
        self.silence_s = silence_s
        self._on_close = on_close
        self._record = record
        self._lock = threading.Lock()
        self.obstacles: list[tuple[str, Box, bool]] = []  # (name, box, placed by an event)
        self._seen_world = False
        self._place = advertise(SIM_PLACE_OBSTACLE, String)
        self._world = subscribe(SIM_WORLD, String, self._on_world)
        _await(lambda: self._seen_world and self._place.get_num_connections() > 0, silence_s,
               f"the simulator publishes nothing on {SIM_WORLD}")

    def _on_world(self, message: String) -> None:
        obstacles = [(o["name"], box_from(o["box"]), o["placed"])
                     for o in json.loads(message.data)["obstacles"]]
        with self._lock:
            self.obstacles = obstacles
            self._seen_world = True
        if self._record is not None:
            self._record(SIM_WORLD, message, rospy.Time.now())

    def body_name(self, name: str) -> str:
        """The simulator names what it reports (contacts, obstacles) already."""
        return name

    def add_obstacle(self, box: Box, *, placed: bool = False) -> str:
        """An event's obstacle: placed by the node; returns once the node reports it."""
        before = len(self.obstacles)
        message = String(json.dumps(box_fields(box)))
        self._place.publish(message)
        if self._record is not None:
            self._record(SIM_PLACE_OBSTACLE, message, rospy.Time.now())
        _await(lambda: len(self.obstacles) > before, self.silence_s,
               f"the simulator did not place the obstacle sent on {SIM_PLACE_OBSTACLE}")
        return self.obstacles[-1][0]

    def snapshot(self):
        """No third-person picture: the world renders in the node's process."""
        return None

    def close(self) -> None:
        self._world.unregister()
        self._place.unregister()
        self._on_close()


def odom_delivery(robot: RosQbo, within_s: float = 5.0) -> dict:
    """How many /odom messages a simulated node's ticks published and how many of them
    this process heard (and so wrote to the bag): asked of the node (/qbo_sim/published),
    then the ones still on the way awaited (at most `within_s` wall seconds)."""
    from std_srvs.srv import Trigger

    try:
        rospy.wait_for_service(SIM_PUBLISHED, timeout=within_s)
        said = json.loads(rospy.ServiceProxy(SIM_PUBLISHED, Trigger)().message)
    except (rospy.ROSException, rospy.ServiceException) as exc:
        return {"published": None, "heard": len(robot.odom_stamps), "error": str(exc)}

    def heard() -> int:  # a free-running node publishes on: up to the count's last
        return sum(stamp <= said["last_stamp_s"] for stamp in list(robot.odom_stamps))

    give_up = time.monotonic() + within_s
    while heard() < said["odom"] and time.monotonic() < give_up:
        time.sleep(0.01)
    return {"published": said["odom"], "heard": heard()}


def _subscribers_of(topic: str) -> int:
    """How many nodes the master lists as subscribing to `topic`."""
    import rosgraph.masterapi

    _, subscribed, _ = rosgraph.masterapi.Master(rospy.get_name()).getSystemState()
    return next((len(nodes) for name, nodes in subscribed if name == topic), 0)


def _wait_until(condition: Callable[[], bool], within_s: float) -> bool:
    """Poll `condition` every 5 ms for at most `within_s` wall seconds; whether it held."""
    give_up = time.monotonic() + within_s
    while not condition():
        if time.monotonic() > give_up:
            return False
        time.sleep(0.005)
    return True


def _await(condition: Callable[[], bool], within_s: float, failure: str) -> None:
    if not _wait_until(condition, within_s):
        raise RobotLost(f"{failure} within {within_s:g} s")
