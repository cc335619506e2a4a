"""Gymnasium environments on the action server's worlds, registered as data.

`import server.gym` registers them (Gymnasium 1.x dropped its plugin entry point; the
documented way, as ale_py's, is an import or `gymnasium.make("server.gym:qbo/Control-v0")`):

- `qbo/Decisions-v0` (decisions.py): the paper's level, one atomic action a step;
- `qbo/Control-v0` (control.py): the control tick, base velocity and head targets in.

Both build, for `reset(seed=s)`, the world `qbo eval` builds for seed s of their suite
(sim/generator.py's random_scenario), and drive it through the actions' executor
(server/actions/), as every decider does.
"""

from __future__ import annotations

from gymnasium.envs.registration import register

from sim.qbo import CONTROL_PERIOD_S
from sim.scenario import Limits

# TimeLimit's bounds on steps: a decision budget's worth of actions, each with one look;
# a goal's robot-time budget in control ticks
STEPS_A_DECISION = 2  # an action and its look
DECISION_STEPS = STEPS_A_DECISION * Limits().max_decisions
CONTROL_TICKS = round(Limits().max_robot_time_s / CONTROL_PERIOD_S)

register(id="qbo/Decisions-v0", entry_point="server.gym.decisions:DecisionsEnv",
         max_episode_steps=DECISION_STEPS)
register(id="qbo/Control-v0", entry_point="server.gym.control:ControlEnv",
         max_episode_steps=CONTROL_TICKS)
