"""The ROS processes of a run, started for it and stopped by their pid.

`RosSession` is this process's place on a ROS master: with `own_master` it starts one
(server/ros/client/master.py) on a free 127.0.0.1 port with /use_sim_time set, else it attaches
to the master of ROS_MASTER_URI (a real robot's).  Either way it makes this process's one
node (`rospy.init_node`, which would retry for ever without a master, so the master is
asked first).  `SimNode` is the simulated Q.bo (server/ros/node/) in a process of its own.

Every process started here runs in a session of its own (a terminal's Ctrl-C reaches the
run only, which stops them in order), ends with its parent if the parent is killed
outright (sim/host/lifetime.py), and is stopped by its pid: SIGTERM, then SIGKILL.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import threading
import time
import xmlrpc.client
from pathlib import Path

from server.ros.errors import RobotLost, RosError, RosSetupError
from sim.scenario import Scenario
from sim.scenario_file import dump_scenario

MASTER_START_S = 15.0  # wall seconds a master or node may take to come up
STOP_S = 5.0  # wall seconds between SIGTERM and SIGKILL
NODE_NAME = "qbo_server"


def ros_available() -> str | None:
    """Why ROS 1 cannot be used from this Python, or None when it can."""
    try:
        import rospy  # noqa: F401
    except ImportError as exc:
        return (f"rospy does not import ({exc}): ROS 1 comes from Debian's packages for "
                f"/usr/bin/python3 (make setup installs them and makes .venv from it); "
                f"this is {sys.executable}")
    return None


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


class Process:
    """A child process stopped by its pid: SIGTERM, then SIGKILL after STOP_S."""

    def __init__(self, name: str, command: list[str], env: dict[str, str], **popen):
        self.name = name
        self.popen = subprocess.Popen(command, env=env, start_new_session=True, **popen)
        self.pid = self.popen.pid

    def alive(self) -> bool:
        return self.popen.poll() is None

    def stop(self) -> None:
        if not self.alive():
            return
        self.popen.terminate()
        try:
            self.popen.wait(STOP_S)
        except subprocess.TimeoutExpired:
            self.popen.kill()
            self.popen.wait()


def master_answers(uri: str, timeout_s: float = 1.0) -> bool:
    """A ROS master answers at `uri` within `timeout_s` seconds."""
    class Transport(xmlrpc.client.Transport):
        def make_connection(self, host):
            connection = super().make_connection(host)
            connection.timeout = timeout_s
            return connection

    try:
        code, _, _ = xmlrpc.client.ServerProxy(uri, transport=Transport()).getPid("/qbo")
    except (OSError, xmlrpc.client.Error):
        return False
    return code == 1


def _node_master_uri() -> str:
    """The master this process's ROS node is on, asked of the node itself (ROS's slave
    API, getMasterUri): rospy keeps one node per process, so this process keeps no copy."""
    import rospy

    _code, _message, uri = xmlrpc.client.ServerProxy(rospy.get_node_uri()).getMasterUri(
        "/" + NODE_NAME)
    return uri


class RosSession:
    """This process's node on a ROS master, and the master too when it is ours.

    Use it as a context manager; on exit the processes it started are stopped."""

    def __init__(self, *, own_master: bool):
        self.own_master = own_master
        self.processes: list[Process] = []
        self._standing: SimNode | None = None  # the simulated Q.bo kept between missions
        self._standing_used = False  # it ran a mission since its world was new
        self._home = Path(tempfile.mkdtemp(prefix="qbo-ros-")) if own_master else None
        if own_master:
            port = free_port()
            self.master_uri = f"http://127.0.0.1:{port}/"
            self.env = {**os.environ, "ROS_MASTER_URI": self.master_uri,
                        "ROS_IP": "127.0.0.1", "ROS_HOME": str(self._home)}
            self.env.pop("ROS_HOSTNAME", None)  # ROS_IP says where to listen: loopback
        else:
            self.master_uri = os.environ.get("ROS_MASTER_URI", "")
            if not self.master_uri:
                raise RosSetupError("no ROS master to attach to: set ROS_MASTER_URI (a robot's "
                                    "master), or let qbo start its own with --ros-sim")
            self.env = dict(os.environ)

    def __enter__(self) -> RosSession:
        try:
            if self.own_master:
                self._start_master()
            elif not master_answers(self.master_uri, 3.0):
                raise RosSetupError(f"no ROS master answers at ROS_MASTER_URI={self.master_uri} "
                                    "(start the robot's, or unset it: qbo starts its own)")
            self._init_node()
        except BaseException:
            self.close()
            raise
        return self

    def __exit__(self, *exc_info) -> None:
        self.close()

    def _start_master(self) -> None:
        import rosgraph

        command = [sys.executable, "-m", "server.ros.client.master", "--parent", str(os.getpid()),
                   "--port", self.master_uri.rsplit(":", 1)[1].strip("/")]
        master = Process("rosmaster", command, self.env, stdout=subprocess.DEVNULL)
        self.processes.append(master)
        give_up = time.monotonic() + MASTER_START_S
        while not master_answers(self.master_uri, 0.5):
            if not master.alive():
                raise RosError(f"the ROS master exited (code {master.popen.returncode})")
            if time.monotonic() > give_up:
                raise RosError(f"the ROS master did not answer within {MASTER_START_S:g} s")
            time.sleep(0.05)
        # before any node starts: nodes read it once, at init_node
        rosgraph.Master("/qbo", master_uri=self.master_uri).setParam("/use_sim_time", True)

    def _init_node(self) -> None:
        import rospy

        for key in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOME"):
            if key in self.env:
                os.environ[key] = self.env[key]
        if self.own_master:
            os.environ.pop("ROS_HOSTNAME", None)
        if rospy.core.is_initialized():  # one node per process: a later session reuses it
            node_master = _node_master_uri()
            if node_master != self.master_uri:
                raise RosError(f"this process's ROS node is on {node_master}, not on "
                               f"{self.master_uri}: one node per process")
            return
        rospy.init_node(NODE_NAME, anonymous=True, disable_signals=True)

    def start_sim(self, scenario: Scenario, interface_file: Path | None = None,
                  real_time_factor: float | None = None, *, lockstep: bool = False) -> SimNode:
        """The simulated Q.bo of `scenario`, its clock going on from this process's."""
        import rospy

        self.processes = [process for process in self.processes if process.alive()]
        node = SimNode(scenario, self.env, interface_file,
                       start_time_s=max(1.0, rospy.get_time()),
                       real_time_factor=real_time_factor, lockstep=lockstep)
        self.processes.append(node.process)
        return node

    def standing_sim(self, scenario: Scenario, interface_file: Path | None = None,
                     real_time_factor: float | None = None, *,
                     lockstep: bool = False) -> SimNode:
        """The simulated Q.bo that stays up between missions (its /clock runs, its
        topics are there for `rostopic` while no program drives it): started if there is
        none or it died."""
        if self._standing is None or not self._standing.process.alive():
            self._standing = self.start_sim(scenario, interface_file, real_time_factor,
                                            lockstep=lockstep)
            self._standing_used = False
        return self._standing

    def sim_for_mission(self, scenario: Scenario, interface_file: Path | None = None,
                        real_time_factor: float | None = None, *,
                        lockstep: bool = False) -> SimNode:
        """The standing node for a new mission, its world reset to the scenario's start
        when an earlier mission ran in it (as Gazebo's reset_world)."""
        node = self.standing_sim(scenario, interface_file, real_time_factor, lockstep=lockstep)
        if self._standing_used:
            node.reset_world()
        self._standing_used = True
        return node

    def drop_sim(self) -> None:
        """Stop the standing node (it lost its robot): the next mission gets a new one."""
        if self._standing is not None:
            self._standing.stop()
            self._standing = None

    def close(self) -> None:
        """Stop every process started here, the newest first (the master last)."""
        for process in reversed(self.processes):
            process.stop()
        self.processes.clear()
        if self._home is not None:
            shutil.rmtree(self._home, ignore_errors=True)


class SimNode:
    """server/ros/node/sim_node.py in a process of its own; ready once it publishes."""

    def __init__(self, scenario: Scenario, env: dict[str, str], interface_file: Path | None,
                 *, start_time_s: float, real_time_factor: float | None,
                 lockstep: bool = False):
        from server.ros.node_protocol import NodeOptions

        options = NodeOptions(interface_file=interface_file, start_time_s=start_time_s,
                              real_time_factor=real_time_factor, paused=True,
                              lockstep=lockstep, parent=os.getpid())
        command = [sys.executable, "-m", "server.ros.node", *options.argv()]
        self.process = Process("qbo_sim", command, env, stdin=subprocess.PIPE,
                               stdout=subprocess.PIPE, text=True)
        self.process.popen.stdin.write(dump_scenario(scenario))
        self.process.popen.stdin.close()
        self._await_ready()

    def _await_ready(self) -> None:
        from server.ros.interface import NODE_READY

        ready = threading.Event()

        def read() -> None:
            for line in self.process.popen.stdout:
                if line.startswith(NODE_READY):
                    ready.set()
            with contextlib.suppress(OSError):
                self.process.popen.stdout.close()

        threading.Thread(target=read, daemon=True, name="qbo-sim-stdout").start()
        give_up = time.monotonic() + MASTER_START_S
        while not ready.wait(0.05):
            if not self.process.alive():
                raise RosError(f"the simulated Q.bo node exited (code "
                               f"{self.process.popen.returncode}); its errors are above")
            if time.monotonic() > give_up:
                self.process.stop()
                raise RosError(f"the simulated Q.bo node was not ready within "
                               f"{MASTER_START_S:g} s")

    def reset_world(self) -> None:
        """The node's world anew (server/ros/node/sim_node.py's reset_world service), paused."""
        import rospy
        from std_srvs.srv import Empty

        from server.ros.interface import SIM_RESET_WORLD

        try:
            rospy.wait_for_service(SIM_RESET_WORLD, timeout=MASTER_START_S)
            rospy.ServiceProxy(SIM_RESET_WORLD, Empty)()
        except (rospy.ROSException, rospy.ServiceException) as exc:
            raise RobotLost(f"the simulated Q.bo did not reset its world: {exc}") from exc

    def stop(self) -> None:
        self.process.stop()

