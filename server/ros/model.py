"""Q.bo's model for ROS tools: sim/urdf/qbo.urdf as a ROS robot_description.

The simulator's URDF is the body PyBullet loads and stays as it is (a link more would
change the physics).  For ROS it is rewritten: `base_footprint` on the floor as the root
(the frame the real base's odometry reports), the sonar and camera frames renamed to the
robot interface's, the left eye's optical frame below it (REP 103), and the wheels fixed
(nothing publishes their angles).  `check_urdf` accepts it (tested).  `joint_rotation`
is robot_state_publisher's job for this model, done by the simulated node itself
(server/ros/node/topics.py): Debian's robot_state_publisher binds its XML-RPC server to
0.0.0.0 whatever ROS_IP says, and nothing started here may listen beyond loopback.  On a
real Q.bo, run it with this description (docs/tutorials/real-qbo.md).
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass

from server.ros.interface import RosInterface
from sim.qbo import URDF as SIM_URDF
from sim.robot import WHEEL_RADIUS_M

FOOTPRINT = "base_footprint"


def optical_frame(interface: RosInterface) -> str:
    """The frame images and camera_info are stamped in: the interface's camera frame."""
    return interface.camera_frame


def robot_description(interface: RosInterface | None = None) -> str:
    """The URDF text for /robot_description."""
    interface = interface or RosInterface()
    robot = ElementTree.parse(SIM_URDF).getroot()
    renames = {"front_left_srf10": interface.sonar_left_frame,
               "front_right_srf10": interface.sonar_right_frame}
    for element in robot.iter():
        if element.tag == "link" and element.get("name") in renames:
            element.set("name", renames[element.get("name")])
        if element.tag in ("parent", "child") and element.get("link") in renames:
            element.set("link", renames[element.get("link")])
        if element.tag == "joint" and element.get("type") == "continuous":
            element.set("type", "fixed")  # the wheels: no joint state for them
            for axis in element.findall("axis"):
                element.remove(axis)
    robot.insert(0, ElementTree.Element("link", name=FOOTPRINT))
    robot.insert(1, _fixed_joint(f"{FOOTPRINT}_joint", FOOTPRINT, "base_link",
                                 xyz=f"0 0 {WHEEL_RADIUS_M}"))  # the axle's height
    robot.append(ElementTree.Element("link", name=optical_frame(interface)))
    robot.append(_fixed_joint(f"{optical_frame(interface)}_joint", "left_eye",
                              optical_frame(interface), xyz="0 0 0",
                              rpy="-1.5707963 0 -1.5707963"))
    return ElementTree.tostring(robot, encoding="unicode")


def _fixed_joint(name: str, parent: str, child: str, *, xyz: str,
                 rpy: str = "0 0 0") -> ElementTree.Element:
    joint = ElementTree.Element("joint", name=name, type="fixed")
    ElementTree.SubElement(joint, "parent", link=parent)
    ElementTree.SubElement(joint, "child", link=child)
    ElementTree.SubElement(joint, "origin", xyz=xyz, rpy=rpy)
    return joint


@dataclass(frozen=True)
class Joint:
    """A joint of the model: its origin in the parent (metres; roll, pitch, yaw in
    radians, URDF's fixed axes) and, for a moving one, its axis."""

    name: str
    kind: str  # fixed, revolute, ...
    parent: str
    child: str
    xyz: tuple[float, float, float]
    rpy: tuple[float, float, float]
    axis: tuple[float, float, float] = (1.0, 0.0, 0.0)


def joints(description: str) -> list[Joint]:
    """Every joint of a robot_description, in the file's order."""
    found = []
    for joint in ElementTree.fromstring(description).iter("joint"):
        origin = joint.find("origin")
        axis = joint.find("axis")

        def numbers(element, key: str, default: str = "0 0 0") -> tuple[float, ...]:
            return tuple(float(v) for v in (element.get(key, default) if element is not None
                                            else default).split())
        found.append(Joint(joint.get("name"), joint.get("type"),
                           joint.find("parent").get("link"), joint.find("child").get("link"),
                           numbers(origin, "xyz"), numbers(origin, "rpy"),
                           numbers(axis, "xyz", "1 0 0")))
    return found


Quaternion = tuple[float, float, float, float]  # x, y, z, w


def joint_rotation(joint: Joint, angle_rad: float = 0.0) -> Quaternion:
    """The child's orientation in the parent: the origin's roll, pitch and yaw, then
    the joint's turn about its axis (a fixed joint's angle is 0)."""
    roll, pitch, yaw = joint.rpy
    origin = _multiply(_multiply(_about((0.0, 0.0, 1.0), yaw), _about((0.0, 1.0, 0.0), pitch)),
                       _about((1.0, 0.0, 0.0), roll))
    return _multiply(origin, _about(joint.axis, angle_rad))


def _about(axis: tuple[float, float, float], angle_rad: float) -> Quaternion:
    norm = math.sqrt(sum(a * a for a in axis)) or 1.0
    s = math.sin(angle_rad / 2) / norm
    return axis[0] * s, axis[1] * s, axis[2] * s, math.cos(angle_rad / 2)


def _multiply(a: Quaternion, b: Quaternion) -> Quaternion:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz)
