"""What the ROS tests share (tests/test_ros_*.py): the processes of a ROS run, watched.

A master, the simulated Q.bo node, the server and decide.pl, each in its own process on
127.0.0.1 (server/ros, server/ros/node/sim_node.py).  Nothing is mocked.  Every test that
starts processes also checks that none is left behind, and what they listen on:
loopback only.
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

from server.ros.client.session import free_port

REPO = Path(__file__).resolve().parents[2]


QBO = [sys.executable, "-m", "server.cli"]


ROS_TOPICS = {"/cmd_vel", "/odom", "/cmd_joints", "/joint_states",
              "/distance_sensors_state/front_left_srf10",
              "/distance_sensors_state/front_right_srf10", "/stereo/left/image_raw",
              "/tf", "/tf_static", "/stereo/left/camera_info"}  # what rviz replays too


ROS_PROCESS_MARKS = ("server.ros.client.master", "server.ros.node")


# Free-running runs over ROS are capped at twice real time.  Free, the node's physics
# outran a server that shared a busy machine with other work: its sonar readings came
# late, and experiment 2 drove into the placed obstacle (3 contacts, with two other test
# workers beside it).  A real Q.bo runs at 1x; at 2x the server keeps up with a node that
# gets a third of a core.  The runs that must equal --robot sim's go in lockstep.
PACE = ["--real-time-factor", "2"]


def ros_env(**extra: str) -> dict[str, str]:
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
                    # the latest: a child caught between fork and exec still shows its
                    # parent's command line (seen under load: the master looked like qbo)
                    if command:
                        self.seen[process.pid] = command
                    for connection in process.net_connections(kind="inet"):
                        if connection.status == psutil.CONN_LISTEN:
                            self.listening.add((connection.laddr.ip, connection.laddr.port,
                                                command))
                except psutil.Error:
                    continue
            time.sleep(0.05)

    def ros_processes(self) -> dict[int, str]:
        return {pid: command for pid, command in dict(self.seen).items()  # a copy: it grows
                if any(mark in command for mark in ROS_PROCESS_MARKS)}

    def wait_for(self, mark: str, within_s: float = 30.0) -> str:
        """The command line of the first ROS process whose command has `mark`, once the
        watch has seen it (a process that its parent has just started may not be yet)."""
        give_up = time.monotonic() + within_s
        while not (found := [c for c in self.ros_processes().values() if mark in c]):
            if time.monotonic() > give_up:
                raise AssertionError(f"no {mark} process seen in {within_s:g} s: {self.seen}")
            time.sleep(0.05)
        return found[0]

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5)

    def assert_all_gone(self, within_s: float = 10.0) -> None:
        give_up = time.monotonic() + within_s
        left = {}
        while time.monotonic() < give_up:
            left = {pid: command for pid, command in self.seen.items()
                    if alive(pid) and pid != os.getpid()}
            if not left:
                return
            time.sleep(0.1)
        raise AssertionError(f"processes left behind: {left}")

    def assert_loopback_only(self) -> None:
        elsewhere = [entry for entry in self.listening if not entry[0].startswith("127.")]
        assert not elsewhere, f"listening beyond loopback: {elsewhere}"


def alive(pid: int) -> bool:
    try:
        return psutil.Process(pid).status() != psutil.STATUS_ZOMBIE
    except psutil.NoSuchProcess:
        return False


def qbo_run(args: list[str], out: Path, env: dict[str, str] | None = None,
             timeout_s: float = 240) -> tuple[subprocess.CompletedProcess, ProcessWatch]:
    """`qbo run ARGS --out OUT`, watched; without pictures, which no ROS test reads."""
    process = subprocess.Popen([*QBO, "run", *args, "--out", str(out), "--no-pictures"],
                               cwd=REPO, env=env or ros_env(), stdout=subprocess.PIPE,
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
        kill_unfinished(process)
        watch.stop()
    return subprocess.CompletedProcess(process.args, process.returncode, stdout, stderr), watch


def event_kinds(out: Path) -> list[str]:
    return [event["kind"] for event in json.loads((out / "summary.json").read_text())["events"]]


def operators(out: Path) -> list[str]:
    return [json.loads(line)["operator"]
            for line in (out / "trace.jsonl").read_text().splitlines()]


# what only the wall clock and the ROS plumbing change in a record
WALL_CLOCK_KEYS = {"wall_time_s", "wall_time_split_s", "ros_timing"}


def assert_same_run(ros: Path, sim: Path) -> None:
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


def serve_watched(tmp_path: Path, *extra: str
                  ) -> tuple[subprocess.Popen, ProcessWatch, tuple[str, int]]:
    errors = (tmp_path.parent / f"{tmp_path.name}-serve.err").open("w")  # never a full pipe
    server = subprocess.Popen([*QBO, "serve", "experiment1", "--robot", "ros", "--port", "0",
                               "--out", str(tmp_path), "--runs", "1", "--no-mcap", *extra],
                              cwd=REPO, env=ros_env(), stdout=subprocess.PIPE, stderr=errors,
                              text=True)
    watch = ProcessWatch(server)
    line = server.stdout.readline()
    assert line.startswith("qbo serve: listening on"), line
    threading.Thread(target=server.stdout.read, daemon=True).start()
    host, port = line.split()[4].rsplit(":", 1)
    return server, watch, (host, int(port))


def wait_or_show_stacks(server: subprocess.Popen, seconds: float, tmp_path: Path) -> None:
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
def interrupted_at_the_end(server: subprocess.Popen, watch: ProcessWatch, tmp_path: Path):
    """The block, then SIGINT to the server and its exit awaited (its stacks shown if
    it hangs); whatever happened, the server killed by its pid if still running and the
    watch stopped."""
    try:
        yield
        server.send_signal(signal.SIGINT)
        wait_or_show_stacks(server, 60, tmp_path)
    finally:
        kill_unfinished(server)
        watch.stop()


def connect_and_wait_for_node(address, watch: ProcessWatch) -> socket.socket:
    client = socket.create_connection(address, timeout=30)
    client.recv(64)  # the first sensor block: the mission's node is up
    give_up = time.monotonic() + 30
    while not any("server.ros.node" in c for c in watch.ros_processes().values()):
        assert time.monotonic() < give_up, f"no node was seen: {watch.seen}"
        time.sleep(0.05)
    return client


def own_master(tmp_path: Path) -> tuple[subprocess.Popen, dict[str, str]]:
    """A master of the test's own on 127.0.0.1 (stopped by its pid by the caller)."""
    port = free_port()
    env = ros_env(ROS_MASTER_URI=f"http://127.0.0.1:{port}/", ROS_IP="127.0.0.1",
               ROS_HOME=str(tmp_path / "ros-home"), ROS_PACKAGE_PATH=str(REPO))
    master = subprocess.Popen([sys.executable, "-m", "server.ros.client.master", "--parent",
                               str(os.getpid()), "--port", str(port)], cwd=REPO, env=env,
                              stdout=subprocess.DEVNULL)
    await_master(port)
    return master, env


@contextlib.contextmanager
def standing_node(tmp_path: Path, scenario: str, *flags: str):
    """`qbo sim-node SCENARIO FLAGS` standing on a master of the test's own, as a user
    starts one: (the node, its environment) once it is ready; both stopped by their
    pids after, whatever the test did."""
    master, env = own_master(tmp_path)
    node = None
    try:
        node = subprocess.Popen([*QBO, "sim-node", scenario, *flags, "--parent",
                                 str(os.getpid())], cwd=REPO, env=env,
                                stdout=subprocess.PIPE, text=True)
        assert node.stdout.readline().startswith("qbo_sim: ready")
        yield node, env
    finally:
        for process in (node, master):
            if process is not None and process.poll() is None:
                process.terminate()
                with contextlib.suppress(subprocess.TimeoutExpired):
                    process.wait(10)
        kill_unfinished(node, master)


def ros_tool(env: dict[str, str], *command: str) -> str:
    done = subprocess.run(list(command), env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, f"{command}: {done.stderr}"
    return done.stdout


def number_field(text: str, name: str) -> float:
    """A number of `rostopic echo`'s YAML: the first `name: value` line."""
    return float(next(line.split(":", 1)[1] for line in text.splitlines()
                      if line.strip().startswith(f"{name}:")))


def await_master(port: int) -> None:
    give_up = time.monotonic() + 15
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=1).close()
            return
        except OSError:
            assert time.monotonic() < give_up, "the master did not come up"
            time.sleep(0.05)


def kill_unfinished(*processes: subprocess.Popen | None) -> None:
    """What a test started and did not see end, killed by its pid and waited for (a
    test's `finally`: a failed assertion must not leave a master or a node behind)."""
    for process in processes:
        if process is not None and process.poll() is None:
            process.kill()
            process.wait()
