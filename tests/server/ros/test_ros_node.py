"""The simulated Q.bo as a ROS user meets it: the driver's silent sonars, the tf tree that
tf2 builds, roslaunch, remappings, a Foxglove viewer of a ROS episode.
"""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import threading
import time

import psutil
import pytest

from tests.support.mcap_files import read_mcap
from tests.support.ros_runs import (
    PACE,
    QBO,
    REPO,
    ProcessWatch,
    connect_and_wait_for_node,
    interrupted_at_the_end,
    kill_unfinished,
    number_field,
    own_master,
    qbo_run,
    ros_env,
    ros_tool,
    serve_watched,
    standing_node,
    wait_or_show_stacks,
)
from tests.support.viewers import LiveClient


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_an_empty_room_with_the_driver_s_silent_sonars_starts_and_reaches(tmp_path):
    """The real driver publishes a sonar reading only when something echoes, and so
    does the simulated node by default: in open space the sonars are mostly silent.
    The run starts anyway (it never waits for an echo) and reaches the target."""
    import rosbag

    ros, watch = qbo_run(["open_space", "--robot", "ros", *PACE], tmp_path)
    assert ros.returncode == 0, f"{ros.stdout[-3000:]}\n{ros.stderr[-3000:]}"
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reached"] and summary["collisions"] == 0, summary["events"]
    with rosbag.Bag(str(tmp_path / "run.bag")) as bag:
        sonar = bag.get_message_count("/distance_sensors_state/front_left_srf10")
        frames = {m.header.frame_id for _, m, _ in
                  bag.read_messages(["/distance_sensors_state/front_left_srf10"])}
        actions = [m.data for _, m, _ in bag.read_messages(["/qbo/action"])]
    trace = [json.loads(line) for line in (tmp_path / "trace.jsonl").read_text().splitlines()]
    assert actions == [d["operator"] for d in trace if d["operator"] != "none"], \
        "/qbo/action names each action's operator"
    odom = summary["ros_timing"]["odom"]  # free-running, beside the other test workers
    assert odom["heard"] == odom["published"] > 100, odom
    periods = summary["sim_time_s"] * 5  # the SRF10s' 5 Hz
    assert 0 < sonar < 0.9 * periods, (sonar, periods)  # silent while nothing echoed
    assert frames == {"front_left_addon"}, frames  # the driver's frame
    watch.assert_all_gone()


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_every_frame_the_topics_name_is_in_the_tf_tree_that_tf2_builds(tmp_path):
    """As rviz would see the simulated Q.bo: robot_description on the parameter server,
    the base's odom->base_footprint on /tf, the head's joints on /tf and the fixed
    frames on /tf_static (server/ros/model.py: why not Debian's robot_state_publisher),
    camera_info for the eye; `rosparam`, `rostopic echo` and tf2 read them."""
    server, watch, address = serve_watched(tmp_path, "--no-pictures")
    with interrupted_at_the_end(server, watch, tmp_path):
        client = connect_and_wait_for_node(address, watch)
        master = watch.wait_for("server.ros.client.master")
        env = ros_env(ROS_MASTER_URI=f"http://127.0.0.1:{master.split('--port ')[1].split()[0]}/")
        frames = ["base_footprint", "base_link", "front_left_addon", "front_right_addon",
                  "left_camera_frame", "head_pan_link", "head_tilt_link"]
        tf = subprocess.run([sys.executable, "-m", "tests.support.tf_frames", "--target", "odom",
                             *frames], cwd=REPO, env=env, capture_output=True, text=True,
                            timeout=60)
        info = subprocess.run(["rostopic", "echo", "-n", "1", "/stereo/left/camera_info"],
                              env=env, capture_output=True, text=True, timeout=60)
        description = subprocess.run(["rosparam", "get", "/robot_description"], env=env,
                                      capture_output=True, text=True, timeout=60)
        client.close()
    assert tf.returncode == 0, tf.stderr[-3000:]
    found = json.loads(tf.stdout.splitlines()[-1])
    assert all(found["found"].values()), found
    assert 'frame_id: "left_camera_frame"' in info.stdout and "K: [266.28" in info.stdout, \
        info.stdout
    assert "base_footprint" in description.stdout, description.stderr
    watch.assert_loopback_only()
    watch.assert_all_gone()


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_roslaunch_starts_a_simulated_qbo_that_runs_on_its_own(tmp_path):
    """`roslaunch qbo_prolog qbo_sim.launch`: /clock runs with no episode, the robot
    moves on `rostopic pub /cmd_vel` and keeps going (the last command holds, as the real
    base's), `rosservice call /stop_base` stops it, nothing listens beyond loopback, and
    stopped by its pid (SIGINT, as Ctrl-C) nothing is left."""
    master, env = own_master(tmp_path)
    launch = None
    try:
        launch = subprocess.Popen(["roslaunch", "qbo_prolog", "qbo_sim.launch",
                                   "scenario:=open_space"], cwd=REPO, env=env,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        watch = ProcessWatch(launch)
        ros_tool(env, "rostopic", "echo", "-n", "1", "/odom")  # up
        first = number_field(ros_tool(env, "rostopic", "echo", "-n", "1", "/clock"), "secs")
        time.sleep(1.5)
        later = number_field(ros_tool(env, "rostopic", "echo", "-n", "1", "/clock"), "secs")
        assert later > first, (first, later)
        ros_tool(env, "rostopic", "pub", "-1", "/cmd_vel", "geometry_msgs/Twist",
                  "{linear: {x: 0.2}}")
        x0 = number_field(ros_tool(env, "rostopic", "echo", "-n", "1", "/odom"), "x")
        time.sleep(1.0)
        x1 = number_field(ros_tool(env, "rostopic", "echo", "-n", "1", "/odom"), "x")
        assert x1 > x0 + 0.05, (x0, x1)  # still going: the last /cmd_vel holds
        ros_tool(env, "rosservice", "call", "/stop_base")
        time.sleep(1.0)
        twist = ros_tool(env, "rostopic", "echo", "-n", "1", "/odom/twist/twist/linear")
        assert abs(number_field(twist, "x")) < 0.02, twist
        watch.assert_loopback_only()
        launch.send_signal(signal.SIGINT)
        launch.wait(60)
        watch.stop()
        watch.assert_all_gone()
    finally:
        kill_unfinished(launch, master)


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_a_controller_gets_frames_on_request_and_a_viewer_the_stream(tmp_path):
    """The server's camera (RosQbo) stays subscribed and asks for each image: the
    simulated camera sends it that frame, stamped after the request, and nothing while
    it asks for none; a viewer that never asks (`rostopic echo`) gets the capped stream."""
    with standing_node(tmp_path, "open_space") as (node, env):
        client = subprocess.run([sys.executable, "-m", "tests.support.camera_client",
                                 "--images", "5", "--idle", "1.5"], cwd=REPO, env=env,
                                capture_output=True, text=True, timeout=120)
        assert client.returncode == 0, client.stderr[-3000:]
        got = json.loads(client.stdout.splitlines()[-1])
        assert got["stamps"] == sorted(set(got["stamps"])), got  # a new frame each time
        # one frame a request (a second only if a request went unanswered for 0.25 s)
        assert 5 <= got["while_asking"] <= 10 and got["while_idle"] == 0, got
        viewer = ros_tool(env, "rostopic", "echo", "-n", "3", "/stereo/left/image_raw/header")
        assert viewer.count("frame_id: \"left_camera_frame\"") == 3, viewer
        node.send_signal(signal.SIGTERM)
        assert node.wait(30) == 0


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_qbo_sim_node_takes_ros_remappings(tmp_path):
    with standing_node(tmp_path, "open_space", "cmd_vel:=/qbo/cmd_vel") as (node, env):
        info = ros_tool(env, "rostopic", "info", "/qbo/cmd_vel")
        assert "/qbo_sim" in info.split("Subscribers:")[1], info
        assert ros_tool(env, "rosparam", "get", "/use_sim_time").strip() == "true"
        node.send_signal(signal.SIGTERM)
        assert node.wait(30) == 0


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_a_ros_episode_is_live_for_a_foxglove_viewer(tmp_path):
    """`qbo serve --robot ros --live`: a viewer sees the body move in robot time (not
    held back: the node's clock is the pace) and the wire lines; stopped, the episode's
    file is whole and nothing is left."""
    errors = (tmp_path.parent / f"{tmp_path.name}-serve.err").open("w")
    server = subprocess.Popen([*QBO, "serve", "experiment1", "--robot", "ros", "--port", "0",
                               "--out", str(tmp_path), "--runs", "1", "--live",
                               "--live-port", "0", "--no-pictures"], cwd=REPO, env=ros_env(),
                              stdout=subprocess.PIPE, stderr=errors, text=True)
    watch = ProcessWatch(server)
    try:
        lines = [server.stdout.readline(), server.stdout.readline()]
        assert lines[1].startswith("qbo serve: live view on ws://127.0.0.1:"), lines
        threading.Thread(target=server.stdout.read, daemon=True).start()
        host, port = lines[0].split()[4].rsplit(":", 1)
        live_port = int(lines[1].split()[5].rsplit(":", 1)[1])
        listening = {c.laddr[0] for p in [psutil.Process(server.pid),
                                          *psutil.Process(server.pid).children(recursive=True)]
                     for c in p.net_connections("inet") if c.status == psutil.CONN_LISTEN}
        assert listening == {"127.0.0.1"}, listening
        with LiveClient(live_port) as viewer:
            viewer.await_channels(["/tf", "/log"])
            viewer.subscribe(["/tf", "/log"])
            client = connect_and_wait_for_node((host, int(port)), watch)
            client.sendall(b"search_Qbo(0.0)\n")  # a scan: seconds of robot time
            got = viewer.receive(60, timeout_s=60)
            server.send_signal(signal.SIGINT)
            wait_or_show_stacks(server, 60, tmp_path)
            client.close()
        assert server.returncode == 130
    finally:
        kill_unfinished(server)
        watch.stop()
    stamps = [t for topic, t, _ in got if topic == "/tf"]
    # in robot time, which a ROS body reads from /odom: two ticks may share a stamp
    assert len(stamps) > 10 and stamps == sorted(stamps), stamps[:20]
    assert "client: search_Qbo(0.0)" in [m.message for topic, _, m in got if topic == "/log"]
    watch.assert_all_gone()
    _, messages = read_mcap(tmp_path / "run.mcap")
    assert messages["/log"][-1][1].message == "end: interrupted"
