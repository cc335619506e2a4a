"""`qbo/Decisions-v0` is a Gymnasium environment by Gymnasium's own checker, its seed s
is `qbo eval`'s seed s, and it runs in an AsyncVectorEnv of two worker processes."""

from __future__ import annotations

import warnings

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


def test_gymnasium_s_checker_passes_the_environment():
    """Clean: the checker says what it doubts as warnings, each an error here."""
    env = gym.make("qbo/Decisions-v0", render_mode="rgb_array")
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


@pytest.mark.parametrize("suite, seed", [("static", 3), ("dynamic", 4)])
def test_seed_s_is_the_world_and_first_block_of_qbo_eval_s_seed_s(tmp_path, suite, seed,
                                                                   recognizer):
    env = gym.make("qbo/Decisions-v0", suite=suite)
    observation, _ = env.reset(seed=seed)
    scenario = env.unwrapped._world.executor.scenario
    env.close()
    assert scenario == random_scenario(seed, suite, 1.0)
    run = run_method("paper", random_scenario(seed, suite, 1.0), recognizer, tmp_path)
    # the transcript's lines: wall s, robot s, side, text; the first four the first block
    first = (tmp_path / "transcript.txt").read_text().splitlines()[:4]
    said = [float(line.split("\t")[3]) for line in first]
    assert run.summary is not None
    assert np.allclose(observation[:4], said, atol=1e-9), (observation, first)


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


def test_two_environments_run_in_an_async_vector_env():
    # spawned: a fork of a test process would inherit its PyBullet worlds and threads
    envs = gym.vector.AsyncVectorEnv([lambda: gym.make("server.gym:qbo/Decisions-v0")] * 2,
                                     context="spawn")
    try:
        observations, _ = envs.reset(seed=[1, 2])
        assert observations.shape == (2, 6)
        for _ in range(3):
            observations, rewards, _, _, _ = envs.step(np.array([LOOK, FORWARD_TO_SIGHTING]))
        assert observations.shape == (2, 6) and rewards.shape == (2,)
    finally:
        envs.close()
