"""The paper, running: experiments 1 and 2 end to end, and the atomic actions' edges."""

import math

import pytest

from server.actions.atomic import FORWARD_STEP_M, OBSTACLE_THRESHOLD_M, forward_qbo, search_qbo
from sim.scenario import Box
from tests.support.bodies import BOXED_IN_WALLS, make_robot


def _in_order(kinds, expected):
    """`expected` appears in `kinds` as a subsequence."""
    position = 0
    for kind in kinds:
        if position < len(expected) and kind == expected[position]:
            position += 1
    return position == len(expected)


def _assert_pictures_drawn(folder):
    """trajectory.png and figure.png, as server/actions/pictures.py lays them out: the map
    with one column of events beside it (8 x 6.4 in at 100 dpi), the snapshots 3.2 x 2.8 in
    each, at most four a row.  The golden runs are where the suite looks at pictures of
    whole runs (most of its other runs go without: --no-pictures)."""
    from PIL import Image

    with Image.open(folder / "trajectory.png") as trajectory:
        assert (trajectory.format, trajectory.size) == ("PNG", (800, 640)), trajectory
    with Image.open(folder / "figure.png") as figure:
        width, height = figure.size
        assert figure.format == "PNG" and width in (320, 640, 960, 1280), figure
        assert height % 280 == 0 and height > 0, figure


@pytest.mark.slow
def test_experiment1_reaches_the_target_around_the_obstacle(shared_runs):
    """`qbo run experiment1` (seed 1, decide.pl through pyswip: the golden run)."""
    record = shared_runs("experiment1")
    summary, kinds = record.summary, record.event_kinds
    assert record.exit_code == 0, (record.folder / "transcript.txt").read_text()
    assert summary["status"] == "reached" and summary["reached"], summary
    assert summary["final_distance_m"] <= 0.5
    assert _in_order(kinds, ["target_found", "obstacle_found", "obstacle_avoided", "reached"]), \
        kinds
    _assert_pictures_drawn(record.folder)
    log = (record.folder / "log.txt").read_text().splitlines()
    assert log[:5] == ["Current_Direction 0.0", "Current_Xcoodination 0.0",
                       "Current_Ycoodination 0.0", "Object_exists:0none,1exist 0", "none"], log


@pytest.mark.slow
def test_experiment2_keeps_the_initial_direction_when_the_target_is_hidden(shared_runs):
    record = shared_runs("experiment2")
    summary, kinds = record.summary, record.event_kinds
    assert record.exit_code == 0 and summary["status"] == "reached", \
        (record.folder / "transcript.txt").read_text()
    assert _in_order(kinds, ["target_found", "obstacle_placed", "target_lost",
                             "obstacle_avoided", "target_found", "reached"]), kinds
    lost = [d for d in record.trace if d["look"] and not d["look"]["found"]]
    assert lost and all(d["operator"].endswith("(0.0)") for d in lost), \
        "with the target hidden, the program goes in the initial direction (0.0)"
    _assert_pictures_drawn(record.folder)


def test_forward_stops_at_an_obstacle():
    world, robot = make_robot(0.0, obstacles=[Box(0.75, 0.0, (0.3, 0.6, 0.4))])
    outcome = forward_qbo(robot, 0.0)
    assert outcome.ended_by == "obstacle", outcome
    assert outcome.moved_m < FORWARD_STEP_M
    assert min(robot.sonar_ranges()) < OBSTACLE_THRESHOLD_M + 0.03
    assert robot.truth.collisions == []
    world.close()


def test_search_when_boxed_in_ends_without_moving_and_reports_the_obstacle():
    world, robot = make_robot(1.0, obstacles=BOXED_IN_WALLS, target=(3.0, 0.0))
    before = robot.true_pose()
    outcome = search_qbo(robot, 0.0)
    after = robot.true_pose()
    assert outcome.ended_by == "boxed_in", outcome
    assert outcome.moved_m == 0.0
    assert math.dist(before[:2], after[:2]) < 0.03, (before, after)
    world.close()


def test_each_sighting_after_a_loss_places_the_next_sudden_obstacle(recognizer):
    """target_first_seen's obstacles fall at the first sighting; one target_seen_again
    obstacle at each sighting after the target was lost (graded level 5 has two)."""
    from server.actions.executor import EndStatus, EpisodeResult, Sighting
    from server.actions.goal_executor import GoalExecutor
    from sim.scenario import Event, Pose, Scenario, Target

    size = (0.3, 0.6, 0.8)
    scenario = Scenario(name="t", seed=1, robot=Pose(), targets=(Target("red", 4.0, 0.0),),
                        events=(Event("target_first_seen", 0.6, size),
                                Event("target_seen_again", 0.8, size),
                                Event("target_seen_again", 1.0, size)))
    executor = GoalExecutor.start(scenario, recognizer, None)

    def placed():
        return [round(box.x, 2) for _, box, was_placed in executor.world.obstacles
                if was_placed]

    seen = []
    for found in (True, True, False, True, True, False, True, False, True):
        executor.sighted(Sighting(found, 0.0))
        seen.append(len(placed()))
    executor.finish(EpisodeResult(EndStatus.INTERRUPTED, 0))
    assert seen == [1, 1, 1, 2, 2, 2, 3, 3, 3], seen
    assert placed() == [0.6, 0.8, 1.0]  # ahead of the robot, which has not moved
