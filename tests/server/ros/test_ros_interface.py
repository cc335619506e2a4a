"""The ROS interface without a run: the interface file, the messages, the model
(check_urdf) and the rviz config; the errors of a bad set-up, each one line and exit 2.
"""

from __future__ import annotations

import socket
import subprocess
import sys

import pytest

from server.ros.client.session import free_port
from server.ros.interface import (
    InterfaceError,
    image_message,
    image_of,
    joint_message,
    joint_positions_of,
    load_interface,
    odometry_message,
    pose_of,
    sonar_message,
    sonar_range_of,
)
from sim.robot import SONAR_MAX_M
from tests.support.ros_runs import QBO, REPO, kill_unfinished, own_master, ros_env


def test_interface_file_overrides_names_and_rates(tmp_path):
    path = tmp_path / "robot.toml"
    path.write_text('[ros]\nodom = "/base/odom"\nsonar_hz = 10\n')
    interface = load_interface(path)
    assert (interface.odom, interface.sonar_hz, interface.cmd_vel) == \
        ("/base/odom", 10.0, "/cmd_vel")


@pytest.mark.parametrize(("text", "named"), [
    ('[ros]\nodometry = "/odom"\n', "no key 'odometry'"),
    ("[ros]\nodom_hz = 0\n", "odom_hz = 0 is not a positive number"),
    ('[ros]\nimage = ""\n', "image = '' is not a non-empty string"),
    ('[robot]\nodom = "/odom"\n', "no [ros] table"),
])
def test_interface_file_errors_name_the_key(tmp_path, text, named):
    path = tmp_path / "robot.toml"
    path.write_text(text)
    with pytest.raises(InterfaceError, match=named.replace("[", r"\[").replace("]", r"\]")):
        load_interface(path)


def test_messages_carry_what_the_robot_interface_reads():
    import numpy as np
    import rospy

    stamp = rospy.Time.from_sec(12.5)
    assert pose_of(odometry_message(1.0, -2.0, 0.75, stamp, "odom", "base_footprint")) == \
        pytest.approx((1.0, -2.0, 0.75))
    assert sonar_range_of(sonar_message(0.42, stamp, "front_left_srf10")) == \
        pytest.approx(0.42)
    empty = sonar_message(0.42, stamp, "front_left_srf10")
    empty.points = []
    assert sonar_range_of(empty) == SONAR_MAX_M  # no echo
    joints = joint_message(("head_tilt_joint", "head_pan_joint"), (0.1, -0.5), stamp)
    assert joint_positions_of(joints, ("head_pan_joint", "head_tilt_joint")) == (-0.5, 0.1)
    assert joint_positions_of(joints, ("head_pan_joint", "left_wheel_joint")) is None
    rgb = np.random.default_rng(1).integers(0, 256, (240, 320, 3), dtype=np.uint8)
    assert (image_of(image_message(rgb, stamp, "eye")) == rgb).all()
    bgr = image_message(rgb[:, :, ::-1], stamp, "eye")
    bgr.encoding = "bgr8"
    assert (image_of(bgr) == rgb).all()
    bgr.encoding = "mono8"
    with pytest.raises(InterfaceError, match="encoding 'mono8'"):
        image_of(bgr)


def test_a_recorded_message_s_stamp_is_read_from_its_bytes():
    """The bag's topics are recorded unread (client/bag.py's Raw): the stamp each goes
    into the bag with is read off the bytes, and is the stamp the message carries."""
    import io

    import rospy
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage

    from server.ros.client.link import stamp_of
    from server.ros.interface import camera_info_message, odometry_transform

    def wire(message) -> bytes:
        buffer = io.BytesIO()
        message.serialize(buffer)
        return buffer.getvalue()

    stamp = rospy.Time(75, 650_000_001)
    odometry = odometry_message(1.0, -2.0, 0.75, stamp, "odom", "base_footprint")
    transform = odometry_transform(1.0, -2.0, 0.75, stamp, "odom", "base_footprint")
    assert isinstance(transform, TFMessage) and transform.transforms
    assert stamp_of(type(odometry), wire(odometry)) == stamp
    assert stamp_of(TFMessage, wire(transform)) == stamp
    info = camera_info_message(stamp, "eye")
    assert stamp_of(type(info), wire(info)) == stamp
    assert stamp_of(TFMessage, wire(TFMessage())) is None  # no transform, no stamp
    assert stamp_of(String, wire(String("{}"))) is None


def test_the_ros_model_is_a_urdf_check_urdf_accepts_rooted_at_base_footprint(tmp_path):
    from server.ros.model import robot_description

    urdf = tmp_path / "qbo.urdf"
    urdf.write_text(robot_description())
    checked = subprocess.run(["check_urdf", str(urdf)], capture_output=True, text=True,
                             timeout=60)
    assert checked.returncode == 0, checked.stdout + checked.stderr
    assert "root Link: base_footprint" in checked.stdout, checked.stdout
    for frame in ("front_left_addon", "front_right_addon", "left_camera_frame",
                  "head_tilt_link"):
        assert f" {frame}" in checked.stdout, checked.stdout


def test_the_rviz_config_shows_the_model_the_sonars_and_the_camera_of_the_interface():
    import yaml

    from server.ros.interface import RosInterface
    from server.ros.model import robot_description

    config = yaml.safe_load((REPO / "docs" / "ros" / "qbo.rviz").read_text())
    manager = config["Visualization Manager"]
    displays = {d["Class"]: d for d in manager["Displays"]}
    topics = {d.get("Topic") or d.get("Image Topic") for d in manager["Displays"]} - {None}
    interface = RosInterface()
    assert topics == {*interface.sonars, interface.image}, topics
    assert displays["rviz/RobotModel"]["Robot Description"] == "robot_description"
    assert {"rviz/TF", "rviz/Camera", "rviz/PointCloud"} <= set(displays)
    assert manager["Global Options"]["Fixed Frame"] == interface.odom_frame
    target = manager["Views"]["Current"]["Target Frame"]
    assert f'link name="{target}"' in robot_description(), target


@pytest.mark.parametrize(("args", "said"), [
    (["--ros-sim"], "--ros-sim/--no-ros-sim: only with --robot ros"),
    (["--robot", "ros", "--real-time-factor", "0"],
     "argument --real-time-factor: 0 is not a finite number above 0"),
    (["--robot", "ros", "--gui"], "--gui: with --robot ros"),
    (["--lockstep"], "--lockstep: only with --robot ros"),
    (["--robot", "ros", "--lockstep", "--real-time-factor", "2"],
     "--real-time-factor and --lockstep"),
])
def test_robot_options_that_do_not_fit_are_usage_errors(tmp_path, args, said):
    run = subprocess.run([*QBO, "run", "experiment1", *args, "--out", str(tmp_path)],
                         cwd=REPO, env=ros_env(), capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and said in run.stderr, run.stderr


@pytest.mark.ros
@pytest.mark.parametrize("command", ["serve", "run"])
def test_attaching_without_a_master_is_one_line_and_exit_2(tmp_path, command):
    """ROS_MASTER_URI set, as any shell that sourced a ROS setup has it, and nobody
    there: one line naming it, exit 2, no traceback (qbo run says what its server said)."""
    port = free_port()  # nobody listens there
    done = subprocess.run([*QBO, command, "experiment1", "--robot", "ros", "--no-ros-sim",
                           "--port", "0", "--out", str(tmp_path)], cwd=REPO,
                          env=ros_env(ROS_MASTER_URI=f"http://127.0.0.1:{port}/"),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert f"no ROS master answers at ROS_MASTER_URI=http://127.0.0.1:{port}/" in done.stderr
    assert "Traceback" not in done.stderr and len(done.stderr.strip().splitlines()) == 1, \
        done.stderr


@pytest.mark.parametrize("command", ["serve", "run"])
def test_without_ros_installed_it_is_one_line_and_exit_2(tmp_path, command):
    """As on a machine without Debian's ROS packages: rospy and rosbag do not import."""
    hide = ("import sys; sys.modules.update(dict.fromkeys(['rospy', 'rosbag'])); "
            "from server.cli import main; sys.exit(main(sys.argv[1:]))")
    done = subprocess.run([sys.executable, "-c", hide, command, "experiment1", "--robot",
                           "ros", "--port", "0", "--out", str(tmp_path)], cwd=REPO,
                          env=ros_env(), capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert "rospy does not import" in done.stderr and "Traceback" not in done.stderr, \
        done.stderr


def test_qbo_sim_node_without_a_master_is_one_line_and_exit_2():
    done = subprocess.run([*QBO, "sim-node", "open_space"], cwd=REPO,
                          env=ros_env(ROS_MASTER_URI=f"http://127.0.0.1:{free_port()}/"),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "no ROS master answers" in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
@pytest.mark.parametrize("command", ["serve", "run"])
def test_a_robot_topic_of_another_type_is_one_line_and_exit_2(tmp_path, command):
    """rospy drops a subscription of the wrong type with a log line only; the server
    names the topic and both types instead of waiting for /odom to speak (and `qbo run`
    does not blame the decision program that lost its server)."""
    master, env = own_master(tmp_path)
    impostor = server = None
    try:
        impostor = subprocess.Popen([sys.executable, "-c", (
            "import rospy; from std_msgs.msg import String; "
            "rospy.init_node('impostor'); rospy.Publisher('/odom', String, queue_size=1); "
            "print('up', flush=True); rospy.spin()")], cwd=REPO, env=env,
            stdout=subprocess.PIPE, text=True)
        assert impostor.stdout.readline().startswith("up")
        server = subprocess.Popen([*QBO, command, "experiment1", "--robot", "ros",
                                   "--no-ros-sim", "--port", "0", "--out", str(tmp_path),
                                   *(["--runs", "1"] if command == "serve" else [])],
                                  cwd=REPO, env=env, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
        if command == "serve":  # the body is made for a client: it fails, the server ends
            host, address_port = server.stdout.readline().split()[4].rsplit(":", 1)
            with socket.create_connection((host, int(address_port)), timeout=30) as client:
                client.recv(64)
        _, said = server.communicate(timeout=60)
    finally:
        kill_unfinished(server, impostor, master)
    assert server.returncode == 2, said
    assert "/odom is std_msgs/String, not nav_msgs/Odometry" in said, said
    assert "Traceback" not in said and len(said.strip().splitlines()) == 1, said
