"""Scenario files: the worlds in TOML under data/scenarios/, their one loader and writer
(a bad file is a ScenarioError naming the file, the key and the reason).

    name = "experiment1"                                  and seed = 1
    [robot]        x, y (m), yaw_deg (CCW)              start pose, world frame
    [target]       x, y (m), name = "red"               the striped post to reach
    [[targets]]    name (red, blue, green), x, y (m)      instead, a mission's targets
    goals = ["red", "blue", "home"]                     in order; home: the start pose
    [[obstacles]]  x, y, size = [sx, sy, sz] (m), yaw_deg   static boxes
    [[distractors]] x, y, shape = "box" | "cylinder", size, colour (default "red")
    [[events]]     when = "target_first_seen" | "target_seen_again", ahead, size, lateral
    [noise]        scale (0 ideal robot, 1 default disturbances)
    [limits]       max_decisions, max_robot_time_s (or max_sim_time_s), reach_distance_m
    [difficulty]   level and measures (numbers): a graded world's (sim/difficulty.py)
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

from sim.looks import HOME, TARGET_NAMES
from sim.scenario import (
    DIFFICULTY_KEYS,
    EVENT_KINDS,
    REPO,
    ROBOT_CLEARANCE_M,
    SHAPES,
    TARGET_RADIUS_M,
    Box,
    Distractor,
    Event,
    Limits,
    Pose,
    Scenario,
    ScenarioError,
    Target,
    footprint_distance,
)

# the robot-time limit's first name, from when every robot was simulated: still read
OLD_ROBOT_TIME_KEY = "max_sim_time_s"

SCENARIO_DIR = REPO / "data" / "scenarios"


def resolve(name_or_path: str | Path) -> Path:
    """A scenario name under data/scenarios/ ("experiment1") or a path to a file."""
    path = Path(name_or_path)
    if path.suffix == ".toml" or path.parent != Path("."):
        return path
    return SCENARIO_DIR / f"{name_or_path}.toml"


def load_scenario(name_or_path: str | Path) -> Scenario:
    path = resolve(name_or_path)
    source = str(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        known = ", ".join(sorted(p.stem for p in SCENARIO_DIR.glob("*.toml")))
        raise ScenarioError(source, "(file)", f"no such scenario file (known: {known})") \
            from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(source, "(file)", f"cannot read it: {exc}") from None
    return parse_scenario(text, source)


def parse_scenario(text: str, source: str = "<string>") -> Scenario:
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(source, "(toml)", f"not valid TOML: {exc}") from None
    return _Reader(source).scenario(data)


class _Reader:
    """Validates the parsed TOML table by table; each error names its key path."""

    def __init__(self, source: str):
        self.source = source
        self.one_target = True  # a [target] table (errors name `target`, not `targets[0]`)

    def fail(self, key: str, reason: str):
        raise ScenarioError(self.source, key, reason)

    def table(self, data: dict, key: str, allowed: set[str], required: set[str] = frozenset()):
        if not isinstance(data, dict):
            self.fail(key, f"must be a table, not {type(data).__name__}")
        for name in data:
            if name not in allowed:
                self.fail(f"{key}.{name}" if key else name,
                          f"unknown key (allowed here: {', '.join(sorted(allowed))})")
        for name in required:
            if name not in data:
                self.fail(f"{key}.{name}" if key else name, "missing")
        return data

    def number(self, data: dict, key: str, path: str, default=None, *, low=None, high=None,
               positive=False) -> float:
        if key not in data:
            if default is None:
                self.fail(path, "missing")
            return default
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, int | float):
            self.fail(path, f"must be a number, not {type(value).__name__} {value!r}")
        if not math.isfinite(value):
            self.fail(path, f"must be finite, not {value!r}")
        if positive and value <= 0:
            self.fail(path, f"must be > 0, not {value!r}")
        if low is not None and value < low:
            self.fail(path, f"must be >= {low}, not {value!r}")
        if high is not None and value > high:
            self.fail(path, f"must be <= {high}, not {value!r}")
        return float(value)

    def integer(self, data: dict, key: str, path: str, default=None, *, low=None) -> int:
        if key not in data:
            if default is None:
                self.fail(path, "missing")
            return default
        value = data[key]
        if isinstance(value, bool) or not isinstance(value, int):
            self.fail(path, f"must be an integer, not {type(value).__name__} {value!r}")
        if low is not None and value < low:
            self.fail(path, f"must be >= {low}, not {value!r}")
        return value

    def string(self, data: dict, key: str, path: str, default=None, choices=None) -> str:
        if key not in data:
            if default is None:
                self.fail(path, "missing")
            return default
        value = data[key]
        if not isinstance(value, str):
            self.fail(path, f"must be a string, not {type(value).__name__} {value!r}")
        if choices is not None and value not in choices:
            self.fail(path, f"must be one of {', '.join(choices)}, not {value!r}")
        return value

    def size(self, data: dict, path: str) -> tuple[float, float, float]:
        if "size" not in data:
            self.fail(f"{path}.size", "missing")
        value = data["size"]
        if not isinstance(value, list) or len(value) != 3:
            self.fail(f"{path}.size", f"must be a list of 3 numbers [x, y, z], not {value!r}")
        sizes = {str(i): v for i, v in enumerate(value)}
        return tuple(self.number(sizes, str(i), f"{path}.size[{i}]", positive=True, high=10.0)
                     for i in range(3))

    def array(self, data: dict, key: str) -> list[dict]:
        value = data.get(key, [])
        if not isinstance(value, list):
            self.fail(key, f"must be an array of tables ([[{key}]]), not {value!r}")
        return value

    def scenario(self, data: dict) -> Scenario:
        self.table(data, "", {"name", "seed", "description", "robot", "target", "targets",
                              "goals", "obstacles", "distractors", "events", "noise", "limits",
                              "difficulty"},
                   {"name"})
        name = self.string(data, "name", "name")
        seed = self.integer(data, "seed", "seed", 1, low=0)
        robot = self.table(data.get("robot", {}), "robot", {"x", "y", "yaw_deg"})
        start = Pose(self.number(robot, "x", "robot.x", 0.0),
                     self.number(robot, "y", "robot.y", 0.0),
                     self.number(robot, "yaw_deg", "robot.yaw_deg", 0.0))
        targets = self.targets(data)
        goals = self.goals(data, targets)
        obstacles = tuple(self.box(item, f"obstacles[{i}]")
                          for i, item in enumerate(self.array(data, "obstacles")))
        distractors = tuple(self.distractor(item, f"distractors[{i}]")
                            for i, item in enumerate(self.array(data, "distractors")))
        events = tuple(self.event(item, f"events[{i}]")
                       for i, item in enumerate(self.array(data, "events")))
        noise = self.table(data.get("noise", {}), "noise", {"scale"})
        limits_table = self.table(data.get("limits", {}), "limits",
                                  {"max_decisions", "max_robot_time_s", "reach_distance_m",
                                   OLD_ROBOT_TIME_KEY})
        if OLD_ROBOT_TIME_KEY in limits_table:
            if "max_robot_time_s" in limits_table:
                self.fail(f"limits.{OLD_ROBOT_TIME_KEY}",
                          "give max_robot_time_s only (max_sim_time_s is its old name)")
            limits_table = {("max_robot_time_s" if key == OLD_ROBOT_TIME_KEY else key): value
                            for key, value in limits_table.items()}
        limits = Limits(
            self.integer(limits_table, "max_decisions", "limits.max_decisions", 200, low=1),
            self.number(limits_table, "max_robot_time_s", "limits.max_robot_time_s", 600.0,
                        positive=True),
            self.number(limits_table, "reach_distance_m", "limits.reach_distance_m", 0.5,
                        positive=True))
        scenario = Scenario(
            name=name, seed=seed, robot=start, targets=targets, goals=goals, obstacles=obstacles,
            distractors=distractors, events=events,
            noise_scale=self.number(noise, "scale", "noise.scale", 1.0, low=0.0, high=10.0),
            limits=limits, description=self.string(data, "description", "description", ""),
            difficulty=self.difficulty(data.get("difficulty", {})))
        self.check_layout(scenario)
        return scenario

    def targets(self, data: dict) -> tuple[Target, ...]:
        if "target" not in data and "targets" not in data:
            self.fail("target", "missing (one [target], or [[targets]] for a mission)")
        if "target" in data and "targets" in data:
            self.fail("targets", "give one [target] or a list of [[targets]], not both")
        self.one_target = "target" in data
        if self.one_target:
            item = self.table(data["target"], "target", {"x", "y", "name"}, {"x", "y"})
            return (Target(self.string(item, "name", "target.name", "red", TARGET_NAMES),
                           self.number(item, "x", "target.x"), self.number(item, "y", "target.y")),)
        items = self.array(data, "targets")
        if not items:
            self.fail("targets", "must list at least one target")
        targets: list[Target] = []
        for i, item in enumerate(items):
            path = f"targets[{i}]"
            self.table(item, path, {"name", "x", "y"}, {"name", "x", "y"})
            name = self.string(item, "name", f"{path}.name", choices=TARGET_NAMES)
            if any(t.name == name for t in targets):
                self.fail(f"{path}.name", f"duplicate target name {name!r} (each target has "
                          "its own look, and a goal names one)")
            targets.append(Target(name, self.number(item, "x", f"{path}.x"),
                                  self.number(item, "y", f"{path}.y")))
        return tuple(targets)

    def goals(self, data: dict, targets: tuple[Target, ...]) -> tuple[str, ...]:
        if "goals" not in data:
            return tuple(t.name for t in targets)
        goals = data["goals"]
        if not isinstance(goals, list) or not goals:
            self.fail("goals", f"must be a non-empty list of goal names, not {goals!r}")
        known = [t.name for t in targets] + [HOME]
        for i, goal in enumerate(goals):
            if goal not in known:
                self.fail(f"goals[{i}]", f"unknown goal {goal!r} (known: {', '.join(known)})")
            if i == 0 and goal == HOME:
                self.fail("goals[0]", "the mission starts at home: home cannot be its first goal")
            if i > 0 and goal == goals[i - 1]:
                self.fail(f"goals[{i}]", f"{goal!r} twice in a row: the second is already "
                          "reached")
        return tuple(goals)

    def box(self, item: dict, path: str) -> Box:
        self.table(item, path, {"x", "y", "size", "yaw_deg"}, {"x", "y", "size"})
        return Box(self.number(item, "x", f"{path}.x"), self.number(item, "y", f"{path}.y"),
                   self.size(item, path), self.number(item, "yaw_deg", f"{path}.yaw_deg", 0.0))

    def distractor(self, item: dict, path: str) -> Distractor:
        self.table(item, path, {"x", "y", "shape", "size", "yaw_deg", "colour"},
                   {"x", "y", "size"})
        return Distractor(self.number(item, "x", f"{path}.x"),
                          self.number(item, "y", f"{path}.y"),
                          self.string(item, "shape", f"{path}.shape", "box", SHAPES),
                          self.size(item, path),
                          self.number(item, "yaw_deg", f"{path}.yaw_deg", 0.0),
                          self.string(item, "colour", f"{path}.colour", "red", TARGET_NAMES))

    def difficulty(self, table: dict) -> tuple[tuple[str, float], ...]:
        self.table(table, "difficulty", set(DIFFICULTY_KEYS))
        return tuple((key, self.number(table, key, f"difficulty.{key}"))
                     for key in DIFFICULTY_KEYS if key in table)

    def event(self, item: dict, path: str) -> Event:
        self.table(item, path, {"when", "ahead", "size", "lateral"}, {"when", "ahead", "size"})
        return Event(self.string(item, "when", f"{path}.when", choices=EVENT_KINDS),
                     self.number(item, "ahead", f"{path}.ahead", positive=True, high=10.0),
                     self.size(item, path),
                     self.number(item, "lateral", f"{path}.lateral", 0.0))

    def check_layout(self, scenario: Scenario) -> None:
        start = (scenario.robot.x, scenario.robot.y)
        # (key, how an error names it, target)
        places = [("target", "the target", t) if self.one_target else
                  (f"targets[{i}]", f"targets[{i}]", t) for i, t in enumerate(scenario.targets)]
        for i, (key, _, target) in enumerate(places):
            if math.dist(start, target.position) < ROBOT_CLEARANCE_M + TARGET_RADIUS_M:
                self.fail(key, f"overlaps the robot's start at {start}")
            for _, earlier_name, earlier in places[:i]:
                if math.dist(target.position, earlier.position) < 2 * TARGET_RADIUS_M:
                    self.fail(key, f"overlaps {earlier_name} at {earlier.position}")
        things = [(f"obstacles[{i}]", o) for i, o in enumerate(scenario.obstacles)] + \
                 [(f"distractors[{i}]", d) for i, d in enumerate(scenario.distractors)]
        for path, thing in things:
            if footprint_distance(thing, start) < ROBOT_CLEARANCE_M:
                self.fail(path, f"overlaps the robot's start at {start}")
            for _, name, target in places:
                if footprint_distance(thing, target.position) < TARGET_RADIUS_M:
                    self.fail(path, f"overlaps {name} at {target.position}")


def dump_scenario(scenario: Scenario) -> str:
    """The scenario as TOML that load_scenario reads back to an equal Scenario."""

    def num(value: float) -> str:
        return repr(float(value))

    def size(values) -> str:
        return "[" + ", ".join(num(v) for v in values) + "]"

    lines = [f"name = {_toml_string(scenario.name)}", f"seed = {scenario.seed}"]
    if scenario.description:
        lines.append(f"description = {_toml_string(scenario.description)}")
    one_red_target = scenario.goals == ("red",) and len(scenario.targets) == 1
    if not one_red_target:
        lines.append("goals = [" + ", ".join(_toml_string(g) for g in scenario.goals) + "]")
    r = scenario.robot
    lines += ["", "[robot]", f"x = {num(r.x)}", f"y = {num(r.y)}", f"yaw_deg = {num(r.yaw_deg)}"]
    if one_red_target:
        lines += ["", "[target]", f"x = {num(scenario.target[0])}",
                  f"y = {num(scenario.target[1])}"]
    for t in scenario.targets if not one_red_target else ():
        lines += ["", "[[targets]]", f"name = {_toml_string(t.name)}", f"x = {num(t.x)}",
                  f"y = {num(t.y)}"]
    for o in scenario.obstacles:
        lines += ["", "[[obstacles]]", f"x = {num(o.x)}", f"y = {num(o.y)}",
                  f"size = {size(o.size)}", f"yaw_deg = {num(o.yaw_deg)}"]
    for d in scenario.distractors:
        lines += ["", "[[distractors]]", f"x = {num(d.x)}", f"y = {num(d.y)}",
                  f'shape = "{d.shape}"', f"size = {size(d.size)}", f"yaw_deg = {num(d.yaw_deg)}",
                  f'colour = "{d.colour}"']
    for e in scenario.events:
        lines += ["", "[[events]]", f'when = "{e.when}"', f"ahead = {num(e.ahead)}",
                  f"size = {size(e.size)}", f"lateral = {num(e.lateral)}"]
    lim = scenario.limits
    lines += ["", "[noise]", f"scale = {num(scenario.noise_scale)}", "", "[limits]",
              f"max_decisions = {lim.max_decisions}",
              f"max_robot_time_s = {num(lim.max_robot_time_s)}",
              f"reach_distance_m = {num(lim.reach_distance_m)}"]
    if scenario.difficulty:
        lines += ["", "[difficulty]", *(f"{key} = {num(value)}"
                                        for key, value in scenario.difficulty)]
    return "\n".join(lines) + "\n"


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n") + '"'
