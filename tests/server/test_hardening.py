"""Hardening: hostile input, lost connections, interrupted runs, bounded actions.

Counts are in the test names' docstrings; each failing assertion prints what the
server or the robot did.
"""

import contextlib
import json
import math
import os
import signal
import socket
import subprocess
import sys
import time

import pytest
from hypothesis import HealthCheck, given, seed, settings
from hypothesis import strategies as st

from server.actions.atomic import (
    LOOK_BOUND_S,
    MOVE_BOUND_S,
    SEARCH_SCAN_BOUND_S,
    SETTLE_TICKS,
    TURN_BOUND_S,
    forward_qbo,
    looking_qbo,
    scan,
    search_qbo,
)
from server.actions.echoes import EchoMemory
from server.actions.executor import DIRECTED_OPERATORS, SensorBlock, Sighting
from server.evaluation.workers import process_alive
from server.wire.line_client import LineClient
from server.wire.protocol import (
    BARE_OPERATORS,
    MAX_LINE_BYTES,
    BadLine,
    format_look_reply,
    format_sensor_block,
    parse_operator,
)
from server.wire.replay import ReplayExecutor
from sim.bodies import in_process
from sim.scenario import Box, Pose, Scenario, Target
from tests.bodies import BOXED_IN_WALLS
from tests.mcap_files import read_mcap
from tests.scripted import server_thread

BLOCK = SensorBlock(12.5, 0.25, -0.5, False)


LOOK = Sighting(True, 33.25)


def moves_since(executor: ReplayExecutor, answered: int) -> int:
    """forward_Qbo and search_Qbo answered after the first `answered` operators: the times
    the robot would have moved (counted from there, not from the start: 10,000 lines)."""
    return sum(1 for operator in executor.operators[answered:]
               if operator.name in DIRECTED_OPERATORS)


@pytest.fixture(scope="module")
def fuzz_server():
    executor = ReplayExecutor([BLOCK], [LOOK], cycle=True)
    served = server_thread([executor], join_timeout_s=10)
    conn = socket.create_connection(served.address, timeout=10)
    reader = conn.makefile("rb")
    assert [reader.readline() for _ in range(4)] == format_sensor_block(BLOCK).splitlines(True)
    yield conn, reader, executor, served.transcripts[0]
    reader.close()
    conn.close()
    served.join()  # raises when the server did not end once the client left
    assert executor.result.status == "client_disconnected"


LINES = st.one_of(
    st.binary(max_size=64),
    st.sampled_from([b"none", b"looking_Qbo", b"forward_Qbo(0.0)", b"search_Qbo(-18.5)",
                     b"forward_Qbo(nan)", b"forward_Qbo(inf)", b"forward_Qbo(1e400)",
                     b"search_Qbo(" + b"9" * 400 + b")", b"forward_Qbo((1)", b"search_Qbo(1",
                     b"", b"\r", b"none\r", b"x" * (MAX_LINE_BYTES + 10), "é".encode(),
                     b"forward_Qbo(1.0e-5)", b"jump(1)", b"halt"]),
    st.builds(lambda name, number: f"{name}({number!r})".encode(),
              st.sampled_from(["forward_Qbo", "search_Qbo", "none", "walk"]),
              st.one_of(st.floats(), st.integers(-10**30, 10**30))),
    st.text(max_size=30).map(lambda t: t.encode("utf-8")),
).map(lambda line: line.replace(b"\n", b""))


# 10,000 lines in 200 examples of 50: Hypothesis's own work is some 3 ms an example
# (60 s for one line an example, 2026-12-17), the server's a fraction of a millisecond
LINES_PER_EXAMPLE = 50


@pytest.mark.slow
@settings(max_examples=10_000 // LINES_PER_EXAMPLE, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.data_too_large])
@given(lines=st.lists(LINES, min_size=LINES_PER_EXAMPLE, max_size=LINES_PER_EXAMPLE))
def test_fuzzed_operator_lines(fuzz_server, lines):
    """10,000 generated lines: the server answers each as docs/reference/protocol.md says, a bad one
    never moves the robot and is logged with the line and the reason."""
    for line in lines:
        _answered_as_the_protocol_says(fuzz_server, line)


def _answered_as_the_protocol_says(fuzz_server, line: bytes) -> None:
    conn, reader, executor, transcript = fuzz_server
    answered, errors_before = len(executor.operators), len(transcript.entries)
    conn.sendall(line + b"\n")
    try:
        operator = parse_operator(line)
    except BadLine as bad:
        operator, reason = None, bad.reason
    if operator is not None and operator.name == "looking_Qbo":
        assert [reader.readline() for _ in range(2)] == \
            format_look_reply(LOOK).splitlines(True)
        return
    reply = [reader.readline() for _ in range(4)]
    assert reply == format_sensor_block(BLOCK).splitlines(True), (line, reply)
    if operator is None:
        assert moves_since(executor, answered) == 0, f"a bad line moved the robot: {line!r}"
        errors = [text for side, text in transcript.entries[errors_before:] if side == "error"]
        assert len(errors) == 1 and reason in errors[0], (line, errors)
        conn.sendall(b"none\n")  # a good line, so that bad ones never come 3 in a row
        assert len([reader.readline() for _ in range(4)]) == 4
    elif operator.name not in BARE_OPERATORS:
        assert moves_since(executor, answered) == 1
        assert math.isfinite(operator.direction_deg)


def _serve(tmp_path, *extra):
    """`qbo serve experiment1` on a free port; returns the process and its address."""
    errors = (tmp_path.parent / f"{tmp_path.name}-serve.err").open("w")  # never a full pipe
    server = subprocess.Popen(
        [sys.executable, "-m", "server.cli", "serve", "experiment1", "--port", "0",
         "--out", str(tmp_path), *extra],
        stdout=subprocess.PIPE, stderr=errors, text=True)
    line = server.stdout.readline()
    assert line.startswith("qbo serve: listening on"), (line, errors.name)
    host, port = line.split()[4].rsplit(":", 1)
    return server, (host, int(port))


@pytest.mark.slow
def test_disconnect_in_the_middle_of_forward_and_the_next_client(tmp_path):
    """A client that leaves during forward_Qbo leaves a complete record, pictures too;
    the next client is served once the episode has ended, and its pictures are drawn in
    the background.  How soon it is served is measured in `qbo bench --part listener`;
    the 30 s bound here is what must never happen, far above a loaded machine's time."""
    server, address = _serve(tmp_path, "--runs", "2")
    try:
        client = LineClient(address)
        client.lines(4)
        client.conn.sendall(b"forward_Qbo(0.0)\n")
        client.close()
        summary = tmp_path / "run1" / "summary.json"  # written when the episode ends
        deadline = time.monotonic() + 60
        while not summary.exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        ended = time.monotonic()
        busy = 0
        while True:  # `busy` only while the first episode closes its world
            client = LineClient(address)
            first = client.lines(1)
            client.close()
            if first != [b"busy\n"] or time.monotonic() - ended > 30.0:
                break
            busy += 1
            time.sleep(0.01)
        assert first == [b"0.0\n"], f"the next client was answered busy {busy} times for " \
                                     f"30 s after the episode ended"
        server.wait(60)
    finally:
        server.kill()
    record = json.loads(summary.read_text())
    assert record["status"] == "client_disconnected", record
    assert record["decisions"] == 1
    transcript = (tmp_path / "run1" / "transcript.txt").read_text().splitlines()
    assert transcript[-1].endswith("end\tclient_disconnected"), transcript[-3:]
    for episode in ("run1", "run2"):  # drawn before the server exited
        assert (tmp_path / episode / "trajectory.png").exists(), episode
        assert (tmp_path / episode / "figure.png").exists(), episode
    assert not list(tmp_path.glob("*/*.tmp")), "a half-written file was left"


def _children(pid: int) -> list[int]:
    with open(f"/proc/{pid}/task/{pid}/children") as listing:
        return [int(child) for child in listing.read().split()]


@pytest.mark.slow
def test_a_killed_server_leaves_no_process_behind(tmp_path):
    """The server's drawing process ends with the server, even on SIGKILL."""
    server, address = _serve(tmp_path)
    children: list[int] = []
    try:
        client = LineClient(address)
        client.lines(4)
        client.close()  # the episode ends: its pictures start the drawing process
        deadline = time.monotonic() + 60
        while not (tmp_path / "run1" / "figure.png").exists() \
                and time.monotonic() < deadline:
            time.sleep(0.05)
        children = _children(server.pid)
        assert children, "the server started no drawing process"
        server.kill()
        server.wait(30)
        deadline = time.monotonic() + 10
        while any(process_alive(c) for c in children) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [c for c in children if process_alive(c)]
        assert not left, f"processes left after the server was killed: {left}"
    finally:
        server.kill()
        for child in children:  # by pid, should the assertion above have failed
            with contextlib.suppress(ProcessLookupError):
                os.kill(child, signal.SIGKILL)


@pytest.mark.slow
@pytest.mark.parametrize("how", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_server_records_interrupted(tmp_path, how):
    """SIGINT or SIGTERM during an action: summary.json says `interrupted`, the transcript
    runs to its last line."""
    server, address = _serve(tmp_path, "--runs", "1")
    try:
        client = LineClient(address)
        client.lines(4)
        client.conn.sendall(b"search_Qbo(0.0)\n")  # a long action: seconds of robot time
        time.sleep(0.3)
        server.send_signal(how)
        assert server.wait(60) == 128 + how  # as a shell reports the signal
        client.close()
    finally:
        server.kill()
    record = json.loads((tmp_path / "summary.json").read_text())
    assert record["status"] == "interrupted", record
    transcript = (tmp_path / "transcript.txt").read_text().splitlines()
    # the signal lands during the action or, on a fast machine, just after its reply
    assert any(line.endswith("client\tsearch_Qbo(0.0)") for line in transcript), transcript
    assert all(len(line.split("\t")) == 4 for line in transcript), transcript
    assert transcript[-1].endswith("end\tinterrupted"), transcript[-3:]
    assert not list(tmp_path.glob("*.tmp*")), "a half-written file was left"
    assert not list(tmp_path.glob("*.partial")), "run.mcap was not finished"
    _, messages = read_mcap(tmp_path / "run.mcap")  # whole: its summary reads back
    assert messages["/log"][-1][1].message == "end: interrupted"


@pytest.mark.parametrize("options, message", [
    (["--port", "{port}"], "cannot listen on 127.0.0.1:{port}: address already in use"),
    (["--port", "0", "--live", "--live-port", "{port}"],
     "cannot serve the live view on 127.0.0.1:{port}"),
])
def test_a_port_in_use_is_a_clear_error_exit_2(options, message):
    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen(1)
        port = taken.getsockname()[1]
        done = subprocess.run([sys.executable, "-m", "server.cli", "serve", "experiment1",
                               *(option.format(port=port) for option in options)],
                              capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert message.format(port=port) in done.stderr, done.stderr


def test_non_loopback_host_needs_allow_remote():
    done = subprocess.run([sys.executable, "-m", "server.cli", "serve", "experiment1",
                           "--host", "0.0.0.0", "--port", "0"], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 2
    assert "not a loopback address" in done.stderr and "--allow-remote" in done.stderr


@pytest.mark.parametrize("body, reason", [
    ("name = \n", "not valid TOML"),
    ('name = "x"\n[target]\nx = 1.0\ny = 0.0\nspeed = 3\n', "target.speed: unknown key"),
    ('name = "x"\n[target]\nx = "far"\ny = 0.0\n', "target.x: must be a number"),
    ('name = "x"\n[target]\nx = 2.0\ny = 0.0\n[noise]\nscale = -1\n', "noise.scale: must be >="),
    ('name = "x"\n', "target: missing"),
])
def test_malformed_scenario_file_exits_2_and_runs_nothing(tmp_path, body, reason):
    path = tmp_path / "bad.toml"
    path.write_text(body)
    done = subprocess.run([sys.executable, "-m", "server.cli", "run", str(path), "--out",
                           str(tmp_path / "out")], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert str(path) in done.stderr and reason in done.stderr, done.stderr
    assert not (tmp_path / "out").exists(), "nothing should have run"


# ------------------------------------------------------------------ actions always end

ACTION_BOUND_S = {
    # reverse to turn clear of remembered echoes, turn, move ahead
    "forward": TURN_BOUND_S + 2 * MOVE_BOUND_S + 6 * SETTLE_TICKS * 0.05,
    # back off, scan, (return when boxed in), face the free way, move ahead
    "search": SEARCH_SCAN_BOUND_S + TURN_BOUND_S + 3 * MOVE_BOUND_S + 8 * SETTLE_TICKS * 0.05,
    "looking": LOOK_BOUND_S + 3.0 + 0.1,
}

WORLDS = st.fixed_dictionaries({
    "kind": st.sampled_from(["random", "boxed_in", "touching", "shadow"]),
    "boxes": st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(0.1, 0.8),
                                st.floats(0.1, 0.8), st.floats(0.1, 1.0), st.floats(-90, 90)),
                      max_size=4),
    "action": st.sampled_from(sorted(ACTION_BOUND_S)),
    "direction": st.floats(-720, 720),
    "noise": st.sampled_from([0.0, 1.0, 3.0]),
    "seed": st.integers(0, 2**16),
})


def _world(spec):
    if spec["kind"] == "boxed_in":
        boxes = list(BOXED_IN_WALLS)
    elif spec["kind"] == "touching":  # a box against the robot's front
        boxes = [Box(0.32, 0.0, (0.2, 0.6, 0.4))]
    elif spec["kind"] == "shadow":  # the target right behind a tall box
        boxes = [Box(1.0, 0.0, (0.3, 0.6, 0.9))]
    else:
        boxes = [Box(x, y, (sx, sy, sz), yaw) for x, y, sx, sy, sz, yaw in spec["boxes"]
                 if math.hypot(x, y) > 0.7]
    scenario = Scenario(name="property", seed=spec["seed"], robot=Pose(),
                        targets=(Target("red", 1.6, 0.0),),
                        obstacles=tuple(boxes), noise_scale=spec["noise"])
    body = in_process(scenario)
    return body.world, body.robot


class _Never:
    present, bearing_deg = False, 0.0


@pytest.mark.slow
def test_every_action_ends_within_its_bound(world_shard):
    """Random worlds (some boxed in, touching an obstacle, or with the target in an
    obstacle's shadow), --worlds of them (100 in `make test`, `make test WORLDS=500` for
    the wide sweep) in shards that the xdist workers share, each shard with its own fixed
    seed, so the same worlds every run: each action ends within its bound and senses only
    finite numbers; search_Qbo boxed in ends without moving and reports the obstacle.
    forward_Qbo runs as the executor runs it: with the echoes of a scan just before in
    its memory."""
    shard, worlds = world_shard
    check = given(spec=WORLDS)(_action_ends_within_its_bound)
    seed(shard)(settings(max_examples=worlds, deadline=None, database=None)(check))()


def _action_ends_within_its_bound(spec):
    world, robot = _world(spec)
    try:
        memory = EchoMemory()
        if spec["action"] == "forward":
            memory.remember_scan(scan(robot))
        started = robot.time_s()
        before = robot.true_pose()
        if spec["action"] == "forward":
            outcome = forward_qbo(robot, spec["direction"], memory)
        elif spec["action"] == "search":
            outcome = search_qbo(robot, spec["direction"])
        else:
            _, outcome = looking_qbo(robot, lambda image: _Never())
        took = robot.time_s() - started
        assert took <= ACTION_BOUND_S[spec["action"]], (spec, outcome, took)
        odometry = robot.odometry()
        sensed = (odometry.x_m, odometry.y_m, odometry.heading_deg, *robot.sonar_ranges())
        assert all(math.isfinite(v) for v in sensed), (spec, sensed)
        format_sensor_block(SensorBlock(odometry.heading_deg, odometry.x_m, odometry.y_m,
                                        False))
        if spec["kind"] == "boxed_in" and spec["action"] == "search":
            assert not robot.truth.contacts, (spec, outcome, robot.truth.contacts)
            if spec["noise"] <= 1.0:
                # it may have backed off up to 0.15 m to turn, then driven back: within 5 cm
                assert outcome.ended_by == "boxed_in" and outcome.found_obstacle, \
                    (spec, outcome)
                assert math.dist(before[:2], robot.true_pose()[:2]) < 0.05, (spec, outcome)
            # At 3x the disturbances, 9 % of echoes are missed, and two missed ones side by
            # side open a hole in the scan's picture of a wall: the search may take a step
            # toward it (after the back-off there is room for one, without the corridor's
            # 0.1 m margin); its move, watching the body, never touches a wall.
    finally:
        world.close()
