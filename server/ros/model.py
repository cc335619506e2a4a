"""Q.bo's model for ROS tools: sim/urdf/qbo.urdf as a ROS robot_description.

The simulator's URDF is the body PyBullet loads, and stays as it is (a link more would
change the physics).  For ROS it is rewritten: `base_footprint` on the floor as the
root (the frame the real base's odometry reports, base_controller.cpp), the sonar and
camera frames renamed to the robot interface's (the driver's `front_left_addon`, ...),
the left eye's optical frame below it (REP 103: z along the axis, x right, y down; what
images and camera_info are stamped in), and the wheels fixed: nothing publishes their
angles (the driver's /joint_states carries the head), so robot_state_publisher could
place them nowhere.  `check_urdf` (Debian's liburdfdom-tools) accepts it (tested).
"""

from __future__ import annotations

import xml.etree.ElementTree as ElementTree
from pathlib import Path

from sim.robot import WHEEL_RADIUS_M
from sim.ros_interface import RosInterface

SIM_URDF = Path(__file__).resolve().parents[2] / "sim" / "urdf" / "qbo.urdf"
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
