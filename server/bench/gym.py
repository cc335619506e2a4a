"""`--part gym`: `qbo/Decisions-v0`'s and `qbo/Control-v0`'s steps per second, and the
robot seconds they move, against stepping the physics alone for as many steps (the ceiling).
"""

from __future__ import annotations

import time

from server.bench.rows import Row


def bench_gym(seeds: tuple[int, ...] = (1, 2, 3), control_ticks: int = 1200) -> list[Row]:
    """Each environment's steps/s, and its real-time factor against the physics alone of
    experiment 1's world for the same robot time."""
    import server.gym  # noqa: F401  (registers the environments)

    return (_against_physics("Decisions-v0", f"{len(seeds)} static episodes",
                             *_decisions_episodes(seeds))
            + _against_physics("Control-v0", f"{control_ticks} ticks",
                               *_control_ticks(control_ticks)))


def _decisions_episodes(seeds: tuple[int, ...]) -> tuple[int, float, float]:
    """Decisions-v0 on static seeds, a look before each drive toward the sighting (the
    paper's rhythm): (steps, wall s, robot s)."""
    import gymnasium as gym

    from server.actions.executor import OperatorName
    from server.gym.decisions import MENU

    look = MENU.index((OperatorName.LOOKING, None))
    drive = MENU.index((OperatorName.FORWARD, "sighting"))
    env = gym.make("qbo/Decisions-v0")
    steps, robot_s, wall = 0, 0.0, 0.0
    for seed in seeds:
        env.reset(seed=seed)
        executor = env.unwrapped._world.executor
        began = executor.robot_time_s()
        started = time.perf_counter()
        done = False
        while not done:
            _, _, terminated, truncated, _ = env.step(look if steps % 2 == 0 else drive)
            done = terminated or truncated
            steps += 1
        wall += time.perf_counter() - started
        robot_s += executor.robot_time_s() - began
    env.close()
    return steps, wall, robot_s


def _control_ticks(ticks: int) -> tuple[int, float, float]:
    """Control-v0 turning in place on static seed 1 (its eye every EYE_EVERY ticks):
    (steps, wall s, robot s)."""
    import gymnasium as gym
    import numpy as np

    env = gym.make("qbo/Control-v0")
    env.reset(seed=1)
    executor = env.unwrapped._world.executor
    began = executor.robot_time_s()
    turn = np.array([0.0, 0.5, 0.0, 0.0], dtype=np.float32)
    started = time.perf_counter()
    for _ in range(ticks):
        env.step(turn)
    wall = time.perf_counter() - started
    robot_s = executor.robot_time_s() - began
    env.close()
    return ticks, wall, robot_s


def _against_physics(env: str, what: str, steps: int, wall: float,
                     robot_s: float) -> list[Row]:
    """An environment's rows: steps/s, and robot time per wall second against stepping
    experiment 1's world alone for as many physics steps (measured now)."""
    from server.bench.body import stepping_rates
    from sim.scenario_file import load_scenario
    from sim.world import PHYSICS_STEP_S

    alone, _ = stepping_rates(load_scenario("experiment1"), round(robot_s / PHYSICS_STEP_S))
    rtf, ceiling = robot_s / wall, alone * PHYSICS_STEP_S
    return [Row("gym", f"{env}, {what}: steps", steps / wall, "steps/s"),
            Row("gym", f"{env}: robot time per wall second", rtf, "x real time", "",
                rtf / ceiling),
            Row("gym", "  physics alone, as many steps", ceiling, "x real time")]
