"""Random scenarios for the evaluation, from a seed.

The target is 1.5-3 m away at a bearing within +-45 deg of the robot's start heading;
one to three obstacles, the first always on the way (between robot and target), the
others anywhere around; up to two red distractors off the way; in the dynamic suite,
an obstacle placed on `target_first_seen`.  Nothing is placed on the robot's start or
the target (the loader's own layout check is applied to every scenario made here).
"""

from __future__ import annotations

import math

import numpy as np

from sim.scenario import (
    ROBOT_CLEARANCE_M,
    Box,
    Distractor,
    Event,
    Limits,
    Pose,
    Scenario,
    dump_scenario,
    footprint_distance,
    parse_scenario,
)

TARGET_KEEP_OUT_M = 0.45  # so that the reach distance (0.5 m) stays reachable
START_KEEP_OUT_M = ROBOT_CLEARANCE_M + 0.15  # room to turn in place at the start
SUITES = ("static", "dynamic")


def random_scenario(seed: int, suite: str, noise_scale: float = 1.0) -> Scenario:
    if suite not in SUITES:
        raise ValueError(f"unknown suite {suite!r}, expected one of {SUITES}")
    rng = np.random.default_rng([seed, SUITES.index(suite)])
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
        name=f"{suite}-{seed}", seed=seed, robot=Pose(), target=target,
        obstacles=tuple(obstacles), distractors=tuple(distractors), events=events,
        noise_scale=noise_scale, limits=Limits(max_decisions=150, max_sim_time_s=400.0),
        description=f"random {suite} world, seed {seed}")
    # the loader's checks, so that a generated world is one a file could hold
    return parse_scenario(dump_scenario(scenario), f"<generated {scenario.name}>")


def _clear(thing: Box | Distractor, target: tuple[float, float], others: list[Box]) -> bool:
    if footprint_distance(thing, (0.0, 0.0)) < START_KEEP_OUT_M:
        return False
    if footprint_distance(thing, target) < TARGET_KEEP_OUT_M:
        return False
    centre = (thing.x, thing.y)
    return all(footprint_distance(other, centre) > 0.35 for other in others)
