"""Every way a run over ROS can fail leaves a whole record: a clock that stands still, a
node that dies in the middle of a run; and a reset world's time goes on.  Whole: summary.json
with the status and its reason, run.bag and run.mcap closed (no .active, no .partial) and
readable, and an exit code that says the run failed."""

import json
import os
import signal
import subprocess
import time

import pytest

from tests.support.mcap_files import read_mcap
from tests.support.ros_runs import (
    QBO,
    REPO,
    ProcessWatch,
    kill_unfinished,
    number_field,
    qbo_run,
    ros_env,
    ros_tool,
    standing_node,
)


def _assert_whole_record(out, status: str, reason: str) -> dict:
    import rosbag

    left = sorted(path.name for path in out.iterdir())
    assert not [name for name in left if name.endswith((".active", ".partial"))], left
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == status and reason in summary.get("reason", ""), summary
    with rosbag.Bag(str(out / "run.bag")) as bag:
        assert bag.get_message_count() > 0
    read_mcap(out / "run.mcap")  # whole: its summary section and index are there
    return summary


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_a_clock_that_stands_still_leaves_a_whole_record(tmp_path):
    """Attached to a node whose world is paused, nothing moves ROS time on: the mission
    cannot start, and says so in its record; qbo run exits 1."""
    with standing_node(tmp_path, "open_space", "--paused") as (_node, env):
        run, watch = qbo_run(["open_space", "--robot", "ros", "--no-ros-sim"],
                             tmp_path / "run", env=env)
    assert run.returncode == 1, run.stderr[-2000:]
    _assert_whole_record(tmp_path / "run", "server_error", "ROS time stood still")
    assert "server_error: the mission did not start" in run.stdout, run.stdout[-1000:]
    watch.assert_all_gone()


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")
def test_a_reset_world_s_time_goes_on(tmp_path):
    """/qbo_sim/reset_world on a running `qbo sim-node`: the world anew, and /clock goes
    on (a paused reset world stood still, and the next attached run lost its robot)."""
    def clock(env) -> float:
        said = ros_tool(env, "rostopic", "echo", "-n", "1", "/clock")
        return number_field(said, "secs") + 1e-9 * number_field(said, "nsecs")

    with standing_node(tmp_path, "open_space") as (_node, env):
        ros_tool(env, "rosservice", "call", "/qbo_sim/reset_world")
        after_reset = clock(env)
        time.sleep(1.0)
        later = clock(env)
    assert later > after_reset, (after_reset, later)


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")
def test_a_node_that_dies_in_the_middle_of_a_run_leaves_a_whole_record(tmp_path):
    out = tmp_path / "run"
    run = subprocess.Popen([*QBO, "run", "experiment1", "--robot", "ros", "--real-time-factor",
                            "1", "--out", str(out), "--no-pictures"], cwd=REPO, env=ros_env(),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    watch = ProcessWatch(run)
    try:
        watch.wait_for("server.ros.node")
        give_up = time.monotonic() + 60
        while not (out / "trace.jsonl").exists() or not (out / "trace.jsonl").read_text():
            assert time.monotonic() < give_up and run.poll() is None, "no decision was made"
            time.sleep(0.05)
        node = next(pid for pid, command in watch.ros_processes().items()
                    if "server.ros.node" in command)
        os.kill(node, signal.SIGKILL)
        _stdout, stderr = run.communicate(timeout=120)
    finally:
        kill_unfinished(run)
        watch.stop()
    assert run.returncode == 1, stderr[-2000:]
    _assert_whole_record(out, "server_error", "")
    watch.assert_all_gone()


@pytest.mark.ros
@pytest.mark.slow
def test_a_master_lost_in_the_middle_of_a_run_leaves_a_whole_record(tmp_path):
    """Topics are peer to peer: with its master killed the run goes on (rospy warns
    that its registrations are out of sync) and ends as it would have, its record whole
    and its exit code its outcome's.  (A topic registered mid-run, the camera's at the
    first look, hung it: rospy retries a registration for ever in the caller's thread.)
    In lockstep, whose requests, replies and images are topics as a free run's are: no
    load changes it, so it needs no turn of the "ros" group's (49 s paced at 2x)."""
    out = tmp_path / "run"
    run = subprocess.Popen([*QBO, "run", "experiment1", "--robot", "ros", "--lockstep",
                            "--out", str(out), "--no-pictures"], cwd=REPO, env=ros_env(),
                           stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    watch = ProcessWatch(run)
    try:
        master = watch.wait_for("server.ros.client.master")
        give_up = time.monotonic() + 60
        while not (out / "transcript.txt").exists():  # the episode has begun, no look yet
            assert time.monotonic() < give_up and run.poll() is None, "no episode began"
            time.sleep(0.01)
        os.kill(next(pid for pid, command in watch.ros_processes().items()
                     if command == master), signal.SIGKILL)
        _stdout, stderr = run.communicate(timeout=240)
    finally:
        kill_unfinished(run)
        watch.stop()
    summary = _assert_whole_record(out, json.loads((out / "summary.json").read_text())["status"],
                                   "")
    assert run.returncode == (0 if summary["reached"] else 1), stderr[-2000:]
    watch.assert_all_gone()
