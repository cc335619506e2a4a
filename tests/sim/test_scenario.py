"""Scenario files: the loader's every rejection, the shipped scenarios, the generator."""

import math

import pytest

from sim.generator import random_scenario
from sim.scenario import START_KEEP_OUT_M, TARGET_KEEP_OUT_M, ScenarioError, footprint_distance
from sim.scenario_file import SCENARIO_DIR, dump_scenario, load_scenario, parse_scenario

GOOD = """
name = "t"
seed = 3
[robot]
x = 0.0
y = 0.0
yaw_deg = 0.0
[target]
x = 2.0
y = 0.0
[[obstacles]]
x = 1.0
y = 0.0
size = [0.3, 0.5, 0.3]
[[events]]
when = "target_first_seen"
ahead = 0.6
size = [0.3, 0.6, 0.8]
[noise]
scale = 1.0
[limits]
max_decisions = 200
max_robot_time_s = 600
reach_distance_m = 0.5
"""


def test_shipped_scenarios_load():
    names = sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))
    assert {"experiment1", "experiment2"} <= set(names)
    for name in names:
        scenario = load_scenario(name)
        assert scenario.name == name
    assert load_scenario("experiment2").events[0].when == "target_first_seen"


def test_good_file_round_trips_through_dump():
    scenario = parse_scenario(GOOD, "good.toml")
    assert scenario.obstacles[0].size == (0.3, 0.5, 0.3)
    assert parse_scenario(dump_scenario(scenario)) == scenario


@pytest.mark.parametrize("change, key, reason", [
    (("seed = 3", "seed = 3\ncolour = 1"), "colour", "unknown key"),
    (("x = 1.0\ny = 0.0\nsize", "x = 1.0\ny = 0.0\nheight = 2\nsize"), "obstacles[0].height",
     "unknown key"),
    (('name = "t"\n', ""), "name", "missing"),
    (("[target]\nx = 2.0\n", "[target]\n"), "target.x", "missing"),
    (("seed = 3", 'seed = "three"'), "seed", "must be an integer, not str"),
    (("seed = 3", "seed = 3.5"), "seed", "must be an integer, not float"),
    (("[target]\nx = 2.0", "[target]\nx = true"), "target.x", "must be a number, not bool"),
    (("[target]\nx = 2.0", "[target]\nx = nan"), "target.x", "must be finite"),
    (("[target]\nx = 2.0", "[target]\nx = inf"), "target.x", "must be finite"),
    (("size = [0.3, 0.5, 0.3]", "size = [0.3, 0.5]"), "obstacles[0].size", "list of 3 numbers"),
    (("size = [0.3, 0.5, 0.3]", "size = [0.3, -0.5, 0.3]"), "obstacles[0].size[1]", "must be > 0"),
    (("scale = 1.0", "scale = -1.0"), "noise.scale", "must be >= 0.0"),
    (("max_decisions = 200", "max_decisions = 0"), "limits.max_decisions", "must be >= 1"),
    (('when = "target_first_seen"', 'when = "noon"'), "events[0].when", "must be one of"),
    (("x = 1.0\ny = 0.0\nsize", "x = 0.1\ny = 0.0\nsize"), "obstacles[0]",
     "overlaps the robot's start"),
    (("x = 1.0\ny = 0.0\nsize", "x = 2.0\ny = 0.1\nsize"), "obstacles[0]", "overlaps the target"),
    (("[target]\nx = 2.0", "[target]\nx = 0.1"), "target", "overlaps the robot's start"),
    (("[robot]", "[robot"), "(toml)", "not valid TOML"),
    (("max_robot_time_s = 600", "max_robot_time_s = 600\nmax_sim_time_s = 600"),
     "limits.max_sim_time_s", "give max_robot_time_s only"),
])
def test_bad_files_name_file_key_and_reason(change, key, reason):
    old, new = change
    assert old in GOOD
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(GOOD.replace(old, new, 1), "bad.toml")
    error = caught.value
    assert (error.source, error.key) == ("bad.toml", key), str(error)
    assert reason in error.reason, str(error)
    assert str(error).startswith(f"bad.toml: {key}: ")


def test_the_robot_time_limit_s_old_name_is_still_read():
    scenario = parse_scenario(GOOD.replace("max_robot_time_s = 600", "max_sim_time_s = 250"),
                              "old.toml")
    assert scenario.limits.max_robot_time_s == 250.0


def test_missing_file_names_the_known_scenarios():
    with pytest.raises(ScenarioError, match=r"no such scenario file.*experiment1"):
        load_scenario("no-such-world")


@pytest.mark.parametrize("suite", ["static", "dynamic"])
def test_generator_is_deterministic_and_keeps_start_and_target_clear(suite):
    for seed in range(40):
        scenario = random_scenario(seed, suite)
        assert scenario == random_scenario(seed, suite)
        assert 1.5 <= math.dist((0, 0), scenario.target) <= 3.0
        bearing = math.degrees(math.atan2(scenario.target[1], scenario.target[0]))
        assert abs(bearing) <= 45.0
        assert 1 <= len(scenario.obstacles) <= 3
        assert bool(scenario.events) == (suite == "dynamic")
        for thing in (*scenario.obstacles, *scenario.distractors):
            assert footprint_distance(thing, (0.0, 0.0)) >= START_KEEP_OUT_M
            assert footprint_distance(thing, scenario.target) >= TARGET_KEEP_OUT_M
    assert random_scenario(1, suite) != random_scenario(2, suite)
