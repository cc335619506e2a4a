"""`--part body`, `--part solver` and `--part eye`: the PyBullet body's physics (alone: the
ceiling of every simulated run; in whole ticks) and camera, what the physics solver's
iterations cost and buy, the recogniser's cost per image.
"""

from __future__ import annotations

import time

from server.bench.rows import Row


def _robot_in(scenario, solver_iterations: int | None = None):
    """(world, robot): the scenario's world and its simulated Q.bo (sim/bodies.py's
    factory), disturbed as the scenario says; `solver_iterations` other than
    sim/world.py's."""
    from sim.bodies import IN_PROCESS, make_body

    body = make_body(IN_PROCESS, scenario)
    if solver_iterations is not None:
        body.world.bullet.setPhysicsEngineParameter(numSolverIterations=solver_iterations)
    return body.world, body.robot


def _physics_steps_per_s(scenario, seconds: float) -> float:
    world, robot = _robot_in(scenario)
    robot.set_base_velocity(0.2, 0.3)
    ticks = round(seconds / robot.control_period_s)
    started = time.perf_counter()
    for _ in range(ticks):
        robot.tick()  # physics steps plus odometry, contact and path bookkeeping
    elapsed = time.perf_counter() - started
    world.close()
    return ticks * robot.steps_per_tick / elapsed


def machine_pace(seconds: float = 20.0) -> float:
    """Physics steps/s of the robot alone on experiment 1's floor, over `seconds` of
    robot time: how fast this machine runs the simulation today, kept beside a timing
    that another day or machine is compared with (the test records:
    tests/support/session_record.py)."""
    from dataclasses import replace

    from sim.scenario_file import load_scenario

    scenario = load_scenario("experiment1")
    return _physics_steps_per_s(replace(scenario, obstacles=(), distractors=()), seconds)


def stepping_rates(scenario, steps: int) -> tuple[float, float]:
    """Physics steps/s in `scenario`'s world over `steps` steps of a drive that runs into
    experiment 1's obstacle, scrapes along it and turns (SOLVER_DRIVES', repeated): the
    physics alone (SimQbo.step_physics, the ceiling) and whole ticks (with the odometry,
    contact and path bookkeeping), both timed in the same ticks (SimQbo.wall_s), so
    that the machine's moods do not come between them."""
    world, robot = _robot_in(scenario)
    ticks = max(1, steps // robot.steps_per_tick)
    done = 0
    while done < ticks:
        for linear, angular, seconds in SOLVER_DRIVES["drive into the obstacle"]:
            robot.set_base_velocity(linear, angular)
            for _ in range(min(ticks - done, round(seconds / robot.control_period_s))):
                robot.tick()
                done += 1
    world.close()
    stepped = ticks * robot.steps_per_tick
    physics, bookkeeping = robot.wall_s["physics"], robot.wall_s["bookkeeping"]
    return stepped / physics, stepped / (physics + bookkeeping)


def bench_body() -> list[Row]:
    """Physics steps/s in experiment 1's world, alone and in whole ticks; the real-time
    factor; camera ms per image."""

    from sim.scenario_file import load_scenario
    from sim.world import PHYSICS_STEP_S

    scenario = load_scenario("experiment1")
    steps = round(60.0 / PHYSICS_STEP_S)
    alone, ticked = stepping_rates(scenario, steps)
    rtf = alone * PHYSICS_STEP_S
    rows = [Row("body", "physics alone, experiment 1 world", alone, "steps/s"),
            Row("body", "whole ticks (+ odometry, contacts, path)", ticked, "steps/s",
                ">= 1/1.05 of physics alone", ticked / alone, ticked / alone >= 1 / 1.05),
            Row("body", "real-time factor, physics alone", rtf, "x real time", ">= 30",
                None, rtf >= 30),
            Row("body", "physics, robot alone on the floor (the pace)", machine_pace(20.0),
                "steps/s", "", None)]
    world, robot = _robot_in(scenario)
    view, projection = robot.eye_matrices()
    for width, height, goal in ((160, 120, 5.0), (320, 240, None)):
        started = time.perf_counter()
        for _ in range(50):
            world.render(view, projection, width, height)
        ms = (time.perf_counter() - started) / 50 * 1000
        rows.append(Row("body", f"camera image {width}x{height}", ms, "ms/image",
                        f"<= {goal}" if goal else "", None, ms <= goal if goal else None))
    world.close()
    return rows


# (linear m/s, angular rad/s, seconds): driving and turning in the open; the second drive
# runs into experiment 1's obstacle at 3.55 s and scrapes along it
_DRIVE = ((0.2, 0, 4), (0, 0.6, 3), (0.25, -0.2, 6), (0, 0, 1), (-0.1, 0, 2))
SOLVER_DRIVES = {"free drive": (*_DRIVE, (0, -1.0, 4)), "drive into the obstacle": _DRIVE}
REFERENCE_ITERATIONS = 400  # far past convergence: the solution the others are held to


def _solver_drive(scenario, drive, iterations: int) -> tuple[list, float]:
    """The true poses of a scripted drive with PyBullet's solver at `iterations`, and
    the wall seconds per physics step."""
    world, robot = _robot_in(scenario, iterations)
    poses, started = [], time.perf_counter()
    for linear, angular, seconds in drive:
        robot.set_base_velocity(linear, angular)
        for _ in range(round(seconds / robot.control_period_s)):
            robot.tick()
            poses.append(robot.true_pose())
    elapsed = time.perf_counter() - started
    world.close()
    return poses, elapsed / (len(poses) * robot.steps_per_tick)


def bench_solver(iterations: tuple[int, ...] = (10, 20, 50, 100)) -> list[Row]:
    """PyBullet's solver iterations (sim/world.py keeps its default, 50): the cost of a
    physics step and how far the robot's path lies from the converged one
    (REFERENCE_ITERATIONS), in the open and against an obstacle.  The ratio is the
    step's cost to that at 50."""
    import math
    from dataclasses import replace

    from sim.scenario_file import load_scenario
    from sim.world import SOLVER_ITERATIONS

    scenario = load_scenario("experiment1")
    worlds = {"free drive": replace(scenario, targets=(), obstacles=(), distractors=()),
              "drive into the obstacle": scenario}
    iterations = tuple(sorted({*iterations, SOLVER_ITERATIONS}))  # the ratios' reference
    rows = []
    for name, drive in SOLVER_DRIVES.items():
        reference, _ = _solver_drive(worlds[name], drive, REFERENCE_ITERATIONS)
        costs, errors = {}, {}
        for n in iterations:
            poses, costs[n] = _solver_drive(worlds[name], drive, n)
            errors[n] = max(math.dist(a[:2], b[:2]) for a, b in zip(poses, reference,
                                                                    strict=True))
        for n in iterations:
            rows += [Row("solver", f"{name}, {n} iterations: a physics step", costs[n] * 1e6,
                         "us", "", costs[n] / costs[SOLVER_ITERATIONS]),
                     Row("solver", f"{name}, {n} iterations: farthest from "
                                   f"{REFERENCE_ITERATIONS}'s path", errors[n] * 1000, "mm")]
    return rows


def bench_eye() -> list[Row]:
    """Recogniser ms per 320x240 image, for one class and for all, next to one bare HOG
    pass over the whole gray image (what a sliding-window eye does at least once)."""
    import cv2

    from classifier.dataset import load_image, load_manifest
    from classifier.recognizer import load_or_train

    samples = load_manifest("test")[::3]
    images = [load_image(s) for s in samples]
    whole = cv2.HOGDescriptor((320, 240), (8, 8), (4, 4), (4, 4), 9)
    started = time.perf_counter()
    for image in images:
        whole.compute(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
    ceiling = (time.perf_counter() - started) / len(images) * 1000
    rows = [Row("eye", "HOG blocks of one gray 320x240 (reference)", ceiling, "ms/image")]
    for method in ("svm", "opencv-svm"):
        recognizer = load_or_train(method)
        started = time.perf_counter()
        for sample, image in zip(samples, images, strict=True):
            recognizer.detect(image, sample.cls)
        one = (time.perf_counter() - started) / len(images) * 1000
        started = time.perf_counter()
        for image in images:
            recognizer.detect_all(image)
        every = (time.perf_counter() - started) / len(images) * 1000
        rows += [Row("eye", f"recogniser {method}, one class", one, "ms/image", "<= 2",
                     one / ceiling, one <= 2),
                 Row("eye", f"recogniser {method}, all {len(recognizer.classes) - 1} classes",
                     every, "ms/image", "<= 3", every / ceiling, every <= 3)]
    return rows
