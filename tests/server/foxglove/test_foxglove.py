"""Runs you can look at: run.mcap read back with the `mcap` reader, and the live view
received by a WebSocket client on 127.0.0.1 (Foxglove's protocol, foxglove.sdk.v1)."""

from __future__ import annotations

import itertools
import json
import logging
import math
import operator
import subprocess
import threading
import time

import psutil
import pytest

from server.foxglove.live import LiveView
from server.foxglove.topics import TOPIC_NAMES
from server.wire.decision_client import DECIDE_PL, run_pyswip
from sim.scenario_file import load_scenario, parse_scenario
from tests.support.mcap_files import raw_messages, read_mcap
from tests.support.viewers import LiveClient, serve_live

pytestmark = pytest.mark.slow  # whole episodes, read back

SCHEMAS = {"/world": "foxglove.SceneUpdate", "/robot": "foxglove.SceneUpdate",
           "/tf": "foxglove.FrameTransforms", "/tf_static": "foxglove.FrameTransforms",
           "/camera/calibration": "foxglove.CameraCalibration",
           "/joint_states": "foxglove.JointStates",
           "/sonar/front_left": "foxglove.LaserScan", "/sonar/front_right": "foxglove.LaserScan",
           "/sonar/ranges": "qbo.SonarRanges", "/heading_error": "qbo.HeadingError",
           "/camera/image": "foxglove.CompressedImage",
           "/camera/detection": "foxglove.ImageAnnotations", "/log": "foxglove.Log",
           "/decision": "qbo.Decision", "/events": "qbo.Event"}


@pytest.fixture(scope="module")
def experiment2(shared_runs):
    """`qbo run experiment2` (the golden run, made once a session): its record folder,
    run.mcap read back."""
    record = shared_runs("experiment2")
    assert record.exit_code == 0, (record.folder / "transcript.txt").read_text()
    schemas, messages = read_mcap(record.folder / "run.mcap")
    return record.folder, schemas, messages, record.trace, record.summary


def _yaw_deg(q) -> float:
    return math.degrees(2 * math.atan2(q.z, q.w))


def test_every_topic_is_recorded_with_its_schema(experiment2):
    out, schemas, _, _, _ = experiment2
    assert schemas == SCHEMAS
    assert set(SCHEMAS) == set(TOPIC_NAMES)
    assert not list(out.glob("*.partial")), "the file was finished and renamed"


def test_times_are_robot_time_inside_the_episode(experiment2):
    _, _, messages, _, summary = experiment2
    end_ns = round(summary["sim_time_s"] * 1e9)
    outside = {topic: [t for t, _ in stamped if not 0 <= t <= end_ns]
               for topic, stamped in messages.items()}
    assert all(not times for times in outside.values()), outside
    assert messages["/tf"][-1][0] == end_ns


def test_one_image_per_image_the_recogniser_saw(experiment2):
    _, _, messages, trace, _ = experiment2
    seen = sum(d["look"]["images"] for d in trace if d["look"])
    images = messages["/camera/image"]
    assert len(images) == seen == len(messages["/camera/detection"]), (len(images), seen)
    assert all(image.format == "jpeg" and image.data[:2] == b"\xff\xd8" for _, image in images)
    found = [a for _, a in messages["/camera/detection"] if a.points]
    assert found and all(len(a.points[0].points) == 4 for a in found), \
        "a detection draws its window as a box"


def test_one_log_message_per_decision_and_the_decisions_are_the_trace(experiment2):
    _, _, messages, trace, _ = experiment2
    decided = [log for _, log in messages["/log"] if log.name == "decision"]
    assert [log.message.split(":")[0] for log in decided] == \
        [f"decision {d['decision']}" for d in trace]
    assert [record for _, record in messages["/decision"]] == trace
    operators = [log.message for _, log in messages["/log"] if log.name == "decision program"]
    assert [f"client: {d['operator']}" for d in trace] == \
        [line for line in operators if "looking_Qbo" not in line]


def test_the_true_pose_at_each_decision_is_the_trace_s(experiment2):
    _, _, messages, trace, _ = experiment2
    truth = {t: next(f for f in tf.transforms if f.child_frame_id == "base_link")
             for t, tf in messages["/tf"]}
    for (t, _), decision in zip(messages["/decision"], trace, strict=True):
        frame = truth[t]
        expected = decision["truth"]
        assert (frame.translation.x, frame.translation.y) == (expected["x_m"], expected["y_m"]), \
            decision
        assert _yaw_deg(frame.rotation) == pytest.approx(expected["yaw_deg"], abs=1e-9)


def test_the_placed_obstacle_appears_at_its_event(experiment2):
    _, _, messages, _, summary = experiment2
    placed = next(e for e in summary["events"] if e["kind"] == "obstacle_placed")
    scenes = messages["/world"]
    assert len(scenes) == 2, [t for t, _ in scenes]
    first, (t, second) = {e.id for e in scenes[0][1].entities}, scenes[1]
    assert {"floor", "target"} <= first and "placed obstacle" not in first
    assert "placed obstacle" in {e.id for e in second.entities}
    assert round(t / 1e9, 3) == placed["sim_time_s"]
    events = [event for _, event in messages["/events"]]
    assert events == summary["events"]


def test_the_sonars_are_cones_in_their_frames(experiment2):
    _, _, messages, _, _ = experiment2
    _, left = messages["/sonar/front_left"][0]
    assert left.frame_id == "front_left_srf10"
    assert math.degrees(left.end_angle - left.start_angle) == pytest.approx(30.0)
    ranges = [r for _, r in messages["/sonar/ranges"]]
    assert len(ranges) == len(messages["/sonar/front_left"])
    assert min(r["left_m"] for r in ranges if r["left_m"] is not None) < 0.3, \
        "an obstacle was found on the way"


def test_every_frame_a_message_names_hangs_in_one_tree_rooted_at_world(experiment2):
    _, _, messages, _, _ = experiment2
    assert len(messages["/tf_static"]) == 1, "the fixed frames once"
    parents = {tf.child_frame_id: tf.parent_frame_id for topic in ("/tf_static", "/tf")
               for _, transforms in messages[topic] for tf in transforms.transforms}
    named = {message.frame_id for topic in ("/sonar/front_left", "/sonar/front_right",
                                            "/camera/image", "/camera/calibration")
             for _, message in messages[topic]}
    named |= {entity.frame_id for topic in ("/world", "/robot")
              for _, scene in messages[topic] for entity in scene.entities}
    for frame in named:
        chain = [frame]
        while chain[-1] in parents and len(chain) < 20:
            chain.append(parents[chain[-1]])
        assert chain[-1] == "world", chain
    fixed = {tf.child_frame_id for tf in messages["/tf_static"][0][1].transforms}
    moving = {tf.child_frame_id for _, t in messages["/tf"] for tf in t.transforms}
    assert not fixed & moving, "a fixed frame is not re-sent on /tf"


def test_the_camera_calibration_is_the_simulated_eye_s(experiment2):
    _, _, messages, _, _ = experiment2
    from sim.robot import CAMERA_HFOV_DEG

    assert len(messages["/camera/calibration"]) == len(messages["/camera/image"])
    _, calibration = messages["/camera/calibration"][0]
    assert (calibration.width, calibration.height) == (320, 240)
    fx, cx, fy, cy = calibration.K[0], calibration.K[2], calibration.K[4], calibration.K[5]
    assert math.degrees(2 * math.atan(calibration.width / 2 / fx)) == \
        pytest.approx(CAMERA_HFOV_DEG)
    assert (fy, cx, cy) == (fx, 159.5, 119.5)
    assert calibration.frame_id == messages["/camera/image"][0][1].frame_id == \
        "left_eye_optical"


def test_the_file_says_what_it_is_a_run_of(experiment2):
    from mcap.reader import make_reader

    from server.wire.decision_client import DECIDE_PL

    out = experiment2[0]
    with (out / "run.mcap").open("rb") as stream:
        reader = make_reader(stream)
        metadata = {record.name: record.metadata for record in reader.iter_metadata()}
        attachments = {a.name: a.data for a in reader.iter_attachments()}
    assert metadata["qbo.run"] | {"qbo_version": ""} == {
        "scenario": "experiment2", "seed": "1", "noise_scale": "1", "goals": "red",
        "program": "decide.pl", "method": "", "robot": "sim", "qbo_version": ""}
    assert attachments["decide.pl"] == DECIDE_PL.read_bytes()
    assert parse_scenario(attachments["experiment2.toml"].decode()) == \
        load_scenario("experiment2"), "the scenario as it ran, read back whole"


def test_no_echo_is_drawn_as_no_echo_and_windows_stay_on_the_image(experiment2):
    _, _, messages, _, _ = experiment2
    ranges = [r for _, r in messages["/sonar/ranges"]]
    cones = [scan for _, scan in messages["/sonar/front_left"]]
    assert any(r["left_m"] is None for r in ranges), "open space: no echo at times"
    for reading, cone in zip(ranges, cones, strict=True):
        assert (reading["left_m"] is None) == all(math.isinf(r) for r in cone.ranges)
    corners = [(p.x, p.y) for _, annotations in messages["/camera/detection"]
               for box in annotations.points for p in box.points]
    assert corners and all(0 <= x <= 320 and 0 <= y <= 240 for x, y in corners), \
        [c for c in corners if not (0 <= c[0] <= 320 and 0 <= c[1] <= 240)]


# ---------------------------------------------------------------- the live view

def _listening(process: psutil.Process) -> list[tuple[str, int]]:
    return [c.laddr[:2] for c in process.net_connections("inet")
            if c.status == psutil.CONN_LISTEN]


def test_a_late_viewer_gets_the_scene_and_then_the_run(recognizer):
    from server.actions.executor import EndStatus, EpisodeResult
    from server.actions.goal_executor import GoalExecutor

    view = LiveView("127.0.0.1", 0, pace=20.0)
    try:
        assert ("127.0.0.1", view.address[1]) in _listening(psutil.Process())
        assert all(host == "127.0.0.1" for host, _ in _listening(psutil.Process()))
        executor = GoalExecutor.start(load_scenario("experiment1"), recognizer, None,
                               observer=view.recorder(None))
        with LiveClient(view.address[1]) as client:  # joins after the scene was logged
            client.await_channels(["/world", "/tf"])
            client.subscribe(["/world", "/tf"])
            topic, _, scene = client.receive(1)[0]
            assert topic == "/world" and {"floor", "target", "obstacle 1"} <= \
                {e.id for e in scene.entities}
            executor.forward_qbo(0.0)
            moving = client.receive(5)
            assert {topic for topic, _, _ in moving} == {"/tf"}
        executor.finish(EpisodeResult(EndStatus.INTERRUPTED, 1, 0, 0.0))
    finally:
        view.close()
    deadline = time.monotonic() + 10  # the SDK's server thread lets go of the port
    while ("127.0.0.1", view.address[1]) in _listening(psutil.Process()) \
            and time.monotonic() < deadline:
        time.sleep(0.05)
    assert ("127.0.0.1", view.address[1]) not in _listening(psutil.Process())


def test_viewers_that_subscribe_unsubscribe_and_leave_cause_no_error(caplog, recognizer):
    """Two viewers of one episode subscribe, unsubscribe, subscribe again and close (the
    SDK unsubscribes a closing viewer itself): the SDK logs no warning and no error (it
    logs through Python's logging: on stderr outside pytest)."""
    caplog.set_level(logging.WARNING)
    from server.actions.executor import EndStatus, EpisodeResult
    from server.actions.goal_executor import GoalExecutor

    view = LiveView("127.0.0.1", 0, pace=20.0)
    try:
        executor = GoalExecutor.start(load_scenario("experiment1"), recognizer, None,
                               observer=view.recorder(None))
        with LiveClient(view.address[1]) as first, LiveClient(view.address[1]) as second:
            for client in (first, second):
                client.await_channels(["/world", "/tf"])
                client.subscribe(["/world", "/tf"])
                client.receive(1)  # the scene
                client.unsubscribe()
                client.subscribe(["/world", "/tf"])
                client.receive(1)
            executor.forward_qbo(0.0)
        executor.finish(EpisodeResult(EndStatus.INTERRUPTED, 1, 0, 0.0))
    finally:
        view.close()
    said = [f"{r.name}: {r.getMessage()}" for r in caplog.records if r.levelno >= logging.WARNING]
    assert not said, "\n".join(said)


def test_qbo_serve_live_streams_an_episode_paced_to_robot_time(tmp_path):
    server, (host, port), live_port = serve_live("experiment1", tmp_path, speed=20)
    try:
        assert {host for host, _ in _listening(psutil.Process(server.pid))} == {"127.0.0.1"}
        with LiveClient(live_port) as client:
            client.await_channels(["/log"])
            client.subscribe(["/log"])
            started = time.monotonic()
            run_pyswip(host, int(port))
            wall = time.monotonic() - started
            logs = client.receive(20)
        assert all(topic == "/log" for topic, _, _ in logs)
        assert "client: none" in [log.message for _, _, log in logs], "from the start"
        assert server.wait(30) == 0
    finally:
        if server.poll() is None:
            server.kill()
            server.wait()
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["status"] == "reached"
    # held to robot time x 20: experiment 1's ~105 robot seconds take some 5 s, not 2.5
    assert wall >= 0.8 * summary["sim_time_s"] / 20, (wall, summary["sim_time_s"])
    _, messages = read_mcap(tmp_path / "run.mcap")
    assert len(messages["/decision"]) == summary["decisions"], "the file is recorded too"


def test_two_live_runs_are_one_session_whose_time_only_moves_forward(tmp_path):
    """Every message a viewer receives over two runs is stamped after the one before
    on its topic; run 2 starts with the last world deleted and a run_start
    event; the server's time broadcasts follow robot time; the files keep their own."""
    server, (host, port), live_port = serve_live("experiment1", tmp_path, speed=50,
                                                 runs=2)
    topics = ["/tf", "/world", "/events", "/log"]
    try:
        with LiveClient(live_port) as viewer:
            viewer.await_channels(topics)
            viewer.subscribe(topics)  # before the first client: the world is built then
            done, got = threading.Event(), []
            reader = threading.Thread(target=lambda: got.extend(viewer.collect(2.0, done)))
            reader.start()  # read while the runs go on, as a viewer does
            run_pyswip(host, port)
            run_pyswip(host, port)
            assert server.wait(60) == 0
            done.set()
            reader.join(60)
    finally:
        if server.poll() is None:
            server.kill()
            server.wait()
    for topic in topics:  # several log lines or events may share an instant
        stamps = [t for name, t, _ in got if name == topic]
        before = operator.le if topic in ("/log", "/events") else operator.lt
        assert all(before(a, b) for a, b in itertools.pairwise(stamps)), topic
    starts = [(t, m) for name, t, m in got if name == "/events" and m["kind"] == "run_start"]
    # run 1's start is logged when its client connects, and may come before the
    # server has taken the subscription in
    assert [m["run"] for _, m in starts] in ([1, 2], [2]), starts
    second_start = starts[-1][0]
    first = [t for name, t, _ in got if name == "/tf" and t < second_start]
    assert first and max(first) < second_start
    cleared = [m for name, t, m in got if name == "/world" and t == second_start]
    assert cleared and cleared[0].deletions, "the last world is deleted first"
    assert viewer.times and viewer.times == sorted(viewer.times)
    assert abs(viewer.times[-1] - max(t for name, t, _ in got if name == "/tf")) < 1e6
    for run in (1, 2):  # each file on its own clock, from 0
        _, messages = read_mcap(tmp_path / f"run{run}" / "run.mcap")
        assert messages["/tf"][0][0] < 1e9


def test_a_late_viewer_leaves_the_record_as_a_run_without_viewers(tmp_path, shared_runs):
    """A viewer that comes after two decisions, leaves and comes back: the file holds
    message for message (topic, log time, payload) what `qbo run experiment1` wrote."""
    server, (host, port), live_port = serve_live("experiment1", tmp_path, speed=20)
    try:
        with LiveClient(live_port) as viewer:
            viewer.await_channels(["/world", "/robot", "/tf"])
            program = subprocess.Popen(["swipl", "-q", "-g", f"top('{host}',{port})", "-t",
                                        "halt", str(DECIDE_PL)], stdout=subprocess.DEVNULL)
            while not (tmp_path / "trace.jsonl").exists() or \
                    len((tmp_path / "trace.jsonl").read_text().splitlines()) < 2:
                time.sleep(0.05)
            for _ in range(2):
                viewer.subscribe(["/world", "/robot", "/tf"])
                assert "/world" in {topic for topic, _, _ in viewer.receive(50)}
                viewer.unsubscribe()
            assert program.wait(120) == 0
        assert server.wait(60) == 0
    finally:
        if server.poll() is None:
            server.kill()
            server.wait()
    assert raw_messages(tmp_path / "run.mcap") == \
        raw_messages(shared_runs("experiment1").folder / "run.mcap")


def test_an_evaluation_run_writes_its_file_when_asked(tmp_path, recognizer):
    from server.evaluation.methods import run_method

    scenario = load_scenario("experiment1")
    run = run_method("paper", scenario, recognizer, tmp_path / "on", mcap=True)
    _, messages = read_mcap(tmp_path / "on" / "run.mcap")
    assert len(messages["/decision"]) == run.summary.decisions
    said = [log.message for _, log in messages["/log"] if log.name == "decision program"]
    assert said[:1] == ["client: none"], "the wire lines come through the episode thread"
    run_method("paper", scenario, recognizer, tmp_path / "off")
    assert not (tmp_path / "off" / "run.mcap").exists(), "off by default"


def test_the_layout_files_are_the_ones_the_code_builds_and_name_only_logged_topics():
    import re

    from server.foxglove.layout import (
        CLASSIC_LAYOUT_FILE,
        LAYOUT_FILE,
        build_classic_layout,
        classic_layout_json,
        layout_json,
    )
    from server.foxglove.topics import TOPICS

    assert LAYOUT_FILE.read_text() == layout_json(), \
        "run `python -m server.foxglove.layout` after changing the layout"
    assert CLASSIC_LAYOUT_FILE.read_text() == classic_layout_json(), \
        "run `python -m server.foxglove.layout` after changing the layout"
    fields = {topic.name: set(json.loads(topic.schema.data).get("properties", {}))
              if topic.schema is not None else None for topic in TOPICS}
    for path in (LAYOUT_FILE, CLASSIC_LAYOUT_FILE):
        named = set(re.findall(r'"(/[a-z_/]+)(?:\.([a-z_]+))?"', path.read_text()))
        assert named, path
        for topic, field in named:
            assert topic in fields, f"{path.name} names {topic}, which nothing logs"
            assert not field or field in fields[topic], f"{path.name}: {topic}.{field}"
        assert {topic for topic, _ in named} >= {
            "/world", "/robot", "/camera/image", "/camera/detection", "/camera/calibration",
            "/log", "/sonar/ranges", "/heading_error"}, path.name

    classic = build_classic_layout()

    def panels(node) -> list[str]:
        return [node] if isinstance(node, str) else panels(node["first"]) + \
            panels(node["second"])
    assert sorted(panels(classic["layout"])) == sorted(classic["configById"])
    assert {panel.split("!")[0] for panel in classic["configById"]} == \
        {"3D", "Image", "RosOut", "Plot"}  # Lichtblick's panel types
