"""A mission's body over ROS (sim/robot.py's Body): its ground truth and its world.

On a simulated Q.bo node, which publishes its ground truth, contacts and obstacles on topics
of its own (server/ros/interface.py's SIM_*): `NodeTruth` keeps them in a TruthLog for a
RosQbo, and `SimNodeWorld` is the world as a mission reads it (its obstacles, an event's
obstacle placed, body names).  On a real robot: `RealWorld`, which knows nothing, and no
truth (the episode ends by what the robot senses).  The truth is never used to decide.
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

from server.ros.client.link import SENSOR_QUEUE, Record
from server.ros.errors import RobotLost
from server.ros.interface import (
    SIM_CONTACTS,
    SIM_GROUND_TRUTH,
    SIM_PLACE_OBSTACLE,
    SIM_UNPAUSE,
    SIM_WORLD,
    advertise,
    box_fields,
    box_from,
    pose_of,
    subscribe,
)
from sim.scenario import Box
from sim.truth import Collision, Contact, TruthLog


class NodeTruth:
    """A simulated node's ground truth, heard on its topics (made before the robot, so
    that none is missed while the robot connects): the path from the robot's start on,
    its length from the first pose heard, the contacts as the node reports them."""

    def __init__(self, *, record: Record | None = None):
        """`record`: the bag's writer, told each truth message."""
        self.log = TruthLog()
        self._lock = threading.Lock()
        self._pose: tuple[float, float, float] | None = None  # x m, y m, yaw deg
        self._robot = None  # the RosQbo, once its odometry and clock are known
        self._record = record
        self._unpause = advertise(SIM_UNPAUSE, Empty, queue_size=1)
        self._subscribers = [
            subscribe(SIM_GROUND_TRUTH, OdometryMsg, self._on_truth, queue_size=SENSOR_QUEUE),
            subscribe(SIM_CONTACTS, String, self._on_contacts, queue_size=100)]

    def start(self, robot) -> None:
        """The robot's clock and odometry are known: then the node's paused world starts,
        once its truth is heard and it hears the robot's actions (else the first
        action's gains would be drawn in a world not yet running)."""
        self._robot = robot
        _await(lambda: self.true_pose() is not None
               and robot.link.actions.get_num_connections() > 0
               and self._unpause.get_num_connections() > 0, robot.silence_s,
               f"the simulator publishes nothing on {SIM_GROUND_TRUTH}")
        self._unpause.publish(Empty())

    def _on_truth(self, message: OdometryMsg) -> None:
        x, y, yaw = pose_of(message)
        robot = self._robot
        odo = None if robot is None else robot.odometry()
        with self._lock:
            if odo is None:
                self.log.moved(x, y)
            else:
                self.log.pose(robot.time_s(), x, y, (odo.x_m, odo.y_m))
            self._pose = (x, y, math.degrees(yaw))
        if self._record is not None:
            self._record(SIM_GROUND_TRUTH, message, message.header.stamp)

    def _on_contacts(self, message: String) -> None:
        said = json.loads(message.data)
        t0 = 0.0 if self._robot is None else self._robot.t0
        with self._lock:
            # the node stamps them in ROS time; the record counts robot time from the start
            self.log.began([Collision(c["ros_time_s"] - t0, c["with"]) for c in said["collisions"]],
                           [Contact(c["ros_time_s"] - t0, c["part"], c["with"])
                            for c in said["contacts"]])
        if self._record is not None:
            self._record(SIM_CONTACTS, message, rospy.Time.now())

    def true_pose(self) -> tuple[float, float, float] | None:
        with self._lock:
            return self._pose

    def close(self) -> None:
        for subscriber in self._subscribers:
            subscriber.unregister()
        self._unpause.unregister()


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
