"""Lockstep over ROS (`--lockstep`): experiments 1 and 2 over a master and the simulated
node are the runs of `--robot sim`, line for line; and attached to a robot's own master
(`--no-ros-sim`) the run ends by what it senses.
"""

from __future__ import annotations

import json
import subprocess
import sys
import time

import pytest
import yaml

from server.ros.interface import SIM_WORLD, RosInterface
from tests.support.ros_runs import (
    REPO,
    ROS_TOPICS,
    assert_same_run,
    event_kinds,
    operators,
    qbo_run,
    ros_env,
    ros_tool,
    standing_node,
)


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
    ros, watch = qbo_run(["experiment1", "--robot", "ros", "--lockstep"], tmp_path / "ros")
    assert ros.returncode == 0, f"{ros.stdout[-3000:]}\n{ros.stderr[-3000:]}"
    assert_same_run(tmp_path / "ros", sim.folder)
    summary = json.loads((tmp_path / "ros" / "summary.json").read_text())
    assert summary["reached"] and summary["collisions"] == 0
    odom = summary["ros_timing"]["odom"]  # every /odom of the node's ticks in the bag
    assert odom["heard"] == odom["published"] > 1000, odom
    # at the real driver's 15 Hz, though a lockstep tick is 1/20 s
    assert abs(odom["published"] / summary["sim_time_s"] - RosInterface().odom_hz) < 0.2, \
        (odom, summary["sim_time_s"])
    # the rosbag, read back by rosbag's own `rosbag info`
    bag = tmp_path / "ros" / "run.bag"
    assert bag.exists() and not bag.with_name("run.bag.active").exists()
    info = subprocess.run(["rosbag", "info", "--yaml", str(bag)], capture_output=True,
                          text=True, timeout=60, env=ros_env())
    assert info.returncode == 0, info.stderr
    assert {line.split(":", 1)[1].strip() for line in info.stdout.splitlines()
                          if line.strip().startswith("- topic:")} >= ROS_TOPICS, info.stdout
    # a master and a node were started, listened on loopback only, and are gone
    commands = list(watch.ros_processes().values())
    assert any("server.ros.client.master" in c for c in commands), watch.seen
    assert any("server.ros.node" in c for c in commands), watch.seen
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
    ros, watch = qbo_run(["experiment2", "--robot", "ros", "--no-mcap", "--lockstep"],
                          tmp_path)
    assert ros.returncode == 0, f"{ros.stdout[-3000:]}\n{ros.stderr[-3000:]}"
    assert_same_run(tmp_path, sim.folder)
    events = event_kinds(tmp_path)
    assert events[:2] == ["target_found", "obstacle_placed"], events
    assert events[-1] == "reached" and "obstacle_avoided" in events, events
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["collisions"] == 0, summary["contacts"]
    import rosbag

    with rosbag.Bag(str(tmp_path / "run.bag")) as bag:  # the placed obstacle is in it
        placed = [json.loads(m.data) for _, m, _ in bag.read_messages(["/qbo_sim/place_obstacle"])]
        worlds = [json.loads(m.data) for _, m, _ in bag.read_messages(["/qbo_sim/world"])]
    assert len(placed) == 1 and any(o["placed"] for o in worlds[-1]["obstacles"]), worlds
    watch.assert_all_gone()


def _attached_in_lockstep(tmp_path, scenario: str):
    """`qbo run SCENARIO --robot ros --no-ros-sim --lockstep` attached to a master of the
    test's own where `qbo sim-node SCENARIO --lockstep` stands, as a user starts one:
    the run, its process watch, and the node's world as it reports it after the run
    (the latched /qbo_sim/world, read with rostopic as a ROS user would)."""
    with standing_node(tmp_path, scenario, "--lockstep") as (_node, env):
        run, watch = qbo_run([scenario, "--robot", "ros", "--no-ros-sim", "--no-mcap",
                              "--lockstep"], tmp_path / "run", env=env)
        echoed = ros_tool(env, "rostopic", "echo", "-n", "1", SIM_WORLD).split("\n---")[0]
        world = json.loads(yaml.safe_load(echoed)["data"])
    assert run.returncode == 0, f"{run.stdout[-3000:]}\n{run.stderr[-3000:]}"
    return run, watch, world


@pytest.mark.ros
@pytest.mark.slow
# lockstep: no load changes what it does, so it needs no turn of its own in the
# "ros" group (its master and node are its own, on free ports)
def test_attached_to_a_robots_master_it_ends_by_what_it_senses(tmp_path, shared_runs):
    """--no-ros-sim on ROS_MASTER_URI: what a real Q.bo gets, no ground truth.  The
    robot here is a simulated node that the test starts on its own master, in lockstep:
    free-running, the same run beside the whole suite once wandered for 240 s after the
    target slipped out of view at 0.66 m (CI, stop 29), which tests the machine, not the
    attachment."""
    sim = shared_runs("open_space")
    _, watch, _ = _attached_in_lockstep(tmp_path, "open_space")
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    # no ground truth on a real robot: the record says so rather than guess
    assert summary["final_distance_m"] is None and summary["collisions"] is None, summary
    assert summary["events"][-1]["kind"] == "reached"
    # the sensed end came where --robot sim's did: the same decisions, one by one
    assert operators(tmp_path / "run") == operators(sim.folder)
    assert not watch.ros_processes(), "attached, the server starts no ROS process"
    watch.assert_all_gone()


@pytest.mark.ros
@pytest.mark.slow
def test_attached_the_event_s_obstacle_is_asked_for_and_a_standing_simulator_places_it(
        tmp_path, shared_runs):
    """Experiment 2 attached to `qbo sim-node experiment2`: no ground truth, so the server
    asks the room's operator for the obstacle (a printed line, and /qbo_sim/place_obstacle
    at the robot's believed pose), and the simulated Q.bo, standing on its own, places it
    as an operator would: the robot meets it on its way, as in `--robot sim`."""
    sim = shared_runs("experiment2")
    run, watch, world = _attached_in_lockstep(tmp_path, "experiment2")
    assert "place the scenario's obstacle now" in run.stderr, run.stderr[-2000:]
    placed = [o["box"] for o in world["obstacles"] if o["placed"]]
    assert len(placed) == 1, world
    # it stood where --robot sim places it (the robot's odometry is its true pose when it
    # first sees the target, from its start): the run is sim's, decision for decision
    assert operators(tmp_path / "run") == operators(sim.folder)
    asked = ["obstacle_placed" if kind == "obstacle_to_place" else kind
             for kind in event_kinds(tmp_path / "run")]
    assert asked == event_kinds(sim.folder), (asked, event_kinds(sim.folder))
    watch.assert_all_gone()


# an attached run's world (server/ros/client/bodies.py), made and asked at once, in a process of
# its own: rospy's node is one a process
ASK_AT_ONCE = """
import rospy
from server.ros.client.bodies import RealWorld
from sim.scenario import Box
rospy.init_node("operator", disable_signals=True)
RealWorld(lambda: None).add_obstacle(Box(1.0, 0.0, (0.3, 0.6, 0.4)), placed=True)
"""


def _placed(env) -> int:
    echoed = ros_tool(env, "rostopic", "echo", "-n", "1", SIM_WORLD).split("\n---")[0]
    return sum(o["placed"] for o in json.loads(yaml.safe_load(echoed)["data"])["obstacles"])


@pytest.mark.ros
@pytest.mark.slow
def test_an_obstacle_asked_for_as_soon_as_the_world_is_made_is_placed(tmp_path):
    """In lockstep, experiment 2's first look (0.25 s of robot time) came a fraction of
    a wall second after the run's world was made, and its request for the obstacle went
    out on a publisher the standing simulator was not yet connected to: rospy dropped it
    (a fresh clone's make test on an idle machine; the robot met no obstacle).  The
    request now waits for the subscriber the master knows of."""
    with standing_node(tmp_path, "experiment2", "--lockstep") as (_node, env):
        subprocess.run([sys.executable, "-c", ASK_AT_ONCE], cwd=REPO, env=env, check=True,
                       timeout=60)
        give_up = time.monotonic() + 30  # the node places between requests
        while (placed := _placed(env)) == 0 and time.monotonic() < give_up:
            time.sleep(0.2)
        assert placed == 1, "the request was lost"


TAKE_AHEAD = """
import json
import rospy
from server.ros.client.lockstep import LockstepChannel
from server.ros.errors import RosError
rospy.init_node("controller", disable_signals=True)
channel = LockstepChannel(30.0)
said = {}
tick = channel.ask("tick", (0.0, 0.0), None, False)
said["ahead"] = tick.sonar_ahead
said["ahead_on_sense"] = channel.ask("sense", (0.0, 0.0), None, False).sonar_ahead
channel.ask("sense", (0.0, 0.0), None, False, took_sonar=True)  # taken: drawn now
try:
    channel.ask("sense", (0.0, 0.0), None, False, took_sonar=True)  # nothing left to take
except RosError as error:
    said["twice"] = str(error)
channel.ask("tick", (0.0, 0.0), None, False)
said["after_a_sonar"] = channel.ask("sonar", (0.0, 0.0), None, False).sonar
try:  # a sonar request drew its own noise: the tick's reading ahead is not there to take
    channel.ask("sense", (0.0, 0.0), None, False, took_sonar=True)
except RosError as error:
    said["after_sonar_request"] = str(error)
print(json.dumps(said))
"""


@pytest.mark.ros
@pytest.mark.slow
def test_a_tick_s_sonar_reading_ahead_is_taken_once_or_refused(tmp_path):
    """A tick's reply reads the sonars ahead; a request may say it took that reading
    once, and not after a sonar request of its own drew the noise anew."""
    with standing_node(tmp_path, "open_space", "--lockstep") as (_node, env):
        done = subprocess.run([sys.executable, "-c", TAKE_AHEAD], cwd=REPO, env=env,
                              capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    said = json.loads(done.stdout.splitlines()[-1])
    assert len(said["ahead"]) == 2 and said["ahead_on_sense"] is None, said
    assert len(said["after_a_sonar"]) == 2, said
    for refused in ("twice", "after_sonar_request"):
        assert "took a sonar reading that no tick's reply read ahead" in said[refused], said


NO_LOCKSTEP_NODE = """
import json
import socket
import rospy
from server.ros.client.lockstep import LockstepChannel
from server.ros.errors import RobotLost
from server.ros.interface import SIM_LOCKSTEP_ADDRESS
rospy.init_node("controller", disable_signals=True)
said = {}
try:
    LockstepChannel(1.0)
except RobotLost as error:
    said["none"] = str(error)
closed = socket.create_server(("127.0.0.1", 0))  # an address left by a node gone
rospy.set_param(SIM_LOCKSTEP_ADDRESS, f"127.0.0.1:{closed.getsockname()[1]}")
closed.close()
try:
    LockstepChannel(1.0)
except RobotLost as error:
    said["gone"] = str(error)
print(json.dumps(said))
"""


@pytest.mark.ros
def test_without_a_lockstep_node_the_controller_names_what_is_missing(tmp_path):
    """A free-running node names no lockstep address, and one a node gone left refuses:
    either way the controller gives up after its silence, naming the parameter and
    the flag the node wants."""
    with standing_node(tmp_path, "open_space") as (_node, env):
        done = subprocess.run([sys.executable, "-c", NO_LOCKSTEP_NODE], cwd=REPO, env=env,
                              capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-3000:]
    said = json.loads(done.stdout.splitlines()[-1])
    for case in ("none", "gone"):
        assert "no lockstep node on this ROS master after 1 s" in said[case], said
        assert "/qbo_sim/lockstep_address" in said[case], said
        assert "start it with --lockstep" in said[case], said
    assert "KeyError" in said["none"] and "ConnectionRefused" in said["gone"], said
