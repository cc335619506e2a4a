"""A scenario: the world a run happens in (robot, targets, obstacles, distractors,
events, noise, limits), as frozen dataclasses.

Its file format, TOML under data/scenarios/, is read and written by sim/scenario_file.py.
A bad scenario is rejected with ScenarioError naming the file, the key and the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from sim import errors
from sim.looks import HOME

REPO = Path(__file__).resolve().parents[1]

ROBOT_CLEARANCE_M = 0.20  # the body radius 0.13 m, the wheels' 0.15 m, and a margin
TARGET_RADIUS_M = 0.10  # the striped post (sim/world.py)
TARGET_KEEP_OUT_M = 0.45  # so that the reach distance (0.5 m) stays reachable
START_KEEP_OUT_M = ROBOT_CLEARANCE_M + 0.15  # room to turn in place at the start
# when an event's obstacle is placed: the first sighting of the target; each sighting
# after the target was lost (the first such event at the first, the next at the next)
EVENT_KINDS = ("target_first_seen", "target_seen_again")
# a graded world's [difficulty]: its level and its layout's measures (sim/difficulty.py)
DIFFICULTY_KEYS = ("level", "path_m", "path_ratio", "clearance_m", "mean_clearance_m",
                   "visible", "sudden", "like_target")
SHAPES = ("box", "cylinder")


class ScenarioError(errors.ScenarioError):
    """`file: key: reason`."""

    def __init__(self, source: str, key: str, reason: str):
        super().__init__(f"{source}: {key}: {reason}")
        self.source, self.key, self.reason = source, key, reason


@dataclass(frozen=True)
class Pose:
    x: float = 0.0
    y: float = 0.0
    yaw_deg: float = 0.0


@dataclass(frozen=True)
class Box:
    x: float
    y: float
    size: tuple[float, float, float]
    yaw_deg: float = 0.0


@dataclass(frozen=True)
class Target:
    """A striped post; its name is its look (sim/looks.py), one class of the eye."""

    name: str
    x: float
    y: float

    @property
    def position(self) -> tuple[float, float]:
        return (self.x, self.y)


@dataclass(frozen=True)
class Distractor:
    x: float
    y: float
    shape: str
    size: tuple[float, float, float]
    yaw_deg: float = 0.0
    colour: str = "red"  # a target's colour on something that is not a target


@dataclass(frozen=True)
class Event:
    when: str
    ahead: float  # m, from the robot along its line to the target
    size: tuple[float, float, float]
    lateral: float = 0.0  # m, to the left of that line


@dataclass(frozen=True)
class Limits:
    max_decisions: int = 200  # per goal
    max_robot_time_s: float = 600.0  # robot seconds per goal (the clock of a real one: wall)
    reach_distance_m: float = 0.5  # robot centre to target (or home) centre, ground truth


@dataclass(frozen=True)
class Scenario:
    """A world and its mission: the goals in order, each a target's name or `home`
    (a single-target scenario is a mission of one goal, its target's name)."""

    name: str
    seed: int
    robot: Pose
    targets: tuple[Target, ...]
    goals: tuple[str, ...] = ()  # () means every target, in the order given
    obstacles: tuple[Box, ...] = ()
    distractors: tuple[Distractor, ...] = ()
    events: tuple[Event, ...] = ()
    noise_scale: float = 1.0
    limits: Limits = field(default_factory=Limits)
    description: str = ""
    difficulty: tuple[tuple[str, float], ...] = ()  # a graded world's level and measures

    def __post_init__(self):
        if not self.goals:
            object.__setattr__(self, "goals", tuple(t.name for t in self.targets))

    @property
    def target(self) -> tuple[float, float]:
        """Where the first goal is: a single-target scenario's target."""
        return self.goal_position(self.goals[0])

    def goal_position(self, goal: str) -> tuple[float, float]:
        """A goal's place in the world frame: its target's centre, or the start (home)."""
        if goal == HOME:
            return (self.robot.x, self.robot.y)
        for target in self.targets:
            if target.name == goal:
                return target.position
        raise KeyError(f"scenario {self.name}: no target {goal!r} "
                       f"(targets: {', '.join(t.name for t in self.targets)})")

    @property
    def is_mission(self) -> bool:
        """More than one goal (docs/reference/protocol.md, Missions)."""
        return len(self.goals) > 1


def footprint_distance(thing: Box | Distractor, point: tuple[float, float]) -> float:
    """Distance in the floor plane from a point to a box's (rotated) footprint; 0 inside."""
    yaw = math.radians(thing.yaw_deg)
    dx, dy = point[0] - thing.x, point[1] - thing.y
    local_x = math.cos(yaw) * dx + math.sin(yaw) * dy
    local_y = -math.sin(yaw) * dx + math.cos(yaw) * dy
    out_x = max(abs(local_x) - thing.size[0] / 2, 0.0)
    out_y = max(abs(local_y) - thing.size[1] / 2, 0.0)
    return math.hypot(out_x, out_y)


# ------------------------------------------------------------------ writing


