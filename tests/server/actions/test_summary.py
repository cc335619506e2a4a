"""summary.json as dataclasses (server/actions/summary.py): one serialisation, both ways."""

import json

import pytest

from server.actions.summary import GoalRow, GoalSummary, MissionSummary, summary_from_json

GOAL = GoalSummary(
    scenario="experiment1", seed=1, goal="red", status="reached", reached=True, decisions=10,
    bad_lines=0, robot_time_s=71.7, wall_time_s=6.8, wall_time_split_s={"physics": 3.1},
    path_length_m=2.18, start_distance_m=1.998, final_distance_m=0.455,
    odometry_heading_error_deg=5.26, collisions=0, contacts={"total": 0}, noise_scale=1.0,
    sensed_reached={"decision": 10, "true_distance_m": 0.46},
    events=[{"goal": "red", "decision": 10, "sim_time_s": 71.7, "kind": "reached"}])


def test_a_goal_s_file_keeps_its_keys_and_reads_back_equal():
    data = json.loads(json.dumps(GOAL.to_json()))
    assert list(data)[:8] == ["scenario", "seed", "goal", "status", "reached", "decisions",
                              "bad_lines", "sim_time_s"]
    assert "ros_timing" not in data  # only a robot over ROS has one
    assert summary_from_json(data) == GOAL


def test_a_mission_s_file_says_so_and_reads_back_equal():
    mission = MissionSummary(
        scenario="mission1", seed=1, goals=["red", "home"], status="reached", reached=False,
        goals_reached=1, decisions=10, robot_time_s=71.7, wall_time_s=6.8, path_length_m=2.2,
        odometry_heading_error_deg=5.3, collisions=0, contacts=None, noise_scale=1.0,
        per_goal=[GOAL.row()], events=[])
    data = json.loads(json.dumps(mission.to_json()))
    assert data["mission"] is True and data["per_goal"][0]["sim_time_s"] == 71.7
    assert list(data)[:4] == ["scenario", "seed", "mission", "goals"]
    read = summary_from_json(data)
    assert read == mission and isinstance(read.per_goal[0], GoalRow)


def test_a_file_without_a_key_names_it():
    data = GOAL.to_json()
    del data["sim_time_s"]
    with pytest.raises(ValueError, match="no sim_time_s"):
        summary_from_json(data)
