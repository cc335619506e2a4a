"""`qbo/Decisions-v0` and `qbo/Control-v0` are Gymnasium environments by Gymnasium's own
checker, their seed s is `qbo eval`'s seed s, and they run in an AsyncVectorEnv of two
worker processes; Control-v0's eye answers in the odometry's frame and places the dynamic
suite's obstacle when it first sees the target."""

from __future__ import annotations

import math
import warnings
from dataclasses import replace

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import server.gym  # registers the environments
from server.actions.executor import OperatorName
from server.evaluation.methods import run_method
from server.gym.decisions import MENU
from sim.generator import random_scenario

FORWARD_TO_SIGHTING = MENU.index((OperatorName.FORWARD, "sighting"))
SEARCH_TO_SIGHTING = MENU.index((OperatorName.SEARCH, "sighting"))
LOOK = MENU.index((OperatorName.LOOKING, None))


ENVS = ["qbo/Decisions-v0", "qbo/Control-v0"]
TURN_LEFT = np.array([0.0, 0.5, 0.0, 0.0], dtype=np.float32)  # Control-v0: in place, looking


@pytest.mark.parametrize("name", ENVS)
def test_gymnasium_s_checker_passes_the_environment(name):
    """Clean: the checker says what it doubts as warnings, each an error here."""
    env = gym.make(name, render_mode="rgb_array")
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            check_env(env.unwrapped, skip_render_check=False)
    finally:
        env.close()


def test_the_module_form_of_its_id_makes_it_without_an_import():
    env = gym.make("server.gym:qbo/Decisions-v0")
    assert env.spec.max_episode_steps == server.gym.DECISION_STEPS
    env.close()


@pytest.mark.parametrize("suite, seed", [("static", 3), ("dynamic", 4), ("graded-4", 2)])
def test_seed_s_is_the_world_and_first_block_of_qbo_eval_s_seed_s(tmp_path, suite, seed,
                                                                   recognizer):
    control = gym.make("qbo/Control-v0", suite=suite)
    control.reset(seed=seed)
    assert control.unwrapped._world.executor.scenario == random_scenario(seed, suite, 1.0)
    control.close()
    env = gym.make("qbo/Decisions-v0", suite=suite)
    observation, _ = env.reset(seed=seed)
    scenario = env.unwrapped._world.executor.scenario
    env.close()
    assert scenario == random_scenario(seed, suite, 1.0)
    # qbo eval's run of that seed, stopped after its first decision: the first block is
    # sensed before any (a whole run of graded-4 seed 2 took 64 s, the suite's slowest)
    world = random_scenario(seed, suite, 1.0)
    run = run_method("paper", replace(world, limits=replace(world.limits, max_decisions=1)),
                     recognizer, tmp_path)
    # the transcript's lines: wall s, robot s, side, text; the first four the first block
    first = (tmp_path / "transcript.txt").read_text().splitlines()[:4]
    said = [float(line.split("\t")[3]) for line in first]
    assert run.summary is not None and run.summary.decisions == 1, run.summary
    assert np.allclose(observation[:4], said, atol=1e-9), (observation, first)


@pytest.mark.slow  # a whole run (pyproject.toml's markers)
def test_the_paper_s_rhythm_from_the_menu_reaches_the_target():
    """A look, then forward toward the sighting, or search toward it when the block says
    an obstacle is there: decide.pl's decide_action/6, as menu entries."""
    env = gym.make("qbo/Decisions-v0")
    observation, _ = env.reset(seed=1)
    steps, total, terminated, truncated = 0, 0.0, False, False
    while not (terminated or truncated):
        action = LOOK if steps % 2 == 0 \
            else SEARCH_TO_SIGHTING if observation[3] else FORWARD_TO_SIGHTING
        observation, reward, terminated, truncated, info = env.step(action)
        total += reward
        steps += 1
    env.close()
    assert terminated and info["status"] == "reached", (steps, info)
    assert total > 0.5, total


@pytest.mark.parametrize("name, actions, size", [
    ("qbo/Decisions-v0", np.array([LOOK, FORWARD_TO_SIGHTING]), 6),
    ("qbo/Control-v0", np.stack([TURN_LEFT, TURN_LEFT]), 9)])
def test_two_environments_run_in_an_async_vector_env(name, actions, size):
    # spawned: a fork of a test process would inherit its PyBullet worlds and threads
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make(f"server.gym:{name}")] * 2,
                                     context="spawn")
    try:
        observations, _ = envs.reset(seed=[1, 2])
        assert observations.shape == (2, size)
        for _ in range(3):
            observations, rewards, _, _, _ = envs.step(actions)
        assert observations.shape == (2, size) and rewards.shape == (2,)
    finally:
        envs.close()


def _turn_until_seen(env, ticks: int = 200):
    for _ in range(ticks):
        observation, *_ = env.step(TURN_LEFT)
        if observation[7]:
            return observation
    raise AssertionError(f"the eye saw no target in {ticks} ticks of a turn in place")


def test_control_s_eye_answers_the_target_s_bearing_in_the_odometry_frame():
    env = gym.make("qbo/Control-v0")
    env.reset(seed=1)
    scenario = env.unwrapped._world.executor.scenario
    seen = _turn_until_seen(env)
    env.close()
    target = scenario.targets[0]
    bearing = math.degrees(math.atan2(target.y - scenario.robot.y, target.x - scenario.robot.x))
    assert scenario.robot.yaw_deg == 0.0  # so the odometry frame is the world's, turned 0
    assert abs(seen[8] - bearing) < 5.0, (seen, bearing)


def test_control_s_first_sighting_places_the_dynamic_suite_s_obstacle():
    env = gym.make("qbo/Control-v0", suite="dynamic")
    env.reset(seed=4)
    world = env.unwrapped._world.executor.world
    assert not [box for _, box, placed in world.obstacles if placed]
    _turn_until_seen(env)
    placed = [box for _, box, placed in world.obstacles if placed]
    env.close()
    assert len(placed) == 1, placed
