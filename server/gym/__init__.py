"""Gymnasium environments on the action server's worlds, registered as data.

`import server.gym` registers them (Gymnasium 1.x dropped its plugin entry point; the
documented way, as ale_py's, is an import or `gymnasium.make("server.gym:qbo/Decisions-v0")`):

- `qbo/Decisions-v0` (decisions.py): the paper's level, one atomic action a step.

It builds, for `reset(seed=s)`, the world `qbo eval` builds for seed s of its suite
(sim/generator.py's random_scenario), and drives it through the actions' executor
(server/actions/), as every decider does.
"""

from __future__ import annotations

from gymnasium.envs.registration import register

from sim.scenario import Limits

# TimeLimit's bound on steps: a decision budget's worth of actions, each with one look
DECISION_STEPS = 2 * Limits().max_decisions

register(id="qbo/Decisions-v0", entry_point="server.gym.decisions:DecisionsEnv",
         max_episode_steps=DECISION_STEPS)
