"""Random scenarios for the evaluation, from a seed.

The target is 1.5-3 m away at a bearing within +-45 deg of the robot's start heading;
one to three obstacles, the first always on the way (between robot and target), the
others anywhere around; up to two red distractors off the way; in the dynamic suite,
an obstacle placed on `target_first_seen`.  The mission suite (the protocol, Missions):
two or three targets of distinct colours, each 1.5-3 m from the goal before it and
within +-80 deg of the way the robot arrived there (a look from there can see it),
then home; an obstacle on the way of every leg, home's included; up to two distractors
of any target colour off the ways; the default budget a goal.  Nothing is placed on
the robot's start or a target (the loader's own layout check is applied to every
scenario made here).  The graded suites, graded-1 to graded-5, are sim/graded.py's.
"""

from __future__ import annotations

import math

import numpy as np

from sim.graded import GRADED_SUITES, graded_scenario, suite_level
from sim.looks import HOME, TARGET_NAMES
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

SUITES = ("static", "dynamic", "mission", *GRADED_SUITES)
MISSION_LEG_M = (1.5, 3.0)  # from one goal to the next
MISSION_TURN_DEG = 80.0  # the next target off the way the robot arrived, at most
TARGET_SPACING_M = 1.2  # between two targets, and between a target and the start


def random_scenario(seed: int, suite: str, noise_scale: float = 1.0) -> Scenario:
    if suite not in SUITES:
        raise ValueError(f"unknown suite {suite!r}, expected one of {SUITES}")
    if (level := suite_level(suite)) is not None:
        return graded_scenario(seed, level, noise_scale)
    rng = np.random.default_rng([seed, SUITES.index(suite)])
    if suite == "mission":
        return _mission(seed, rng, noise_scale)
    distance = rng.uniform(1.5, 3.0)
    bearing = math.radians(rng.uniform(-45.0, 45.0))
    target = (distance * math.cos(bearing), distance * math.sin(bearing))
    along = (math.cos(bearing), math.sin(bearing))
    left = (-along[1], along[0])

    obstacles: list[Box] = []
    wanted = int(rng.integers(1, 4))
    for _ in range(200):  # rejection sampling; the first (on the way) always fits
        if len(obstacles) == wanted:
            break
        if not obstacles:  # the first one on the way
            fraction = rng.uniform(0.35, 0.6)
            offset = rng.normal(0.0, 0.08)
            x = fraction * target[0] + offset * left[0]
            y = fraction * target[1] + offset * left[1]
            yaw = math.degrees(bearing) + rng.uniform(-20, 20)
        else:
            x = rng.uniform(-0.5, target[0] + 0.8)
            y = rng.uniform(min(0.0, target[1]) - 1.0, max(0.0, target[1]) + 1.0)
            yaw = rng.uniform(-90, 90)
        box = Box(float(x), float(y), (float(rng.uniform(0.2, 0.4)), float(rng.uniform(0.3, 0.6)),
                                        float(rng.uniform(0.2, 0.5))), float(yaw))
        if _clear(box, target, obstacles):
            obstacles.append(box)

    distractors: list[Distractor] = []
    for _ in range(int(rng.integers(0, 3))):
        side = rng.choice([-1.0, 1.0])
        at = rng.uniform(0.3, 1.0) * distance
        off = side * rng.uniform(0.6, 1.2)
        size = float(rng.uniform(0.15, 0.3))
        candidate = Distractor(float(at * along[0] + off * left[0]),
                               float(at * along[1] + off * left[1]),
                               str(rng.choice(["box", "cylinder"])),
                               (size, size, float(rng.uniform(0.3, 0.6))))
        if _clear(candidate, target, obstacles):
            distractors.append(candidate)

    events: tuple[Event, ...] = ()
    if suite == "dynamic":
        events = (Event("target_first_seen", float(rng.uniform(0.5, 0.8)),
                        (0.3, float(rng.uniform(0.5, 0.7)), 0.8), float(rng.normal(0.0, 0.05))),)
    scenario = Scenario(
        name=f"{suite}-{seed}", seed=seed, robot=Pose(), targets=(Target("red", *target),),
        obstacles=tuple(obstacles), distractors=tuple(distractors), events=events,
        noise_scale=noise_scale, limits=Limits(max_decisions=150, max_robot_time_s=400.0),
        description=f"random {suite} world, seed {seed}")
    # the loader's checks, so that a generated world is one a file could hold
    return parse_scenario(dump_scenario(scenario), f"<generated {scenario.name}>")


def _mission(seed: int, rng: np.random.Generator, noise_scale: float) -> Scenario:
    names = [str(name) for name in rng.permutation(TARGET_NAMES)[:int(rng.integers(2, 4))]]
    places: list[tuple[float, float]] = [(0.0, 0.0)]
    heading = 0.0  # the way the robot arrived at the last place (the start: its yaw)
    for _ in names:
        for _attempt in range(200):
            turn = math.radians(rng.uniform(-MISSION_TURN_DEG, MISSION_TURN_DEG))
            leg = rng.uniform(*MISSION_LEG_M)
            x = places[-1][0] + leg * math.cos(heading + turn)
            y = places[-1][1] + leg * math.sin(heading + turn)
            if all(math.dist((x, y), other) >= TARGET_SPACING_M for other in places):
                break
        else:
            raise RuntimeError(f"mission seed {seed}: no room for another target")
        places.append((float(x), float(y)))
        heading += turn
    targets = tuple(Target(name, *place) for name, place in zip(names, places[1:], strict=True))
    goal_places = [t.position for t in targets]
    legs = list(zip(places, [*places[1:], (0.0, 0.0)], strict=True))  # home's too
    obstacles: list[Box] = []
    for start, end in legs:  # one on the way of every leg
        along = (end[0] - start[0], end[1] - start[1])
        length = math.hypot(*along)
        unit = (along[0] / length, along[1] / length)
        for _attempt in range(100):
            fraction, offset = rng.uniform(0.35, 0.6), rng.normal(0.0, 0.08)
            box = Box(float(start[0] + fraction * along[0] - offset * unit[1]),
                      float(start[1] + fraction * along[1] + offset * unit[0]),
                      (float(rng.uniform(0.2, 0.4)), float(rng.uniform(0.3, 0.6)),
                       float(rng.uniform(0.2, 0.5))),
                      float(math.degrees(math.atan2(unit[1], unit[0])) + rng.uniform(-20, 20)))
            if all(_clear(box, place, obstacles) for place in goal_places):
                obstacles.append(box)
                break
    distractors: list[Distractor] = []
    for _ in range(int(rng.integers(0, 3))):
        start, end = legs[int(rng.integers(0, len(legs)))]
        at, side = rng.uniform(0.3, 0.9), rng.choice([-1.0, 1.0]) * rng.uniform(0.6, 1.2)
        along = (end[0] - start[0], end[1] - start[1])
        length = math.hypot(*along)
        size = float(rng.uniform(0.15, 0.3))
        candidate = Distractor(float(start[0] + at * along[0] - side * along[1] / length),
                               float(start[1] + at * along[1] + side * along[0] / length),
                               str(rng.choice(["box", "cylinder"])),
                               (size, size, float(rng.uniform(0.3, 0.6))),
                               colour=str(rng.choice(TARGET_NAMES)))
        if all(_clear(candidate, place, obstacles) for place in goal_places):
            distractors.append(candidate)
    scenario = Scenario(
        name=f"mission-{seed}", seed=seed, robot=Pose(), targets=targets,
        goals=(*names, HOME), obstacles=tuple(obstacles), distractors=tuple(distractors),
        # the scenario defaults a goal (200 decisions, 600 s): home is up to twice a leg
        # away, and its place is known only as well as the odometry knows it
        noise_scale=noise_scale, limits=Limits(),
        description=f"random mission, seed {seed}: {', '.join(names)}, then home")
    return parse_scenario(dump_scenario(scenario), f"<generated {scenario.name}>")


def _clear(thing: Box | Distractor, target: tuple[float, float], others: list[Box]) -> bool:
    if footprint_distance(thing, (0.0, 0.0)) < START_KEEP_OUT_M:
        return False
    if footprint_distance(thing, target) < TARGET_KEEP_OUT_M:
        return False
    centre = (thing.x, thing.y)
    return all(footprint_distance(other, centre) > 0.35 for other in others)
