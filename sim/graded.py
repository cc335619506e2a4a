"""Graded worlds: five levels of one target each, harder as the level rises, from a seed.

Each level draws from the families the field's benchmarks use (BARN, Perille et al. 2020),
more of them and harder as it rises (LEVELS says which):
clutter (boxes along the way, closer together), a wall across the way, a U-shaped trap
opening toward the robot (a reactive program's local minimum), the target out of the eye's
start view (beside or behind the robot: it must search), a far target, sudden obstacles
(events: one when the target is first seen, one more each time it is seen again) and
distractors of the target's colour.  Every world is checked by the scenario loader and
has a free path for the body (sim/difficulty.py); its measures are written into it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from sim.scenario import (
    START_KEEP_OUT_M,
    TARGET_KEEP_OUT_M,
    Box,
    Distractor,
    Event,
    Limits,
    Pose,
    Scenario,
    Target,
    footprint_distance,
)
from sim.scenario_file import dump_scenario, parse_scenario

BOX_HEIGHT_M = (0.2, 0.5)  # as the random suites' boxes
WALL_THICKNESS_M = 0.12


@dataclass(frozen=True)
class Level:
    """What a level's worlds are drawn from (ranges are uniform, m and deg)."""

    distance_m: tuple[float, float]  # start to target
    bearing_deg: tuple[float, float]  # |bearing| of the target from the start heading
    boxes: tuple[int, int]  # clutter boxes along the way, inclusive
    gap_m: float  # the least distance between two clutter boxes' centres
    wall: str  # "", "wall" or "trap": what stands across the way
    sudden: int  # obstacles placed by events
    like_target: tuple[int, int]  # distractors of the target's colour, inclusive
    decisions: int  # the decision budget (the random suites': 150)


# 1 the static suite's kind; 2 clutter and a sudden obstacle; 3 a wall and a far target
# in view; 4 the target beside the robot at the start; 5 a trap, the target behind
LEVELS = {
    1: Level((1.5, 2.5), (0, 25), (1, 1), 0.6, "", 0, (0, 0), 150),
    2: Level((2.0, 3.5), (0, 45), (3, 4), 0.5, "", 1, (0, 1), 200),
    3: Level((3.5, 5.0), (0, 30), (1, 2), 0.5, "wall", 1, (1, 1), 250),
    4: Level((2.0, 3.5), (40, 100), (2, 3), 0.5, "", 1, (1, 2), 250),
    5: Level((4.0, 5.5), (90, 160), (1, 2), 0.5, "trap", 2, (2, 2), 300),
}


def graded_suite(level: int) -> str:
    """The suite name of a level's worlds (what `qbo eval --suite graded` runs)."""
    return f"graded-{level}"


GRADED_SUITES = tuple(graded_suite(level) for level in LEVELS)


def suite_level(suite: str) -> int | None:
    """The level of a graded suite's name; None for any other suite."""
    return int(suite.rsplit("-", 1)[1]) if suite in GRADED_SUITES else None


def graded_scenario(seed: int, level: int, noise_scale: float = 1.0) -> Scenario:
    """World `seed` of `level` (1-5): the same seed and level give the same world."""
    from sim.difficulty import NO_PATH, measure  # scipy's import (0.4 s) for graded runs only

    spec = LEVELS[level]
    rng = np.random.default_rng([seed, 100 + level])
    for _attempt in range(50):  # a layout without a free path for the body is drawn again
        scenario = _draw(rng, seed, level, spec, noise_scale)
        measures = measure(scenario)
        if measures["path_m"] != NO_PATH:
            break
    else:
        raise RuntimeError(f"graded level {level} seed {seed}: no world with a free path")
    scenario = replace(scenario, difficulty=(("level", float(level)), *measures.items()))
    return parse_scenario(dump_scenario(scenario), f"<generated {scenario.name}>")


def _draw(rng, seed: int, level: int, spec: Level, noise_scale: float) -> Scenario:
    distance = rng.uniform(*spec.distance_m)
    bearing = math.radians(rng.choice([-1.0, 1.0]) * rng.uniform(*spec.bearing_deg))
    target = (distance * math.cos(bearing), distance * math.sin(bearing))
    along = np.array([math.cos(bearing), math.sin(bearing)])
    left = np.array([-along[1], along[0]])
    back = rng.uniform(0.45, 0.6)  # where a wall or trap stands, a fraction of the way
    obstacles = _across(rng, spec.wall, back * distance, along, left)
    nearest = back + 0.15 if obstacles else 0.2  # clutter beyond it: the trap's mouth open
    wanted = len(obstacles) + int(rng.integers(spec.boxes[0], spec.boxes[1] + 1))
    for _ in range(300):
        if len(obstacles) == wanted:
            break
        at = rng.uniform(nearest, 0.85) * distance * along + rng.normal(0.0, 0.35) * left
        box = Box(float(at[0]), float(at[1]), (float(rng.uniform(0.2, 0.4)),
                                               float(rng.uniform(0.3, 0.6)),
                                               float(rng.uniform(*BOX_HEIGHT_M))),
                  float(rng.uniform(-90, 90)))
        if _room(box, target, obstacles, spec.gap_m):
            obstacles.append(box)
    colour = "red"
    distractors: list[Distractor] = []
    wanted = int(rng.integers(spec.like_target[0], spec.like_target[1] + 1))
    for _ in range(300):
        if len(distractors) == wanted:
            break
        at = rng.uniform(0.3, 1.1) * distance * along \
            + rng.choice([-1.0, 1.0]) * rng.uniform(0.6, 1.4) * left
        size = float(rng.uniform(0.15, 0.3))
        candidate = Distractor(float(at[0]), float(at[1]), str(rng.choice(["box", "cylinder"])),
                               (size, size, float(rng.uniform(0.3, 0.6))), colour=colour)
        if _room(candidate, target, obstacles, 0.5):
            distractors.append(candidate)
    events = tuple(Event("target_first_seen" if i == 0 else "target_seen_again",
                         float(rng.uniform(0.5, 0.8)), (0.3, float(rng.uniform(0.5, 0.7)), 0.8),
                         float(rng.normal(0.0, 0.05))) for i in range(spec.sudden))
    return Scenario(
        name=f"{graded_suite(level)}-{seed}", seed=seed, robot=Pose(),
        targets=(Target(colour, *target),), obstacles=tuple(obstacles),
        distractors=tuple(distractors), events=events, noise_scale=noise_scale,
        limits=Limits(max_decisions=spec.decisions, max_robot_time_s=2.7 * spec.decisions),
        description=f"graded world, level {level}, seed {seed}")


def _across(rng, kind: str, ahead_m: float, along: np.ndarray, left: np.ndarray) -> list[Box]:
    """A wall, or a U-shaped trap opening toward the robot, across the way `ahead_m`."""
    if not kind:
        return []
    yaw = math.degrees(math.atan2(along[1], along[0]))
    back = ahead_m * along + rng.uniform(-0.25, 0.25) * left
    height = float(rng.uniform(0.4, 0.6))
    width = float(rng.uniform(1.0, 1.6) if kind == "wall" else rng.uniform(1.1, 1.5))
    parts = [Box(float(back[0]), float(back[1]), (WALL_THICKNESS_M, width, height), yaw)]
    if kind == "trap":
        arm = float(rng.uniform(0.6, 0.9))
        for side in (-1.0, 1.0):
            centre = back - (arm / 2) * along + side * (width / 2 - WALL_THICKNESS_M / 2) * left
            parts.append(Box(float(centre[0]), float(centre[1]),
                             (arm, WALL_THICKNESS_M, height), yaw))
    return parts


def _room(thing: Box | Distractor, target, others: list[Box], gap_m: float) -> bool:
    """Clear of the start (room to turn), the target (room to reach it) and `others`."""
    if footprint_distance(thing, (0.0, 0.0)) < START_KEEP_OUT_M:
        return False
    if footprint_distance(thing, target) < TARGET_KEEP_OUT_M:
        return False
    return all(footprint_distance(other, (thing.x, thing.y)) > gap_m / 2 + 0.1
               for other in others)
