"""The ROS 1 backend for real: a master, the simulated Q.bo node, the server and decide.pl,
each in its own process on 127.0.0.1 (server/ros, sim/ros_node.py).  Nothing is mocked.

Every test that starts processes also checks that none is left behind, and what they
listen on: loopback only.
"""

from __future__ import annotations

import contextlib
import difflib
import json
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import psutil
import pytest

from server.ros.session import free_port
from sim.robot import SONAR_MAX_M
from sim.ros_interface import (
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
from tests.mcap_files import read_mcap
from tests.viewers import LiveClient

REPO = Path(__file__).resolve().parents[1]
QBO = [sys.executable, "-m", "server.cli"]
ROS_TOPICS = {"/cmd_vel", "/odom", "/cmd_joints", "/joint_states",
              "/distance_sensors_state/front_left_srf10",
              "/distance_sensors_state/front_right_srf10", "/stereo/left/image_raw",
              "/tf", "/tf_static", "/stereo/left/camera_info"}  # what rviz replays too
ROS_PROCESS_MARKS = ("server.ros.master", "sim.ros_node")
# Free-running runs over ROS are capped at twice real time.  Free, the node's physics
# outran a server that shared a busy machine with other work: its sonar readings came
# late, and experiment 2 drove into the placed obstacle (3 contacts, with two other test
# workers beside it).  A real Q.bo runs at 1x; at 2x the server keeps up with a node that
# gets a third of a core.  The runs that must equal --robot sim's go in lockstep.
PACE = ["--real-time-factor", "2"]


def _env(**extra: str) -> dict[str, str]:
    env = {key: value for key, value in os.environ.items() if not key.startswith("ROS_")}
    return {**env, **extra}


class ProcessWatch:
    """Watches a process tree while it runs: every descendant seen and what it listens on."""

    def __init__(self, root: subprocess.Popen):
        self.root = root
        self.seen: dict[int, str] = {}  # pid -> command line
        self.listening: set[tuple[str, int, str]] = set()  # (ip, port, command line)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()

    def _watch(self) -> None:
        while not self._stop.is_set():
            try:
                tree = [psutil.Process(self.root.pid),
                        *psutil.Process(self.root.pid).children(recursive=True)]
            except psutil.NoSuchProcess:
                return
            for process in tree:
                try:
                    command = " ".join(process.cmdline())
                    self.seen.setdefault(process.pid, command)
                    for connection in process.net_connections(kind="inet"):
                        if connection.status == psutil.CONN_LISTEN:
                            self.listening.add((connection.laddr.ip, connection.laddr.port,
                                                command))
                except psutil.Error:
                    continue
            time.sleep(0.05)

    def ros_processes(self) -> dict[int, str]:
        return {pid: command for pid, command in self.seen.items()
                if any(mark in command for mark in ROS_PROCESS_MARKS)}

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5)

    def assert_all_gone(self, within_s: float = 10.0) -> None:
        give_up = time.monotonic() + within_s
        left = {}
        while time.monotonic() < give_up:
            left = {pid: command for pid, command in self.seen.items()
                    if _alive(pid) and pid != os.getpid()}
            if not left:
                return
            time.sleep(0.1)
        raise AssertionError(f"processes left behind: {left}")

    def assert_loopback_only(self) -> None:
        elsewhere = [entry for entry in self.listening if not entry[0].startswith("127.")]
        assert not elsewhere, f"listening beyond loopback: {elsewhere}"


def _alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def _qbo_run(args: list[str], out: Path, env: dict[str, str] | None = None,
             timeout_s: float = 240) -> tuple[subprocess.CompletedProcess, ProcessWatch]:
    process = subprocess.Popen([*QBO, "run", *args, "--out", str(out)], cwd=REPO,
                               env=env or _env(), stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True)
    watch = ProcessWatch(process)
    try:
        stdout, stderr = process.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired as late:  # what the robot and the program did
        process.kill()
        stdout, stderr = process.communicate()
        raise AssertionError(f"qbo run {' '.join(args)} still ran after {timeout_s:g} s; "
                             f"its transcript:\n{stdout[-6000:]}\n{stderr[-3000:]}") from late
    finally:
        if process.poll() is None:
            process.kill()
        watch.stop()
    return subprocess.CompletedProcess(process.args, process.returncode, stdout, stderr), watch


def _events(out: Path) -> list[str]:
    return [event["kind"] for event in json.loads((out / "summary.json").read_text())["events"]]


def _operators(out: Path) -> list[str]:
    return [json.loads(line)["operator"]
            for line in (out / "trace.jsonl").read_text().splitlines()]


# what only the wall clock and the ROS plumbing change in a record
WALL_CLOCK_KEYS = {"wall_time_s", "wall_time_split_s", "ros_timing"}


def _assert_same_run(ros: Path, sim: Path) -> None:
    """The transcript line for line (robot time, who, what) and the summary key for
    key, but for the wall clock's numbers."""
    def kept(summary: dict) -> dict:
        return {key: value for key, value in summary.items() if key not in WALL_CLOCK_KEYS}

    def lines(folder: Path) -> list[str]:  # without the first column, the wall clock's
        return [line.split("\t", 1)[1] for line in
                (folder / "transcript.txt").read_text().splitlines()]

    ros_lines, sim_lines = lines(ros), lines(sim)
    assert ros_lines == sim_lines, "\n".join(difflib.unified_diff(
        sim_lines, ros_lines, "--robot sim", "--robot ros --lockstep", lineterm=""))
    ros_summary, sim_summary = (kept(json.loads((folder / "summary.json").read_text()))
                                for folder in (ros, sim))
    assert ros_summary == sim_summary, {key: (ros_summary.get(key), sim_summary.get(key))
                                        for key in ros_summary | sim_summary
                                        if ros_summary.get(key) != sim_summary.get(key)}


# ---------------------------------------------------------------- the interface as data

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


# ---------------------------------------------------------------- whole runs over ROS

@pytest.mark.ros
@pytest.mark.slow
# lockstep: no load changes what it does, so it needs no turn of its own in the
# "ros" group (its master and node are its own, on free ports)
def test_experiment1_in_lockstep_over_ros_is_the_run_of_sim(tmp_path, shared_runs):
    """In lockstep the node's world moves only at the server's requests: however busy
    the machine, the run over ROS (master, node, bag) is --robot sim's, transcript and
    summary, to the last digit."""
    sim = shared_runs("experiment1")  # --robot sim, seed 1, decide.pl
    assert sim.exit_code == 0, (sim.folder / "transcript.txt").read_text()
    ros, watch = _qbo_run(["experiment1", "--robot", "ros", "--lockstep"], tmp_path / "ros")
    assert ros.returncode == 0, f"{ros.stdout[-3000:]}\n{ros.stderr[-3000:]}"
    _assert_same_run(tmp_path / "ros", sim.folder)
    summary = json.loads((tmp_path / "ros" / "summary.json").read_text())
    assert summary["reached"] and summary["collisions"] == 0
    odom = summary["ros_timing"]["odom"]  # every /odom of the node's ticks in the bag
    assert odom["heard"] == odom["published"] > 1000, odom
    # the rosbag, read back by rosbag's own `rosbag info`
    bag = tmp_path / "ros" / "episode.bag"
    assert bag.exists() and not bag.with_name("episode.bag.active").exists()
    info = subprocess.run(["rosbag", "info", "--yaml", str(bag)], capture_output=True,
                          text=True, timeout=60, env=_env())
    assert info.returncode == 0, info.stderr
    assert {line.split(":", 1)[1].strip() for line in info.stdout.splitlines()
                          if line.strip().startswith("- topic:")} >= ROS_TOPICS, info.stdout
    # a master and a node were started, listened on loopback only, and are gone
    commands = list(watch.ros_processes().values())
    assert any("server.ros.master" in c for c in commands), watch.seen
    assert any("sim.ros_node" in c for c in commands), watch.seen
    assert watch.listening, "nothing was seen listening"
    watch.assert_loopback_only()
    watch.assert_all_gone()


@pytest.mark.ros
@pytest.mark.slow
# lockstep: no load changes what it does, so it needs no turn of its own in the
# "ros" group (its master and node are its own, on free ports)
def test_experiment2_in_lockstep_reaches_after_the_placed_obstacle_as_sim(tmp_path,
                                                                          shared_runs):
    sim = shared_runs("experiment2")
    ros, watch = _qbo_run(["experiment2", "--robot", "ros", "--no-mcap", "--lockstep"],
                          tmp_path)
    assert ros.returncode == 0, f"{ros.stdout[-3000:]}\n{ros.stderr[-3000:]}"
    _assert_same_run(tmp_path, sim.folder)
    events = _events(tmp_path)
    assert events[:2] == ["target_found", "obstacle_placed"], events
    assert events[-1] == "reached" and "obstacle_avoided" in events, events
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["collisions"] == 0, summary["contacts"]
    import rosbag

    with rosbag.Bag(str(tmp_path / "episode.bag")) as bag:  # the placed obstacle is in it
        placed = [json.loads(m.data) for _, m, _ in bag.read_messages(["/qbo_sim/place_obstacle"])]
        worlds = [json.loads(m.data) for _, m, _ in bag.read_messages(["/qbo_sim/world"])]
    assert len(placed) == 1 and any(o["placed"] for o in worlds[-1]["obstacles"]), worlds
    watch.assert_all_gone()


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_an_empty_room_with_the_driver_s_silent_sonars_starts_and_reaches(tmp_path):
    """The real driver publishes a sonar reading only when something echoes, and so
    does the simulated node by default: in open space the sonars are mostly silent.
    The run starts anyway (it never waits for an echo) and reaches the target."""
    import rosbag

    ros, watch = _qbo_run(["open_space", "--robot", "ros", *PACE], tmp_path)
    assert ros.returncode == 0, f"{ros.stdout[-3000:]}\n{ros.stderr[-3000:]}"
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["reached"] and summary["collisions"] == 0, summary["events"]
    with rosbag.Bag(str(tmp_path / "episode.bag")) as bag:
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


# ---------------------------------------------------------------- stopping, by pid

def _serve(tmp_path: Path) -> tuple[subprocess.Popen, ProcessWatch, tuple[str, int]]:
    errors = (tmp_path.parent / f"{tmp_path.name}-serve.err").open("w")  # never a full pipe
    server = subprocess.Popen([*QBO, "serve", "experiment1", "--robot", "ros", "--port", "0",
                               "--out", str(tmp_path), "--episodes", "1", "--no-mcap"],
                              cwd=REPO, env=_env(), stdout=subprocess.PIPE, stderr=errors,
                              text=True)
    watch = ProcessWatch(server)
    line = server.stdout.readline()
    assert line.startswith("qbo serve: listening on"), line
    threading.Thread(target=server.stdout.read, daemon=True).start()
    host, port = line.split()[4].rsplit(":", 1)
    return server, watch, (host, int(port))


def _wait_or_show_stacks(server: subprocess.Popen, seconds: float, tmp_path: Path) -> None:
    """The server's exit, or a failure that shows where each of its threads was stuck
    (`qbo` prints its stacks on SIGUSR1) and what it said on stderr."""
    try:
        server.wait(seconds)
    except subprocess.TimeoutExpired:
        server.send_signal(signal.SIGUSR1)
        time.sleep(2)
        said = (tmp_path.parent / f"{tmp_path.name}-serve.err").read_text()
        raise AssertionError(f"the server did not exit within {seconds:g} s of the signal; "
                             f"its stacks and stderr:\n{said[-8000:]}") from None


@contextlib.contextmanager
def _interrupted_at_the_end(server: subprocess.Popen, watch: ProcessWatch, tmp_path: Path):
    """The block, then SIGINT to the server and its exit awaited (its stacks shown if
    it hangs); whatever happened, the server killed by its pid if still running and the
    watch stopped."""
    try:
        yield
        server.send_signal(signal.SIGINT)
        _wait_or_show_stacks(server, 60, tmp_path)
    finally:
        if server.poll() is None:
            server.kill()
        watch.stop()


def _connect_and_wait_for_node(address, watch: ProcessWatch) -> socket.socket:
    client = socket.create_connection(address, timeout=30)
    client.recv(64)  # the first sensor block: the mission's node is up
    give_up = time.monotonic() + 30
    while not any("sim.ros_node" in c for c in watch.ros_processes().values()):
        assert time.monotonic() < give_up, f"no node was seen: {watch.seen}"
        time.sleep(0.05)
    return client


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_master_and_the_node_and_keeps_the_record(tmp_path, stop):
    server, watch, address = _serve(tmp_path)
    try:
        client = _connect_and_wait_for_node(address, watch)
        client.sendall(b"looking_Qbo\n")
        client.recv(64)
        server.send_signal(stop)
        _wait_or_show_stacks(server, 60, tmp_path)
        client.close()
    finally:
        if server.poll() is None:
            server.kill()
        watch.stop()
    assert len(watch.ros_processes()) == 2, watch.seen  # the master and the node
    watch.assert_all_gone()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "interrupted", summary
    assert (tmp_path / "episode.bag").exists()


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_a_killed_server_takes_the_master_and_the_node_with_it(tmp_path):
    server, watch, address = _serve(tmp_path)
    try:
        client = _connect_and_wait_for_node(address, watch)
        server.kill()  # SIGKILL: nothing of the server runs to stop them
        server.wait(30)
        client.close()
    finally:
        watch.stop()
    assert len(watch.ros_processes()) == 2, watch.seen
    watch.assert_all_gone()
    assert (tmp_path / "episode.bag.active").exists()  # as `rosbag record` leaves it


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_a_node_that_dies_ends_its_episode_and_the_next_client_gets_a_fresh_one(tmp_path):
    errors = (tmp_path.parent / f"{tmp_path.name}-serve.err").open("w")
    server = subprocess.Popen([*QBO, "serve", "experiment1", "--robot", "ros", "--port", "0",
                               "--out", str(tmp_path), "--no-mcap"], cwd=REPO, env=_env(),
                              stdout=subprocess.PIPE, stderr=errors, text=True)
    watch = ProcessWatch(server)
    with _interrupted_at_the_end(server, watch, tmp_path):
        line = server.stdout.readline()
        threading.Thread(target=server.stdout.read, daemon=True).start()
        host, port = line.split()[4].rsplit(":", 1)
        first = _connect_and_wait_for_node((host, int(port)), watch)
        node = next(pid for pid, c in watch.ros_processes().items() if "sim.ros_node" in c)
        os.kill(node, signal.SIGKILL)
        first.sendall(b"search_Qbo(0.0)\n")  # the robot's time stands still: lost
        first.settimeout(60)
        while first.recv(4096):  # the server ends the episode and closes
            pass
        first.close()
        give_up = time.monotonic() + 60  # `busy` while the lost mission is put away
        while (second := socket.create_connection((host, int(port)), timeout=30)) \
                .recv(64).startswith(b"busy"):
            second.close()
            assert time.monotonic() < give_up, "the server stayed busy"
            time.sleep(0.2)
        give_up = time.monotonic() + 30
        while len(nodes := [pid for pid, c in watch.ros_processes().items()
                            if "sim.ros_node" in c]) < 2:
            assert time.monotonic() < give_up, watch.seen
            time.sleep(0.05)
        assert _alive(nodes[-1]) and not _alive(nodes[0]), watch.seen  # a fresh node
        second.close()
    said = (tmp_path.parent / f"{tmp_path.name}-serve.err").read_text()
    assert "the next client gets a fresh node" in said and "Traceback" not in said, said
    lost = json.loads((tmp_path / "episode1" / "summary.json").read_text())
    assert lost["status"] == "server_error", lost["status"]
    assert (tmp_path / "episode2").exists()
    watch.assert_all_gone()


@pytest.mark.ros
@pytest.mark.slow
# lockstep: no load changes what it does, so it needs no turn of its own in the
# "ros" group (its master and node are its own, on free ports)
def test_serve_keeps_one_node_up_and_resets_its_world_for_each_episode(tmp_path):
    """The simulated Q.bo is up before the first client (its topics and /clock are there
    for rostopic) and stays up: one node for two episodes, its world reset between them
    (/qbo_sim/reset_world, as Gazebo's), so that the second episode is the first again,
    line for line in lockstep."""
    errors = (tmp_path.parent / f"{tmp_path.name}-serve.err").open("w")
    server = subprocess.Popen([*QBO, "serve", "experiment1", "--robot", "ros", "--lockstep",
                               "--port", "0", "--out", str(tmp_path), "--episodes", "2",
                               "--no-mcap"], cwd=REPO, env=_env(), stdout=subprocess.PIPE,
                              stderr=errors, text=True)
    watch = ProcessWatch(server)
    try:
        line = server.stdout.readline()
        assert line.startswith("qbo serve: listening on"), line
        threading.Thread(target=server.stdout.read, daemon=True).start()
        host, port = line.split()[4].rsplit(":", 1)
        master = next(c for c in watch.ros_processes().values() if "server.ros.master" in c)
        env = _env(ROS_MASTER_URI=f"http://127.0.0.1:{master.split('--port ')[1].split()[0]}/")
        clock = subprocess.run(["rostopic", "echo", "-n", "1", "/clock"], env=env,
                               capture_output=True, text=True, timeout=60)
        cmd_vel = subprocess.run(["rostopic", "info", "/cmd_vel"], env=env,
                                 capture_output=True, text=True, timeout=60)
        for _ in range(2):
            program = subprocess.run(["swipl", "-g", f"top('{host}',{port})", "-t", "halt",
                                      str(REPO / "prolog" / "decide.pl")], cwd=REPO,
                                     capture_output=True, text=True, timeout=240)
            assert program.returncode == 0, program.stderr[-3000:]
        server.wait(60)
    finally:
        if server.poll() is None:
            server.kill()
        watch.stop()
    assert "secs:" in clock.stdout, clock.stderr  # published while no program drives it
    assert "/qbo_sim" in cmd_vel.stdout.split("Subscribers:")[1], cmd_vel.stdout
    assert len([c for c in watch.ros_processes().values() if "sim.ros_node" in c]) == 1, \
        watch.seen
    _assert_same_run(tmp_path / "episode2", tmp_path / "episode1")
    watch.assert_all_gone()


def test_the_ros_model_is_a_urdf_check_urdf_accepts_rooted_at_base_footprint(tmp_path):
    from sim.ros_model import robot_description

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

    from sim.ros_interface import RosInterface
    from sim.ros_model import robot_description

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


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_every_frame_the_topics_name_is_in_the_tf_tree_that_tf2_builds(tmp_path):
    """As rviz would see the simulated Q.bo: robot_description on the parameter server,
    the base's odom->base_footprint on /tf, the head's joints on /tf and the fixed
    frames on /tf_static (sim/ros_model.py: why not Debian's robot_state_publisher),
    camera_info for the eye; `rosparam`, `rostopic echo` and tf2 read them."""
    server, watch, address = _serve(tmp_path)
    with _interrupted_at_the_end(server, watch, tmp_path):
        client = _connect_and_wait_for_node(address, watch)
        master = next(c for c in watch.ros_processes().values() if "server.ros.master" in c)
        env = _env(ROS_MASTER_URI=f"http://127.0.0.1:{master.split('--port ')[1].split()[0]}/")
        frames = ["base_footprint", "base_link", "front_left_addon", "front_right_addon",
                  "left_camera_frame", "head_pan_link", "head_tilt_link"]
        tf = subprocess.run([sys.executable, "-m", "tests.tf_frames", "--target", "odom",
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


# ---------------------------------------------------------------- a robot of its own master

@pytest.mark.ros
@pytest.mark.slow
# lockstep: no load changes what it does, so it needs no turn of its own in the
# "ros" group (its master and node are its own, on free ports)
def test_attached_to_a_robots_master_it_ends_by_what_it_senses(tmp_path, shared_runs):
    """--no-ros-sim on ROS_MASTER_URI: what a real Q.bo gets, no ground truth.  The
    robot here is a simulated node that the test starts on its own master with `qbo
    sim-node`, as a user starts one, in lockstep: free-running, the same run beside the
    whole suite once wandered for 240 s after the target slipped out of view at 0.66 m
    (CI, stop 29), which tests the machine, not the attachment."""
    sim = shared_runs("open_space")
    master, env = _own_master(tmp_path)
    node = None
    try:
        node = subprocess.Popen([*QBO, "sim-node", "open_space", "--lockstep",
                                 "--parent", str(os.getpid())], cwd=REPO, env=env,
                                stdout=subprocess.PIPE, text=True)
        assert node.stdout.readline().startswith("qbo_sim: ready")
        run, watch = _qbo_run(["open_space", "--robot", "ros", "--no-ros-sim", "--no-mcap",
                               "--lockstep"], tmp_path / "run", env=env)
    finally:
        for process in (node, master):
            if process is not None:
                process.terminate()
                process.wait(10)
    assert run.returncode == 0, f"{run.stdout[-3000:]}\n{run.stderr[-3000:]}"
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    # no ground truth on a real robot: the record says so rather than guess
    assert summary["final_distance_m"] is None and summary["collisions"] is None, summary
    assert summary["events"][-1]["kind"] == "reached"
    # the sensed end came where --robot sim's did: the same decisions, one by one
    assert _operators(tmp_path / "run") == _operators(sim.folder)
    assert not watch.ros_processes(), "attached, the server starts no ROS process"
    watch.assert_all_gone()


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
@pytest.mark.parametrize("command", ["serve", "run"])
def test_a_robot_topic_of_another_type_is_one_line_and_exit_2(tmp_path, command):
    """rospy drops a subscription of the wrong type with a log line only; the server
    names the topic and both types instead of waiting for /odom to speak (and `qbo run`
    does not blame the decision program that lost its server)."""
    master, env = _own_master(tmp_path)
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
                                   *(["--episodes", "1"] if command == "serve" else [])],
                                  cwd=REPO, env=env, stdout=subprocess.PIPE,
                                  stderr=subprocess.PIPE, text=True)
        if command == "serve":  # the body is made for a client: it fails, the server ends
            host, address_port = server.stdout.readline().split()[4].rsplit(":", 1)
            with socket.create_connection((host, int(address_port)), timeout=30) as client:
                client.recv(64)
        _, said = server.communicate(timeout=60)
    finally:
        for process in (server, impostor, master):
            if process is not None and process.poll() is None:
                process.kill()
                process.wait()
    assert server.returncode == 2, said
    assert "/odom is std_msgs/String, not nav_msgs/Odometry" in said, said
    assert "Traceback" not in said and len(said.strip().splitlines()) == 1, said


def _own_master(tmp_path: Path) -> tuple[subprocess.Popen, dict[str, str]]:
    """A master of the test's own on 127.0.0.1 (stopped by its pid by the caller)."""
    port = free_port()
    env = _env(ROS_MASTER_URI=f"http://127.0.0.1:{port}/", ROS_IP="127.0.0.1",
               ROS_HOME=str(tmp_path / "ros-home"), ROS_PACKAGE_PATH=str(REPO))
    master = subprocess.Popen([sys.executable, "-m", "server.ros.master", "--parent",
                               str(os.getpid()), "--port", str(port)], cwd=REPO, env=env,
                              stdout=subprocess.DEVNULL)
    _await_master(port)
    return master, env


def _ros_tool(env: dict[str, str], *command: str) -> str:
    done = subprocess.run(list(command), env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, f"{command}: {done.stderr}"
    return done.stdout


def _field(text: str, name: str) -> float:
    """A number of `rostopic echo`'s YAML: the first `name: value` line."""
    return float(next(line.split(":", 1)[1] for line in text.splitlines()
                      if line.strip().startswith(f"{name}:")))


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_roslaunch_starts_a_simulated_qbo_that_runs_on_its_own(tmp_path):
    """`roslaunch qbo_prolog qbo_sim.launch`: /clock runs with no episode, the robot
    moves on `rostopic pub /cmd_vel` and keeps going (the last command holds, as the real
    base's), `rosservice call /stop_base` stops it, nothing listens beyond loopback, and
    stopped by its pid (SIGINT, as Ctrl-C) nothing is left."""
    master, env = _own_master(tmp_path)
    launch = None
    try:
        launch = subprocess.Popen(["roslaunch", "qbo_prolog", "qbo_sim.launch",
                                   "scenario:=open_space"], cwd=REPO, env=env,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        watch = ProcessWatch(launch)
        _ros_tool(env, "rostopic", "echo", "-n", "1", "/odom")  # up
        first = _field(_ros_tool(env, "rostopic", "echo", "-n", "1", "/clock"), "secs")
        time.sleep(1.5)
        later = _field(_ros_tool(env, "rostopic", "echo", "-n", "1", "/clock"), "secs")
        assert later > first, (first, later)
        _ros_tool(env, "rostopic", "pub", "-1", "/cmd_vel", "geometry_msgs/Twist",
                  "{linear: {x: 0.2}}")
        x0 = _field(_ros_tool(env, "rostopic", "echo", "-n", "1", "/odom"), "x")
        time.sleep(1.0)
        x1 = _field(_ros_tool(env, "rostopic", "echo", "-n", "1", "/odom"), "x")
        assert x1 > x0 + 0.05, (x0, x1)  # still going: the last /cmd_vel holds
        _ros_tool(env, "rosservice", "call", "/stop_base")
        time.sleep(1.0)
        twist = _ros_tool(env, "rostopic", "echo", "-n", "1", "/odom/twist/twist/linear")
        assert abs(_field(twist, "x")) < 0.02, twist
        watch.assert_loopback_only()
        launch.send_signal(signal.SIGINT)
        launch.wait(60)
        watch.stop()
        watch.assert_all_gone()
    finally:
        for process in (launch, master):
            if process is not None and process.poll() is None:
                process.kill()
                process.wait()


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_qbo_sim_node_takes_ros_remappings(tmp_path):
    master, env = _own_master(tmp_path)
    node = None
    try:
        node = subprocess.Popen([*QBO, "sim-node", "open_space", "--parent", str(os.getpid()),
                                 "cmd_vel:=/qbo/cmd_vel"], cwd=REPO, env=env,
                                stdout=subprocess.PIPE, text=True)
        assert node.stdout.readline().startswith("qbo_sim: ready")
        info = _ros_tool(env, "rostopic", "info", "/qbo/cmd_vel")
        assert "/qbo_sim" in info.split("Subscribers:")[1], info
        assert _ros_tool(env, "rosparam", "get", "/use_sim_time").strip() == "true"
        node.send_signal(signal.SIGTERM)
        assert node.wait(30) == 0
    finally:
        for process in (node, master):
            if process is not None and process.poll() is None:
                process.kill()
                process.wait()


def test_qbo_sim_node_without_a_master_is_one_line_and_exit_2():
    done = subprocess.run([*QBO, "sim-node", "open_space"], cwd=REPO,
                          env=_env(ROS_MASTER_URI=f"http://127.0.0.1:{free_port()}/"),
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2 and "no ROS master answers" in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr


def _await_master(port: int) -> None:
    give_up = time.monotonic() + 15
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return
        except OSError:
            assert time.monotonic() < give_up, "the master did not come up"
            time.sleep(0.05)


# ---------------------------------------------------------------- bad input

@pytest.mark.parametrize(("args", "said"), [
    (["--ros-sim"], "--ros-sim/--no-ros-sim: only with --robot ros"),
    (["--robot", "ros", "--real-time-factor", "0"], "--real-time-factor must be positive"),
    (["--robot", "ros", "--gui"], "--gui: with --robot ros"),
    (["--lockstep"], "--lockstep: only with --robot ros"),
    (["--robot", "ros", "--lockstep", "--real-time-factor", "2"],
     "--real-time-factor and --lockstep"),
])
def test_robot_options_that_do_not_fit_are_usage_errors(tmp_path, args, said):
    run = subprocess.run([*QBO, "run", "experiment1", *args, "--out", str(tmp_path)],
                         cwd=REPO, env=_env(), capture_output=True, text=True, timeout=60)
    assert run.returncode == 2 and said in run.stderr, run.stderr


@pytest.mark.ros
@pytest.mark.parametrize("command", ["serve", "run"])
def test_attaching_without_a_master_is_one_line_and_exit_2(tmp_path, command):
    """ROS_MASTER_URI set, as any shell that sourced a ROS setup has it, and nobody
    there: one line naming it, exit 2, no traceback (qbo run says what its server said)."""
    port = free_port()  # nobody listens there
    done = subprocess.run([*QBO, command, "experiment1", "--robot", "ros", "--no-ros-sim",
                           "--port", "0", "--out", str(tmp_path)], cwd=REPO,
                          env=_env(ROS_MASTER_URI=f"http://127.0.0.1:{port}/"),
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
                          env=_env(), capture_output=True, text=True, timeout=60)
    assert done.returncode == 2, done.stderr
    assert "rospy does not import" in done.stderr and "Traceback" not in done.stderr, \
        done.stderr


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_a_ros_episode_is_live_for_a_foxglove_viewer(tmp_path):
    """`qbo serve --robot ros --live`: a viewer sees the body move in robot time (not
    held back: the node's clock is the pace) and the wire lines; stopped, the episode's
    file is whole and nothing is left."""
    errors = (tmp_path.parent / f"{tmp_path.name}-serve.err").open("w")
    server = subprocess.Popen([*QBO, "serve", "experiment1", "--robot", "ros", "--port", "0",
                               "--out", str(tmp_path), "--episodes", "1", "--live",
                               "--live-port", "0"], cwd=REPO, env=_env(),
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
            client = _connect_and_wait_for_node((host, int(port)), watch)
            client.sendall(b"search_Qbo(0.0)\n")  # a scan: seconds of robot time
            got = viewer.receive(60, timeout_s=60)
            server.send_signal(signal.SIGINT)
            _wait_or_show_stacks(server, 60, tmp_path)
            client.close()
        assert server.returncode == 130
    finally:
        if server.poll() is None:
            server.kill()
        watch.stop()
    stamps = [t for topic, t, _ in got if topic == "/tf"]
    # in robot time, which a ROS body reads from /odom: two ticks may share a stamp
    assert len(stamps) > 10 and stamps == sorted(stamps), stamps[:20]
    assert "client: search_Qbo(0.0)" in [m.message for topic, _, m in got if topic == "/log"]
    watch.assert_all_gone()
    _, messages = read_mcap(tmp_path / "episode.mcap")
    assert messages["/log"][-1][1].message == "end: interrupted"
