"""Every contact is a visible defect: the trace says, per decision, which part of the body
touched what and when, and the summary counts them (issue 11)."""

import json

import pytest

from server.evaluation.methods import run_method
from sim.scenario_file import parse_scenario
from sim.world import World

PARTS = {"shell", "tyres", "caster", "left_wheel", "right_wheel", "head_pan_link",
         "head_tilt_link", "left_eye", "right_eye", "front_left_srf10", "front_right_srf10",
         "base"}


# a 6 cm post beside the first step's path (its corner at 0.24, 0.13: 2 cm inside the
# tyres' outline), outside the sonar cones all the way: before any scan has put it in
# the echo memory, the first forward_Qbo scrapes it
POST_BESIDE_THE_PATH = """
name = "post beside the path"
[target]
x = 2.0
y = 0.0
[[obstacles]]
x = 0.27
y = 0.16
size = [0.06, 0.06, 0.4]
"""


def test_each_contact_is_recorded_with_the_decision_it_began_in(tmp_path, recognizer):
    run = run_method("paper-python", parse_scenario(POST_BESIDE_THE_PATH),
                     recognizer, tmp_path)
    records = [json.loads(line) for line in (tmp_path / "trace.jsonl").open()]
    contacts = [c for r in records for c in r["contacts"]]
    summary = run.summary.contacts
    assert contacts, "the post was meant to be scraped"
    assert summary["total"] == len(contacts), (summary, contacts)
    assert {c["with"] for c in contacts} == {"obstacle 1"}, contacts
    assert {c["part"] for c in contacts} <= PARTS, contacts
    assert sum(summary["by_part"].values()) == sum(summary["by_object"].values()) \
        == len(contacts)
    began = 0.0
    for record in records:  # each within the decision that lists it
        assert all(began <= c["t_s"] <= record["sim_time_s"] for c in record["contacts"]), \
            record
        began = record["sim_time_s"]
    assert records[1]["operator"].startswith("forward_Qbo") and records[1]["contacts"], \
        records[1]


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
