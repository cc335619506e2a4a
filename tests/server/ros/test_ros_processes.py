"""The processes of a ROS run (a master, the simulated node, the server, swipl): stopped by
a signal, killed, a node that dies, one node kept up between episodes; none left behind,
loopback only.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import threading
import time

import pytest

from tests.support.ros_runs import (
    QBO,
    REPO,
    ProcessWatch,
    alive,
    assert_same_run,
    connect_and_wait_for_node,
    interrupted_at_the_end,
    kill_unfinished,
    ros_env,
    serve_watched,
    wait_or_show_stacks,
)


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
@pytest.mark.parametrize("stop", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_master_and_the_node_and_keeps_the_record(tmp_path, stop):
    server, watch, address = serve_watched(tmp_path)
    try:
        client = connect_and_wait_for_node(address, watch)
        client.sendall(b"looking_Qbo\n")
        client.recv(64)
        server.send_signal(stop)
        wait_or_show_stacks(server, 60, tmp_path)
        client.close()
    finally:
        kill_unfinished(server)
        watch.stop()
    assert len(watch.ros_processes()) == 2, watch.seen  # the master and the node
    watch.assert_all_gone()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "interrupted", summary
    assert (tmp_path / "run.bag").exists()


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_a_killed_server_takes_the_master_and_the_node_with_it(tmp_path):
    server, watch, address = serve_watched(tmp_path)
    try:
        client = connect_and_wait_for_node(address, watch)
        server.kill()  # SIGKILL: nothing of the server runs to stop them
        server.wait(30)
        client.close()
    finally:
        watch.stop()
    assert len(watch.ros_processes()) == 2, watch.seen
    watch.assert_all_gone()
    assert (tmp_path / "run.bag.active").exists()  # as `rosbag record` leaves it


@pytest.mark.ros
@pytest.mark.slow
@pytest.mark.xdist_group("ros")  # a master, a node, a server and swipl each: one at a time
def test_a_node_that_dies_ends_its_episode_and_the_next_client_gets_a_fresh_one(tmp_path):
    errors = (tmp_path.parent / f"{tmp_path.name}-serve.err").open("w")
    server = subprocess.Popen([*QBO, "serve", "experiment1", "--robot", "ros", "--port", "0",
                               "--out", str(tmp_path), "--no-mcap", "--no-pictures"],
                              cwd=REPO, env=ros_env(),
                              stdout=subprocess.PIPE, stderr=errors, text=True)
    watch = ProcessWatch(server)
    with interrupted_at_the_end(server, watch, tmp_path):
        line = server.stdout.readline()
        threading.Thread(target=server.stdout.read, daemon=True).start()
        host, port = line.split()[4].rsplit(":", 1)
        first = connect_and_wait_for_node((host, int(port)), watch)
        node = next(pid for pid, c in watch.ros_processes().items() if "server.ros.node" in c)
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
                            if "server.ros.node" in c]) < 2:
            assert time.monotonic() < give_up, watch.seen
            time.sleep(0.05)
        assert alive(nodes[-1]) and not alive(nodes[0]), watch.seen  # a fresh node
        second.close()
    said = (tmp_path.parent / f"{tmp_path.name}-serve.err").read_text()
    assert "the next client gets a fresh node" in said and "Traceback" not in said, said
    lost = json.loads((tmp_path / "run1" / "summary.json").read_text())
    assert lost["status"] == "server_error", lost["status"]
    assert (tmp_path / "run2").exists()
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
                               "--port", "0", "--out", str(tmp_path), "--runs", "2",
                               "--no-mcap", "--no-pictures"], cwd=REPO, env=ros_env(),
                              stdout=subprocess.PIPE,
                              stderr=errors, text=True)
    watch = ProcessWatch(server)
    try:
        line = server.stdout.readline()
        assert line.startswith("qbo serve: listening on"), line
        threading.Thread(target=server.stdout.read, daemon=True).start()
        host, port = line.split()[4].rsplit(":", 1)
        master = watch.wait_for("server.ros.client.master")
        env = ros_env(ROS_MASTER_URI=f"http://127.0.0.1:{master.split('--port ')[1].split()[0]}/")
        clock = subprocess.run(["rostopic", "echo", "-n", "1", "/clock"], env=env,
                               capture_output=True, text=True, timeout=60)
        node = subprocess.run(["rosnode", "info", "/qbo_sim"], env=env,
                              capture_output=True, text=True, timeout=60)
        for _ in range(2):
            program = subprocess.run(["swipl", "-g", f"top('{host}',{port})", "-t", "halt",
                                      str(REPO / "prolog" / "decide.pl")], cwd=REPO,
                                     capture_output=True, text=True, timeout=240)
            assert program.returncode == 0, program.stderr[-3000:]
        server.wait(60)
    finally:
        kill_unfinished(server)
        watch.stop()
    assert "secs:" in clock.stdout, clock.stderr  # published while no program drives it
    # a lockstep node takes its commands in its requests, not from the topics the server
    # still publishes (for the bag)
    subscribed = node.stdout.split("Subscriptions:")[1].split("Services:")[0]
    assert "/qbo_sim/place_obstacle" in subscribed and "/cmd_vel" not in subscribed \
        and "/cmd_joints" not in subscribed, node.stdout
    assert len([c for c in watch.ros_processes().values() if "server.ros.node" in c]) == 1, \
        watch.seen
    assert_same_run(tmp_path / "run2", tmp_path / "run1")
    watch.assert_all_gone()
