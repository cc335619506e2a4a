"""Every contact is a visible defect: the trace says, per decision, which part of the body
touched what and when, and the summary counts them (issue 11)."""

import json

import pytest

from classifier.recognizer import load_or_train
from server.evaluation.methods import run_method
from sim.scenario import load_scenario, parse_scenario
from sim.world import World

PARTS = {"shell", "tyres", "caster", "left_wheel", "right_wheel", "head_pan_link",
         "head_tilt_link", "left_eye", "right_eye", "front_left_srf10", "front_right_srf10",
         "base"}


def test_experiment1_records_each_contact_per_decision(tmp_path):
    run = run_method("paper-python", load_scenario("experiment1"), load_or_train("svm"),
                     tmp_path)
    records = [json.loads(line) for line in (tmp_path / "trace.jsonl").open()]
    contacts = [c for r in records for c in r["contacts"]]
    summary = run.summary["contacts"]
    assert contacts, "experiment 1 touches its box (the README's contact counts)"
    assert summary["total"] == len(contacts), (summary, contacts)
    assert {c["with"] for c in contacts} == {"obstacle 1"}, contacts
    assert {c["part"] for c in contacts} <= PARTS, contacts
    assert sum(summary["by_part"].values()) == sum(summary["by_object"].values()) \
        == len(contacts)
    times = [c["t_s"] for c in contacts]
    assert times == sorted(times) and 0 < times[0] <= run.summary["sim_time_s"], contacts


def test_bodies_are_named_as_the_scenario_lists_them():
    scenario = parse_scenario("""
name = "names"
[target]
x = 2.0
y = 0.0
[[obstacles]]
x = 1.0
y = 0.6
size = [0.3, 0.3, 0.3]
[[obstacles]]
x = 1.0
y = -0.6
size = [0.3, 0.3, 0.3]
[[distractors]]
x = 0.5
y = 1.5
shape = "box"
size = [0.1, 0.1, 0.3]
""")
    world = World(scenario)
    try:
        names = [world.body_name(body) for body in world.solid_bodies()]
        assert names == ["target", "obstacle 1", "obstacle 2", "distractor 1"]
        with pytest.raises(ValueError, match="not a solid body"):
            world.body_name(world.floor)
    finally:
        world.close()
