"""`qbo eval --policy`: a Gymnasium policy as a method, on the worlds and seeds every
method runs on, recorded as a decision program's run is; the learned baseline's table."""

from __future__ import annotations

import csv
from dataclasses import replace

import numpy as np
import pytest

from server.evaluation.harness import EvalOptions, evaluate, plan_jobs
from server.evaluation.methods import run_method
from server.gym.decisions import MENU
from server.gym.learned import (
    AIM_BINS,
    MIN_TRIES,
    STATES,
    UNTRIED,
    LearnedPolicy,
    fit,
    state_of,
)
from server.gym.rhythm import FORWARD_TO_SIGHTING, LOOK, SEARCH_TO_SIGHTING
from server.wire.transcript import read_transcript
from sim.errors import UsageError
from sim.generator import random_scenario
from sim.scenario import Limits
from sim.scenario_file import load_scenario


@pytest.mark.slow  # an evaluation of whole runs (pyproject.toml's markers)
def test_a_policy_evaluates_beside_the_methods_and_leaves_a_transcript(tmp_path):
    jobs = plan_jobs(["static"], 1, 1, ["paper-python"], [1.0],
                     policies=["server.gym.rhythm:PaperRhythm"])
    summary = evaluate(jobs, tmp_path, EvalOptions(jobs=1, pictures=False), progress=None)
    rows = {r["method"]: r for r in csv.DictReader((tmp_path / "results.csv").open())}
    assert set(rows) == {"paper-python", "PaperRhythm"}, rows
    mine = rows["PaperRhythm"]
    assert mine["status"] == "reached", mine
    assert summary["plan"]["policies"] == {"PaperRhythm": "server.gym.rhythm:PaperRhythm"}
    # the same operators as decide.pl's rules, but for their first `none`
    assert mine["decisions"] == str(int(rows["paper-python"]["decisions"]) - 1), rows
    run = tmp_path / "runs" / "static-1-PaperRhythm-noise1"
    entries = read_transcript(run / "transcript.txt")
    sides = [side for _, side, _ in entries]
    assert sides[:4] == ["server"] * 4 and sides[4] == "client" and sides[-1] == "end", sides
    operators = (run / "operators.txt").read_text().split()
    assert operators[0] == "looking_Qbo" and operators[1].startswith("forward_Qbo("), operators
    assert [text for _, side, text in entries if side == "client"] == operators
    assert load_scenario(run / "scenario.toml") == random_scenario(1, "static")


def test_a_policy_that_only_looks_is_stopped_by_the_budget(recognizer):
    from server.evaluation.methods import policy_method

    scenario = random_scenario(2, "static")
    scenario = replace(scenario, limits=Limits(max_decisions=5))
    method = policy_method("tests.support.policies:only_looks")
    assert method.name == "only_looks"
    run = run_method("only_looks", scenario, recognizer, policy="tests.support.policies:only_looks")
    assert run.summary.status == "budget_exhausted" and len(run.operators) == 10, run.operators


@pytest.mark.parametrize("spec, said", [
    ("tests.support.policies:nothing_here", "has no attribute 'nothing_here'"),
    ("no_such_module:f", "No module named 'no_such_module'"),
    ("tests.support.policies:LOOK", "expected a model FILE.npz or module:callable"),
    ("missing.npz", "not a learned model"),
    ("server.gym.rhythm:PaperRhythm server.gym.rhythm:PaperRhythm", None)])
def test_a_bad_policy_is_named_before_anything_runs(spec, said):
    specs = spec.split()
    with pytest.raises(UsageError) as error:
        plan_jobs(["static"], 1, 1, [], [1.0], policies=specs)
    assert (said or "both named 'PaperRhythm'") in str(error.value), error.value
    assert "\n" not in str(error.value)


def test_the_mission_suite_is_refused_to_a_policy():
    with pytest.raises(UsageError, match="mission suite"):
        plan_jobs(["mission"], 1, 1, [], [1.0], policies=["tests.support.policies:only_looks"])


def test_the_learned_table_prefers_what_reliably_led_to_the_reward():
    """A two-state chain: in state 0 action 2 leads to state 1, action 3 stays; in state
    1 action 4 reaches (reward 1).  Action 5 in state 0 ends at once, at 2 or 0 by luck:
    a higher mean than action 2's, less sure.  Fitted Q must prefer 2 then 4 (pessimism),
    and never choose an action tried fewer than MIN_TRIES times."""
    rows = [(0, 2, -0.01, 1, 0), (0, 3, -0.01, 0, 0), (1, 4, 1.0, 1, 1), (1, 3, -0.01, 0, 0),
            (0, 5, 2.0, 0, 1), (0, 5, 0.0, 0, 1)]
    q = fit(np.array(rows * MIN_TRIES + [(0, 6, 5.0, 0, 1)], dtype=np.float64))
    assert np.argmax(q[0]) == 2 and np.argmax(q[1]) == 4, q[:2]
    assert q[0, 0] < -1e8 and q[0, 6] < -1e8 and q[9].max() < -1e8  # untried, once, never
    policy = LearnedPolicy(q)
    assert q.shape == (STATES, len(MENU))
    with pytest.raises(ValueError, match="learned table is"):
        LearnedPolicy(q[:, :3])
    assert policy.q is q


def test_the_way_to_aim_falls_in_the_sector_round_it():
    """Heading 90 deg, the target found at 90: straight ahead, sector 0; at 180, left."""
    ahead = state_of(np.array([90.0, 0, 0, 0.0, 1.0, 90.0]), looked=True)
    left = state_of(np.array([90.0, 0, 0, 0.0, 1.0, 180.0]), looked=True)
    lost = state_of(np.array([90.0, 0, 0, 1.0, 0.0, 0.0]), looked=False)  # aim: start's 0
    assert ahead == (1 * AIM_BINS + 0) * 2 + 1
    assert left == (1 * AIM_BINS + 2) * 2 + 1
    assert lost == (2 * AIM_BINS + 6) * 2 + 0


def test_where_the_table_knows_nothing_the_policy_keeps_the_rhythm():
    """A state no action of which was tried enough (all UNTRIED): looking there forever
    was the first table's failure; the behaviour's rhythm goes on instead."""
    policy = LearnedPolicy(np.full((STATES, len(MENU)), UNTRIED))
    free, blocked = np.array([0.0, 0, 0, 0, 1, 10.0]), np.array([0.0, 0, 0, 1, 1, 10.0])
    assert [policy(free), policy(free), policy(blocked), policy(blocked)] == \
        [LOOK, FORWARD_TO_SIGHTING, LOOK, SEARCH_TO_SIGHTING]
