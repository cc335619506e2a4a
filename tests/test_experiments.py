"""The paper, running: experiments 1 and 2 end to end, and the atomic actions' edges."""

import json
import math

from server.actions.atomic import FORWARD_STEP_M, OBSTACLE_THRESHOLD_M, forward_qbo, search_qbo
from server.run import run
from sim.scenario import Box, load_scenario
from tests.test_sim import BOXED_IN_WALLS, make_robot


def _run(name, tmp_path, client="pyswip"):
    out = tmp_path / name
    code = run(name, load_scenario(name), out, client=client)
    summary = json.loads((out / "summary.json").read_text())
    trace = (out / "trace.jsonl").read_text()
    kinds = [event["kind"] for event in summary["events"]]
    return code, summary, kinds, trace


def _in_order(kinds, expected):
    """`expected` appears in `kinds` as a subsequence."""
    position = 0
    for kind in kinds:
        if position < len(expected) and kind == expected[position]:
            position += 1
    return position == len(expected)


def test_experiment1_reaches_the_target_around_the_obstacle(tmp_path):
    code, summary, kinds, trace = _run("experiment1", tmp_path)
    assert code == 0, trace
    assert summary["status"] == "reached" and summary["reached"], summary
    assert summary["final_distance_m"] <= 0.5
    assert _in_order(kinds, ["target_found", "obstacle_found", "obstacle_avoided", "reached"]), \
        kinds
    log = (tmp_path / "experiment1" / "log.txt").read_text().splitlines()
    assert log[:5] == ["Current_Direction 0.0", "Current_Xcoodination 0.0",
                       "Current_Ycoodination 0.0", "Object_exists:0none,1exist 0", "none"], log


def test_experiment2_keeps_the_initial_direction_when_the_target_is_hidden(tmp_path):
    code, summary, kinds, trace = _run("experiment2", tmp_path, client="swipl")
    assert code == 0 and summary["status"] == "reached", trace
    assert _in_order(kinds, ["target_found", "obstacle_placed", "target_lost",
                             "obstacle_avoided", "target_found", "reached"]), kinds
    decisions = [json.loads(line) for line in trace.splitlines()]
    lost = [d for d in decisions if d["look"] and not d["look"]["found"]]
    assert lost and all(d["operator"].endswith("(0.0)") for d in lost), \
        "with the target hidden, the program goes in the initial direction (0.0)"


def test_forward_stops_at_an_obstacle():
    world, robot = make_robot(0.0, obstacles=[Box(0.75, 0.0, (0.3, 0.6, 0.4))])
    outcome = forward_qbo(robot, 0.0)
    assert outcome.ended_by == "obstacle", outcome
    assert outcome.moved_m < FORWARD_STEP_M
    assert min(robot.sonar_ranges()) < OBSTACLE_THRESHOLD_M + 0.03
    assert robot.collisions == []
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
