"""Graded worlds (sim/graded.py) and the measures of a layout (sim/difficulty.py)."""

import math

import pytest

from sim.difficulty import NO_PATH, measure
from sim.generator import random_scenario
from sim.graded import LEVELS
from sim.robot import CAMERA_HFOV_DEG
from sim.scenario import DIFFICULTY_KEYS, Box, Event, Pose, Scenario, Target
from sim.scenario_file import dump_scenario, parse_scenario


def _world(*obstacles: Box, target=(3.0, 0.0), events=()) -> Scenario:
    return Scenario(name="t", seed=1, robot=Pose(), targets=(Target("red", *target),),
                    obstacles=obstacles, events=events)


def test_an_open_floor_is_a_straight_visible_way():
    found = measure(_world())
    assert found["path_ratio"] == pytest.approx(1.0, abs=0.03), found
    assert found["path_m"] == pytest.approx(2.5, abs=0.08), found  # to the 0.5 m reach circle
    assert found["visible"] == 1.0 and found["sudden"] == 0.0, found


def test_a_wall_across_the_way_lengthens_the_path_and_hides_the_target():
    wall = Box(1.5, 0.0, (0.12, 2.0, 0.5))
    found = measure(_world(wall))
    assert found["path_ratio"] > 1.2 and found["visible"] == 0.0, found
    low = measure(_world(Box(1.5, 0.0, (0.12, 2.0, 0.2))))  # below the stripes: seen over
    assert low["visible"] == 1.0, low


def _room_with_a_door(half_gap_m: float) -> list[Box]:
    """A closed room round the start whose only way out, toward the target, is a gap in
    its front wall (at x 1.5 m) 2 x half_gap_m wide."""
    front = [Box(1.5, side * (half_gap_m + 1.0), (0.12, 2.0, 0.5)) for side in (1, -1)]
    sides = [Box(0.5, side * (half_gap_m + 2.06), (2.2, 0.12, 0.5)) for side in (1, -1)]
    return [*front, *sides, Box(-0.6, 0.0, (0.12, 2 * half_gap_m + 4.3, 0.5))]


def test_the_narrowest_gap_on_the_way_is_the_clearance():
    """The body turns in a 0.36 m circle: a 0.3 m door is shut to it, a 0.7 m one open
    with its half-width as the bottleneck."""
    shut = measure(_world(*_room_with_a_door(0.15)))
    assert shut["path_m"] == NO_PATH and shut["clearance_m"] == NO_PATH, shut
    door = measure(_world(*_room_with_a_door(0.35)))
    assert door["path_m"] > 0 and door["clearance_m"] == pytest.approx(0.35, abs=0.03), door
    open_floor = measure(_world(Box(1.5, 1.4, (0.12, 2.0, 0.5))))
    assert open_floor["clearance_m"] > 1.0, "one wall on an open floor: the way keeps clear"


def test_a_target_behind_is_out_of_view_and_events_count_as_sudden():
    found = measure(_world(target=(-2.0, 0.5), events=(Event("target_first_seen", 0.6,
                                                              (0.3, 0.6, 0.8)),)))
    assert found["visible"] == 0.0 and found["sudden"] == 1.0, found


@pytest.mark.parametrize("level", sorted(LEVELS))
def test_each_levels_worlds_are_files_with_their_measures(level):
    for seed in range(1, 9):
        scenario = random_scenario(seed, f"graded-{level}")
        again = random_scenario(seed, f"graded-{level}")
        assert dump_scenario(scenario) == dump_scenario(again), "a seed is one world"
        text = dump_scenario(scenario)
        assert parse_scenario(text, "<again>") == scenario, text
        difficulty = dict(scenario.difficulty)
        assert tuple(difficulty) == DIFFICULTY_KEYS and difficulty["level"] == level, text
        assert difficulty["path_m"] > 0 and difficulty["clearance_m"] > 0.18, text
        spec = LEVELS[level]
        assert difficulty["sudden"] == spec.sudden == len(scenario.events), text
        distance = math.dist((0.0, 0.0), scenario.target)
        assert spec.distance_m[0] <= distance <= spec.distance_m[1], text
        if spec.bearing_deg[0] > CAMERA_HFOV_DEG / 2:  # out of the eye's start view
            assert difficulty["visible"] == 0.0, text


def test_the_levels_rise_in_what_they_ask():
    """Over 20 worlds a level: the way gets longer to level 3 and longest at 5, the target
    is out of view from the start at 4 and 5, the sudden obstacles are 0, 1, 1, 1, 2, and
    level 5 has the trap's three walls and its clutter."""
    measures = {level: [dict(random_scenario(seed, f"graded-{level}").difficulty)
                        for seed in range(1, 21)] for level in LEVELS}

    def mean(level, key):
        return sum(world[key] for world in measures[level]) / 20

    lengths = [mean(level, "path_m") for level in sorted(LEVELS)]
    assert lengths[0] < lengths[1] < lengths[2] and max(lengths) == lengths[4], lengths
    assert mean(4, "visible") == mean(5, "visible") == 0.0
    assert [mean(level, "sudden") for level in sorted(LEVELS)] == [0, 1, 1, 1, 2]
    assert all(len(random_scenario(s, "graded-5").obstacles) >= 4 for s in range(1, 6))


def test_a_difficulty_table_names_only_known_measures():
    text = dump_scenario(random_scenario(1, "graded-1")).replace("path_m =", "paths =")
    with pytest.raises(Exception, match=r"difficulty\.paths: unknown key"):
        parse_scenario(text, "<edited>")
