"""A run's snapshots go to the drawing process as poses; the copy of the world that renders
them there lives until the run's pictures are drawn, or until the run ends without them."""

from __future__ import annotations

import time

import numpy as np
import pytest

from server.actions import mission as mission_module
from server.actions import picture_queue
from server.actions.executor import EndStatus, EpisodeResult
from server.actions.goal_executor import GoalExecutor
from sim.scenario_file import load_scenario


class _Queue:
    """What the mission hands the drawing process, as calls."""

    def __init__(self):
        self.calls: list[tuple] = []

    def snapshot(self, out_dir, scenario, key, pose):
        self.calls.append(("snapshot", key))

    def render_held(self, out_dir):
        self.calls.append(("render_held",))

    def draw(self, out_dir, scenario, obstacles, track, events, status):
        self.calls.append(("draw",))

    def forget(self, out_dir):
        self.calls.append(("forget",))


def _ended(tmp_path, recognizer) -> list[tuple]:
    queue = _Queue()
    executor = GoalExecutor.start(load_scenario("experiment1"), recognizer, tmp_path,
                                  pictures=queue)
    executor.finish(EpisodeResult(EndStatus.INTERRUPTED, 0))
    return queue.calls


def test_a_run_drawn_hands_over_its_snapshots_then_its_pictures(tmp_path, recognizer):
    assert _ended(tmp_path, recognizer) == [("snapshot", "start"), ("draw",)]


def test_a_run_drawn_no_pictures_lets_its_snapshots_go(tmp_path, recognizer, monkeypatch):
    monkeypatch.setattr(mission_module, "PICTURES_ROOM_BYTES", 1 << 62)  # no disk has it
    assert _ended(tmp_path, recognizer) == [("snapshot", "start"), ("forget",)]


def test_the_drawing_process_closes_a_forgotten_run_s_world(tmp_path, recognizer):
    executor = GoalExecutor.start(load_scenario("experiment1"), recognizer, None)
    pose = executor.world.snapshot()
    run = str(tmp_path)
    picture_queue._render_in_this_process(run, executor.scenario, "start", pose)
    copy, taken = picture_queue._SNAPSHOTS[run]
    assert [key for key, _ in taken] == ["start"] and taken[0][1].shape == (360, 480, 3)
    picture_queue._forget_in_this_process(run)
    executor.finish(EpisodeResult(EndStatus.INTERRUPTED, 0))
    assert run not in picture_queue._SNAPSHOTS and not copy.world.bullet.isConnected()


def test_pictures_drawn_at_once_each_fails_alone_and_says_so(tmp_path, recognizer, capfd):
    """The map is drawn in the drawing process and the snapshots, meanwhile, in a child of
    it (server/actions/pictures.py's draw_record): figure.png that cannot be written
    (a folder stands in its place) leaves trajectory.png whole and is reported."""
    scenario = load_scenario("experiment1")
    executor = GoalExecutor.start(scenario, recognizer, None)
    pose = executor.world.snapshot()
    executor.finish(EpisodeResult(EndStatus.INTERRUPTED, 0))
    drawn, blocked = tmp_path / "drawn", tmp_path / "blocked"
    (blocked / "figure.png").mkdir(parents=True)
    drawn.mkdir()
    track = [(0.0, scenario.robot.x, scenario.robot.y, 0.0, 0.0)]
    queue = picture_queue.PictureQueue()
    try:
        for out_dir in (drawn, blocked):
            queue.snapshot(out_dir, scenario, "start", pose)
            queue.draw(out_dir, scenario, [], track, [], "interrupted")
    finally:
        queue.close()
    said = capfd.readouterr().err
    assert {path.name for path in drawn.iterdir()} == {"trajectory.png", "figure.png"}, said
    assert (blocked / "trajectory.png").stat().st_size > 0, said
    assert f"the pictures of {blocked} were not drawn" in said, said
    assert "figure.png was not drawn (exit code 1)" in said, said
    assert f"the pictures of {drawn} were not drawn" not in said, said


def test_a_run_s_last_snapshot_is_rendered_beside_its_map(tmp_path, recognizer):
    """The queue holds a run's newest snapshot back until the run goes on (its next
    decision, or here its next snapshot); the last goes with the run's pictures and is
    rendered in figure.png's child: every snapshot is in the figure (two here: 640 px
    wide), the first as it was when taken."""
    from PIL import Image

    scenario = load_scenario("experiment1")
    executor = GoalExecutor.start(scenario, recognizer, None)
    first = executor.world.snapshot()
    executor.robot.set_base_velocity(0.2, 0.0)
    for _ in range(30):
        executor.robot.tick()
    second = executor.world.snapshot()
    executor.finish(EpisodeResult(EndStatus.INTERRUPTED, 0))
    assert second.base_position != first.base_position, "the robot did not move"
    track = [(0.0, scenario.robot.x, scenario.robot.y, 0.0, 0.0)]
    queue = picture_queue.PictureQueue()
    try:
        queue.snapshot(tmp_path, scenario, "start", first)
        queue.snapshot(tmp_path, scenario, "reached", second)
        queue.draw(tmp_path, scenario, [], track, [], "reached")
    finally:
        queue.close()
    with Image.open(tmp_path / "figure.png") as figure:
        assert figure.size == (640, 280), figure
        pixels = np.asarray(figure.convert("RGB"))
    left, right = pixels[40:270, 10:310], pixels[40:270, 330:630]
    assert (right < 250).any(), "the last snapshot's panel is blank"
    assert not np.array_equal(left, right), "both panels show the first pose"


def test_a_stuck_snapshot_drawing_is_killed_and_said(tmp_path, monkeypatch):
    """The child that draws figure.png is waited for a bounded time: one stuck (here, by
    a sleep) is killed, trajectory.png is whole and the failure names figure.png."""
    from server.actions import pictures  # matplotlib: 0.6 s of each worker's collection

    monkeypatch.setattr(pictures, "CHILD_DRAWS_WITHIN_S", 1)
    monkeypatch.setattr(pictures, "draw_snapshots", lambda *args: time.sleep(600))
    scenario = load_scenario("experiment1")
    track = [(0.0, scenario.robot.x, scenario.robot.y, 0.0, 0.0)]
    with pytest.raises(RuntimeError, match=r"figure.png was not drawn \(stuck for 1 s"):
        pictures.draw_record(tmp_path, scenario, [], track, [], lambda: [("start", None)],
                             "reached")
    assert (tmp_path / "trajectory.png").stat().st_size > 0
    assert not (tmp_path / "figure.png").exists()
