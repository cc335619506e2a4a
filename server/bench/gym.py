"""`--part gym`: `qbo/Decisions-v0`'s and `qbo/Control-v0`'s steps per second, and the
robot seconds they move, against stepping the physics alone for as many steps (the ceiling).
"""

from __future__ import annotations

import time

from server.bench.rows import Row


def bench_gym(seeds: tuple[int, ...] = (1, 2, 3)) -> list[Row]:
    """Episodes of Decisions-v0 on static seeds, a look before each drive toward the
    sighting (the paper's rhythm): env steps/s, and its real-time factor against the
    physics alone of experiment 1's world for the same robot time."""
    import gymnasium as gym

    import server.gym  # noqa: F401  (registers the environments)
    from server.actions.executor import OperatorName
    from server.bench.body import stepping_rates
    from server.gym.decisions import MENU
    from sim.scenario_file import load_scenario
    from sim.world import PHYSICS_STEP_S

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
    alone, _ = stepping_rates(load_scenario("experiment1"), round(robot_s / PHYSICS_STEP_S))
    rtf, ceiling = robot_s / wall, alone * PHYSICS_STEP_S
    rows = [Row("gym", f"Decisions-v0, {len(seeds)} static episodes: steps", steps / wall,
                "steps/s"),
            Row("gym", "Decisions-v0: robot time per wall second", rtf, "x real time", "",
                rtf / ceiling),
            Row("gym", "  physics alone, as many steps", ceiling, "x real time")]
    return rows + _control_rows(ticks=1200)


def _control_rows(ticks: int) -> list[Row]:
    """Control-v0 turning in place on static seed 1 (its eye every EYE_EVERY ticks)."""
    import gymnasium as gym
    import numpy as np

    from server.bench.body import stepping_rates
    from sim.scenario_file import load_scenario
    from sim.world import PHYSICS_STEP_S

    env = gym.make("qbo/Control-v0")
    env.reset(seed=1)
    turn = np.array([0.0, 0.5, 0.0, 0.0], dtype=np.float32)
    started = time.perf_counter()
    for _ in range(ticks):
        env.step(turn)
    wall = time.perf_counter() - started
    robot_s = env.unwrapped._world.executor.robot_time_s()
    env.close()
    alone, _ = stepping_rates(load_scenario("experiment1"), round(robot_s / PHYSICS_STEP_S))
    rtf, ceiling = robot_s / wall, alone * PHYSICS_STEP_S
    return [Row("gym", f"Control-v0, {ticks} ticks: steps", ticks / wall, "steps/s"),
            Row("gym", "Control-v0: robot time per wall second", rtf, "x real time", "",
                rtf / ceiling),
            Row("gym", "  physics alone, as many steps", ceiling, "x real time")]
