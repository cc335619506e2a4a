"""`qbo/Decisions-v0`: the paper's level, one atomic action a step.

A step is one operator of docs/reference/protocol.md from a fixed menu (MENU: looking_Qbo,
none, and forward_Qbo / search_Qbo toward the last sighting or at fixed turns from the
heading).  The observation is what the action server sends a decision program: the
sensor block (direction, X, Y in the odometry frame, the obstacle flag) and the last
look's two lines (found, the target's direction), as numbers.  Reward (worlds.py's
WorldEnv._scored): REACHED_REWARD on reaching the target, COLLISION_COST for each thing
the body begins to touch, STEP_COST a step.  Terminated once the executor ends the goal
reached; truncated when its decision or robot-time budget is out (and by TimeLimit,
server/gym/__init__.py).
"""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from server.actions.executor import Operator, OperatorName, SensorBlock, act
from server.gym.worlds import WorldEnv

# (operator, direction): "sighting" is the last look's direction (the heading if it saw
# nothing), a number the heading plus that many degrees
TURNS_DEG = (-90.0, -45.0, -20.0, 0.0, 20.0, 45.0, 90.0)
MENU: tuple[tuple[str, str | float | None], ...] = (
    (OperatorName.LOOKING, None), (OperatorName.NONE, None),
    (OperatorName.FORWARD, "sighting"), (OperatorName.SEARCH, "sighting"),
    *((OperatorName.FORWARD, turn) for turn in TURNS_DEG),
    *((OperatorName.SEARCH, turn) for turn in TURNS_DEG))
STEP_COST = 0.01
# direction, X, Y, obstacle, found, target direction; the floor is 300 m across
_LOW = np.array([-180.0, -150.0, -150.0, 0.0, 0.0, -180.0], dtype=np.float64)
_HIGH = np.array([180.0, 150.0, 150.0, 1.0, 1.0, 180.0], dtype=np.float64)


class DecisionsEnv(WorldEnv):
    """Decisions in the worlds of `suite` (static or dynamic) at disturbance `noise`."""

    def __init__(self, suite: str = "static", noise: float = 1.0,
                 render_mode: str | None = None):
        super().__init__(suite, noise, render_mode)
        self.action_space = spaces.Discrete(len(MENU))
        self.observation_space = spaces.Box(_LOW, _HIGH, dtype=np.float64)
        self._block: SensorBlock | None = None
        self._look = (0.0, 0.0)  # found, direction: the last look's (none yet: not found)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """The world `qbo eval --suite SUITE` builds for `seed` (WorldEnv._start)."""
        executor, world_seed = self._start(seed)
        self._block = executor.sense()
        self._look = (0.0, 0.0)
        return self._observation(), {"seed": world_seed}

    def step(self, action):
        if self._block is None:
            raise RuntimeError("step() before reset()")
        operator, direction = MENU[int(action)]
        executor = self._world.executor
        if operator == OperatorName.LOOKING:
            sighting = executor.looking_qbo()
            self._look = (float(sighting.found), sighting.direction_deg)
        else:
            self._block = act(executor, Operator(operator, self._direction(direction)))
            self._world.decisions += 1
        status = None if operator == OperatorName.LOOKING else executor.end_status()
        reward, terminated, truncated = self._scored(STEP_COST, status)
        return (self._observation(), reward, terminated, truncated,
                {"operator": operator, "status": status})

    def _direction(self, direction: str | float | None) -> float | None:
        if direction is None:
            return None
        heading = self._block.direction_deg
        if direction == "sighting":
            return self._look[1] if self._look[0] else heading
        return heading + direction

    def _observation(self) -> np.ndarray:
        block = self._block
        return np.clip(np.array([block.direction_deg, block.x_m, block.y_m,
                                 float(block.obstacle), *self._look]), _LOW, _HIGH)
