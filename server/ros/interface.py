"""The Q.bo's ROS 1 interface as data: topic names, frames and rates, and the messages.

Both ends import it: the simulated Q.bo node (server/ros/node/) publishes what a real Q.bo
publishes, and the server's robot (server/ros/client/) reads it as it reads a real one.
The defaults are Q.bo's own (docs/reference/qbo-facts.md, from the OpenQbo stack); a robot
with other names gives a TOML file of `[ros]` keys (`load_interface`).

Beside the robot's topics, a simulator publishes its ground truth and takes the scenario's
obstacles on `SIM_*` topics, as Gazebo's plugins do; a real robot has none of them.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

import numpy as np
from geometry_msgs.msg import Point32, Quaternion, TransformStamped, Twist
from nav_msgs.msg import Odometry as OdometryMsg
from sensor_msgs.msg import CameraInfo, Image, JointState, PointCloud
from tf2_msgs.msg import TFMessage

from sim.errors import UsageError
from sim.robot import CAMERA_HEIGHT, CAMERA_WIDTH, SONAR_MAX_M
from sim.scenario import Box

# The simulator's own topics (server/ros/node/sim_node.py), for scoring and the scenario's events.
SIM_GROUND_TRUTH = "/qbo_sim/ground_truth"  # nav_msgs/Odometry: the axle's true pose, "world"
SIM_CONTACTS = "/qbo_sim/contacts"  # std_msgs/String, JSON: a contact that began
SIM_WORLD = "/qbo_sim/world"  # std_msgs/String, JSON, latched: the obstacles standing
SIM_PLACE_OBSTACLE = "/qbo_sim/place_obstacle"  # std_msgs/String, JSON: a box to add
SIM_UNPAUSE = "/qbo_sim/unpause"  # std_msgs/Empty: the paused world starts
# std_srvs/Empty, as Gazebo's: the scenario's world anew, paused (server/ros/node/sim_node.py)
SIM_RESET_WORLD = "/qbo_sim/reset_world"
# std_srvs/Trigger: what the node published since its world was new, JSON in `message`
# ({"odom": the /odom messages its ticks published, "last_stamp_s": the last one's
# stamp}): the server checks that it heard each of them
SIM_PUBLISHED = "/qbo_sim/published"
# std_msgs/Empty: the controller wants the next frame (rendered at the next camera tick,
# whatever the cap on frames for other subscribers; server/ros/node/sim_node.py)
SIM_CAMERA_REQUEST = "/qbo_sim/camera_request"
# Lockstep (`--lockstep`, server/ros/node/lockstep.py): the parameter that names the TCP
# address (`host:port`) a lockstep node takes the controller's requests on, one JSON line
# a request and one a reply; the world stands between them
SIM_LOCKSTEP_ADDRESS = "/qbo_sim/lockstep_address"
# The server's log of what the robot does (std_msgs/String, the action's operator): in the
# bag for whoever reads it; the simulator draws the next action's motor gains on it.
ACTION_TOPIC = "/qbo/action"
WORLD_FRAME = "world"
NODE_READY = "qbo_sim: ready"  # the simulated node's line on stdout once it publishes


class InterfaceError(UsageError):
    """A ROS interface file that cannot be used, or a message that does not fit it."""


@dataclass(frozen=True)
class RosInterface:
    """Where a Q.bo's topics are, their frames, and how often the robot publishes them."""

    cmd_vel: str = "/cmd_vel"  # geometry_msgs/Twist
    odom: str = "/odom"  # nav_msgs/Odometry
    cmd_joints: str = "/cmd_joints"  # sensor_msgs/JointState, radians
    joint_states: str = "/joint_states"  # sensor_msgs/JointState, radians
    sonar_left: str = "/distance_sensors_state/front_left_srf10"  # sensor_msgs/PointCloud
    sonar_right: str = "/distance_sensors_state/front_right_srf10"  # one point, x = range
    image: str = "/stereo/left/image_raw"  # sensor_msgs/Image, rgb8 or bgr8
    camera_info: str = "/stereo/left/camera_info"  # sensor_msgs/CameraInfo, the left eye's
    pan_joint: str = "head_pan_joint"
    tilt_joint: str = "head_tilt_joint"
    # frames, rates and habits are the real driver's, as its sources and configs have
    # them (OpenQbo/qbo_arduqbo unless said; docs/reference/qbo-facts.md lists them)
    odom_frame: str = "odom"
    base_frame: str = "base_footprint"  # base_controller.cpp's odom -> base_footprint
    sonar_left_frame: str = "front_left_addon"  # config/default_with_sensors.yaml
    sonar_right_frame: str = "front_right_addon"
    camera_frame: str = "left_camera_frame"  # qbo_camera launch/qbo_stereo_node.launch
    odom_hz: float = 15.0  # docs/reference/qbo-facts.md: /odom at 15 Hz
    sonar_hz: float = 5.0  # the SRF10s at 5 Hz (default_with_sensors.yaml)
    joint_states_hz: float = 6.0  # `rate: 6.0`, the top-level rate of every shipped config
    camera_hz: float = 30.0  # docs/reference/qbo-facts.md: 320x240 at 30 fps
    # src/controllers/srf10_controller.cpp publishes a reading only when it is above 0:
    # when nothing echoes, the topic is silent (false: a reading at SONAR_MAX_M instead)
    sonars_silent_without_echo: bool = True

    @property
    def sonars(self) -> tuple[str, str]:
        return self.sonar_left, self.sonar_right


def load_interface(path: Path) -> RosInterface:
    """A RosInterface from the `[ros]` table of a TOML file; keys left out keep Q.bo's."""
    try:
        table = tomllib.loads(path.read_text(encoding="utf-8")).get("ros")
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise InterfaceError(f"{path}: {exc}") from exc
    if not isinstance(table, dict):
        raise InterfaceError(f"{path}: no [ros] table")
    known = {field.name: field for field in fields(RosInterface)}
    values = {}
    for key, value in table.items():
        if key not in known:
            raise InterfaceError(f"{path}: [ros] has no key {key!r} (known: {', '.join(known)})")
        wanted = {"float": float, "bool": bool}.get(known[key].type, str)
        if wanted is float and isinstance(value, int | float) and not isinstance(value, bool) \
                and value > 0:
            values[key] = float(value)
        elif (wanted is bool and isinstance(value, bool)) or \
                (wanted is str and isinstance(value, str) and value):
            values[key] = value
        else:
            kind = {float: "a positive number (Hz)", bool: "true or false"}.get(
                wanted, "a non-empty string")
            raise InterfaceError(f"{path}: [ros] {key} = {value!r} is not {kind}")
    return RosInterface(**values)


# ---------------------------------------------------------------- connections

def subscribe(topic: str, message_type, callback, *, queue_size: int = 10, **options):
    """rospy.Subscriber without Nagle's algorithm: a small message must not wait for the
    next (measured: odom held some 40 ms of wall time, 0.6 s of robot time at 16x)."""
    import rospy

    return rospy.Subscriber(topic, message_type, callback, queue_size=queue_size,
                            tcp_nodelay=True, **options)


def advertise(topic: str, message_type, *, queue_size: int | None = 10, **options):
    """rospy.Publisher without Nagle's algorithm (see `subscribe`).  `queue_size` None:
    each message written in the publishing thread at once (rospy warns of that choice
    with a SyntaxWarning; here it is made on purpose)."""
    import warnings

    import rospy

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SyntaxWarning)
        return rospy.Publisher(topic, message_type, queue_size=queue_size, tcp_nodelay=True,
                               **options)


# ---------------------------------------------------------------- poses

def yaw_of(q: Quaternion) -> float:
    """The heading (radians, CCW about z) of a quaternion of a robot on a floor."""
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


def quaternion_of(yaw_rad: float) -> Quaternion:
    return Quaternion(0.0, 0.0, math.sin(yaw_rad / 2), math.cos(yaw_rad / 2))


def odometry_message(x_m: float, y_m: float, yaw_rad: float, stamp, frame: str,
                     child_frame: str, linear_mps: float = 0.0,
                     angular_radps: float = 0.0) -> OdometryMsg:
    message = OdometryMsg()
    message.header.stamp = stamp
    message.header.frame_id = frame
    message.child_frame_id = child_frame
    message.pose.pose.position.x = x_m
    message.pose.pose.position.y = y_m
    message.pose.pose.orientation = quaternion_of(yaw_rad)
    message.twist.twist.linear.x = linear_mps
    message.twist.twist.angular.z = angular_radps
    return message


def pose_of(message: OdometryMsg) -> tuple[float, float, float]:
    """(x m, y m, yaw rad) of an Odometry message."""
    pose = message.pose.pose
    return pose.position.x, pose.position.y, yaw_of(pose.orientation)


def twist_message(linear_mps: float, angular_radps: float) -> Twist:
    message = Twist()
    message.linear.x = linear_mps
    message.angular.z = angular_radps
    return message


def transforms_message(stamp, transforms) -> TFMessage:
    """/tf or /tf_static: (parent, child, (x, y, z) metres, (x, y, z, w) rotation) each."""
    message = TFMessage()
    for parent, child, (x, y, z), (qx, qy, qz, qw) in transforms:
        transform = TransformStamped()
        transform.header.stamp = stamp
        transform.header.frame_id = parent
        transform.child_frame_id = child
        transform.transform.translation.x = x
        transform.transform.translation.y = y
        transform.transform.translation.z = z
        transform.transform.rotation = Quaternion(qx, qy, qz, qw)
        message.transforms.append(transform)
    return message


def odometry_transform(x_m: float, y_m: float, yaw_rad: float, stamp, frame: str,
                       child_frame: str) -> TFMessage:
    """The odometry as the base broadcasts it on /tf (base_controller.cpp,
    `tf_odom_broadcast: true`): frame -> child_frame, on the floor."""
    return transforms_message(stamp, [(frame, child_frame, (x_m, y_m, 0.0),
                                       (0.0, 0.0, math.sin(yaw_rad / 2), math.cos(yaw_rad / 2)))])


# ---------------------------------------------------------------- sonars

def sonar_message(range_m: float, stamp, frame: str) -> PointCloud:
    """One SRF10 reading as Q.bo's driver sends it: one point, x = the range (metres)."""
    message = PointCloud()
    message.header.stamp = stamp
    message.header.frame_id = frame
    message.points = [Point32(range_m, 0.0, 0.0)]
    return message


def sonar_range_of(message: PointCloud) -> float:
    """The range in metres; no point, or x outside (0, SONAR_MAX_M]: no echo, SONAR_MAX_M."""
    if not message.points:
        return SONAR_MAX_M
    x = message.points[0].x
    return x if 0.0 < x <= SONAR_MAX_M else SONAR_MAX_M


# ---------------------------------------------------------------- head

def joint_message(names: tuple[str, str], positions_rad: tuple[float, float], stamp,
                  velocities_radps: tuple[float, float] = ()) -> JointState:
    message = JointState()
    message.header.stamp = stamp
    message.name = list(names)
    message.position = list(positions_rad)
    message.velocity = list(velocities_radps)
    return message


def joint_positions_of(message: JointState, names: tuple[str, str]) -> tuple[float, float] | None:
    """The positions (radians) of the two named joints, None if the message lacks one."""
    try:
        return tuple(message.position[message.name.index(name)] for name in names)
    except (ValueError, IndexError):
        return None


# ---------------------------------------------------------------- camera

def camera_info_message(stamp, frame: str) -> CameraInfo:
    """The simulated left eye's pinhole model (sim/qbo.py's camera_intrinsics, the same
    as the MCAP record's CameraCalibration): no distortion, its frame optical."""
    from sim.qbo import camera_intrinsics

    fx, fy, cx, cy = camera_intrinsics(CAMERA_WIDTH, CAMERA_HEIGHT)
    message = CameraInfo()
    message.header.stamp = stamp
    message.header.frame_id = frame
    message.width, message.height = CAMERA_WIDTH, CAMERA_HEIGHT
    message.distortion_model = "plumb_bob"
    message.D = [0.0] * 5
    message.K = [fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0]
    message.R = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0]
    message.P = [fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0]
    return message


def image_message(rgb: np.ndarray, stamp, frame: str) -> Image:
    height, width, _ = rgb.shape
    message = Image()
    message.header.stamp = stamp
    message.header.frame_id = frame
    message.height, message.width = height, width
    message.encoding = "rgb8"
    message.step = 3 * width
    message.data = np.ascontiguousarray(rgb, dtype=np.uint8).tobytes()
    return message


def image_of(message: Image) -> np.ndarray:
    """An RGB uint8 array of CAMERA_HEIGHT x CAMERA_WIDTH x 3 from an rgb8 or bgr8 image."""
    if message.encoding not in ("rgb8", "bgr8"):
        raise InterfaceError(f"camera image encoding {message.encoding!r}: rgb8 or bgr8 wanted")
    if (message.width, message.height) != (CAMERA_WIDTH, CAMERA_HEIGHT):
        raise InterfaceError(f"camera image {message.width}x{message.height}: the eye is "
                             f"trained on {CAMERA_WIDTH}x{CAMERA_HEIGHT}")
    rows = np.frombuffer(message.data, dtype=np.uint8).reshape(message.height, message.step)
    image = rows[:, :3 * message.width].reshape(message.height, message.width, 3)
    return np.ascontiguousarray(image if message.encoding == "rgb8" else image[:, :, ::-1])


# ---------------------------------------------------------------- the simulator's world

def box_fields(box: Box) -> dict:
    """A box as the JSON of /qbo_sim/world and /qbo_sim/place_obstacle carries it."""
    return {"x": box.x, "y": box.y, "size": box.size, "yaw_deg": box.yaw_deg}


def box_from(fields_: dict) -> Box:
    return Box(float(fields_["x"]), float(fields_["y"]),
               tuple(float(v) for v in fields_["size"]), float(fields_["yaw_deg"]))
