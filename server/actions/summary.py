"""A run's summary.json, as the dataclasses it is: a goal's, a mission's, a goal's row.

One serialisation: `to_json()` gives the file's object (the keys in the order of the
fields) and `summary_from_json()` reads one back; code reads attributes, never keys.
The file keeps its names: the robot's clock is `sim_time_s` there (the name it had when
every robot was simulated), `robot_time_s` here.  Numbers are rounded where they are
made (actions/goal_executor.py, actions/mission.py), so a summary read back equals the
one written.
"""

from __future__ import annotations

import json
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path

# the file's name for a field, where the two differ
_FILE_KEYS = {"robot_time_s": "sim_time_s"}
_FIELD_NAMES = {key: name for name, key in _FILE_KEYS.items()}


def _to_file(data: dict) -> dict:
    return {_FILE_KEYS.get(name, name): value for name, value in data.items()}


def _from_file(cls, data: dict) -> dict:
    """The fields of `cls` from a file's object; ValueError naming a missing key."""
    values = {_FIELD_NAMES.get(key, key): value for key, value in data.items()}
    known = {f.name for f in fields(cls)}
    missing = [f.name for f in fields(cls) if f.name not in values
               and f.default is MISSING and f.default_factory is MISSING]
    if missing:
        keys = ", ".join(_FILE_KEYS.get(name, name) for name in missing)
        raise ValueError(f"not a {cls.__name__}: no {keys}")
    return {name: value for name, value in values.items() if name in known}


@dataclass
class GoalRow:
    """A goal's line in a mission's summary (its `per_goal` list)."""

    goal: str
    status: str
    reached: bool
    decisions: int
    robot_time_s: float
    path_length_m: float | None
    start_distance_m: float | None
    final_distance_m: float | None
    odometry_heading_error_deg: float | None

    def to_json(self) -> dict:
        return _to_file(asdict(self))

    @classmethod
    def from_json(cls, data: dict) -> GoalRow:
        return cls(**_from_file(cls, data))


@dataclass
class GoalSummary:
    """How one goal went (summary.json of a single-target run).  None where a real
    robot cannot know (its truth: distances, path, collisions)."""

    scenario: str
    seed: int
    goal: str
    status: str  # EndStatus's value
    reached: bool
    decisions: int
    bad_lines: int
    robot_time_s: float  # from the goal's start (the first goal's: the world's)
    wall_time_s: float
    wall_time_split_s: dict[str, float]  # physics, camera, recognition, recording, ...
    path_length_m: float | None
    start_distance_m: float | None
    final_distance_m: float | None
    odometry_heading_error_deg: float | None
    collisions: int | None
    contacts: dict | None  # actions/mission.py's contact_counts
    noise_scale: float
    # when a real robot's criterion would have ended the goal, and how far from the goal
    # the robot truly was then (None: not known)
    sensed_reached: dict | None
    events: list[dict] = field(default_factory=list)
    ros_timing: dict | None = None  # a robot over ROS: how its time went; else absent
    program: str | None = None  # the decision program that played it, when known
    reason: str | None = None  # why it failed, when it did (a lost robot, an error)

    def row(self) -> GoalRow:
        return GoalRow(self.goal, self.status, self.reached, self.decisions,
                       self.robot_time_s, self.path_length_m, self.start_distance_m,
                       self.final_distance_m, self.odometry_heading_error_deg)

    def to_json(self) -> dict:
        data = _to_file(asdict(self))
        for unknown in ("ros_timing", "program", "reason"):
            if data[unknown] is None:
                del data[unknown]
        return data

    @classmethod
    def from_json(cls, data: dict) -> GoalSummary:
        return cls(**_from_file(cls, data))


@dataclass
class MissionSummary:
    """How a mission of several goals went, with a row per goal tried."""

    scenario: str
    seed: int
    goals: list[str]
    status: str  # its last goal's, `interrupted` between goals, or `under_way`
    reached: bool  # every goal
    goals_reached: int
    decisions: int
    robot_time_s: float
    wall_time_s: float
    path_length_m: float | None
    odometry_heading_error_deg: float | None
    collisions: int | None
    contacts: dict | None
    noise_scale: float
    per_goal: list[GoalRow]
    events: list[dict]
    program: str | None = None  # the decision program that played it, when known
    reason: str | None = None  # why it failed, when it did (a lost robot, an error)

    def to_json(self) -> dict:
        data = {"scenario": self.scenario, "seed": self.seed, "mission": True}
        data.update(_to_file(asdict(self)))
        for unknown in ("program", "reason"):
            if data[unknown] is None:
                del data[unknown]
        data["per_goal"] = [row.to_json() for row in self.per_goal]
        return data

    @classmethod
    def from_json(cls, data: dict) -> MissionSummary:
        values = _from_file(cls, data)
        values["per_goal"] = [GoalRow.from_json(row) for row in values["per_goal"]]
        return cls(**values)


Summary = GoalSummary | MissionSummary


def read_summary(folder: Path) -> Summary:
    """The summary.json in a run's record folder."""
    return summary_from_json(json.loads((folder / "summary.json").read_text()))


def summary_from_json(data: dict) -> Summary:
    """summary.json's object as the summary it is (a mission's says `"mission": true`)."""
    return MissionSummary.from_json(data) if data.get("mission") else \
        GoalSummary.from_json(data)
