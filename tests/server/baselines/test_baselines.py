"""The baselines on small worlds: paper-python, the planner, Bug2; each one's demo."""

from __future__ import annotations

import math
from dataclasses import replace

import pytest

from server.actions.executor import EndStatus
from server.actions.goal_executor import GoalExecutor
from server.baselines import bug2, paper_python, planner
from server.baselines.bug2 import Bug2, _on_line
from server.baselines.decider import run_decider
from server.baselines.navigation import distance_to_segment
from server.baselines.planner import MAX_MOVE_M, Planner, _cut
from sim.scenario import Box
from sim.scenario_file import load_scenario


def _run(decide, scenario, recognizer) -> tuple[dict, list[str]]:
    executor = GoalExecutor.start(scenario, recognizer, None)
    run_decider(executor, scenario.limits.max_decisions, decide)
    return executor.final_summary, executor.operators


@pytest.mark.parametrize("module", [paper_python, planner, bug2],
                         ids=["paper_python", "planner", "bug2"])
@pytest.mark.slow
def test_each_baseline_demo_reaches_the_target_of_experiment1(module, capsys):
    summary = module.main()
    printed = capsys.readouterr().out
    assert summary.status == EndStatus.REACHED, printed
    assert "reached after" in printed


def test_long_legs_are_cut_into_checked_moves():
    cut = _cut([(1.2, 0.0), (1.2, 0.4)], (0.0, 0.0))
    steps = [math.dist(a, b) for a, b in zip([(0.0, 0.0), *cut], cut, strict=False)]
    assert cut[-1] == (1.2, 0.4) and len(cut) == 4, cut
    assert max(steps) <= MAX_MOVE_M + 1e-9, steps


@pytest.mark.slow
def test_the_replanning_planner_reaches_the_target_behind_the_placed_obstacle(recognizer):
    summary, operators = _run(lambda e: Planner(e, replan=True).run(),
                              load_scenario("experiment2"), recognizer)
    assert summary.status == EndStatus.REACHED, operators
    assert operators.count("sweep") >= 2, operators  # it perceived again


@pytest.mark.slow
def test_the_strict_planner_fails_when_the_world_changes_after_it_looked(recognizer):
    summary, operators = _run(lambda e: Planner(e, replan=False).run(),
                              load_scenario("experiment2"), recognizer)
    assert summary.status == EndStatus.PLAN_FAILED, operators


def test_bug2_leaves_the_boundary_on_the_m_line():
    assert _on_line((1.0, 0.05), (0.0, 0.0), (2.0, 0.0))
    assert not _on_line((1.0, 0.3), (0.0, 0.0), (2.0, 0.0))
    assert distance_to_segment((3.0, 0.0), (0.0, 0.0), (2.0, 0.0)) == pytest.approx(1.0)


@pytest.mark.slow
def test_bug2_round_a_wall_across_the_way(recognizer):
    """A low wall (the target seen over it) 0.9 m wide across the m-line."""
    scenario = load_scenario("experiment1")
    wall = replace(scenario, obstacles=(Box(1.0, 0.0, (0.3, 0.9, 0.3), 0.0),), distractors=())
    summary, operators = _run(lambda e: Bug2(e).run(), wall, recognizer)
    assert summary.status == EndStatus.REACHED, operators
    assert "follow" in operators, operators
