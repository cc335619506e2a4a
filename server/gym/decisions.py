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

from collections.abc import Callable

import numpy as np
from gymnasium import spaces

from server.actions.executor import EndStatus, Executor, Operator, OperatorName, act
from server.gym.worlds import WorldEnv
from server.wire.protocol import format_look_reply, format_sensor_block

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


class DecisionSteps:
    """The menu's actions on an executor, and what they tell: the observation a decision
    program would have been sent.  Made when an episode starts (it senses once);
    `on_wire(side, text)`, when given, is told each line the wire would have carried."""

    def __init__(self, executor: Executor, on_wire: Callable[[str, str], None] | None = None):
        self.executor, self._on_wire = executor, on_wire or (lambda side, text: None)
        self.decisions = 0  # actions other than looking_Qbo, as the budget counts them
        self._look = (0.0, 0.0)  # found, direction: the last look's (none yet: not found)
        self._block = executor.sense()
        self._tell(format_sensor_block(self._block))

    def step(self, action: int) -> tuple[Operator, EndStatus | None]:
        """Perform menu entry `action`; the operator sent and how the episode ended (None
        while it goes on; a look never ends it)."""
        name, direction = MENU[int(action)]
        operator = Operator(name, self._direction(direction))
        self._on_wire("client", str(operator))
        if name == OperatorName.LOOKING:
            sighting = self.executor.looking_qbo()
            self._look = (float(sighting.found), sighting.direction_deg)
            reply = format_look_reply(sighting)
            status = None
        else:
            self._block = act(self.executor, operator)
            self.decisions += 1
            reply = format_sensor_block(self._block)
            status = self.executor.end_status()
        self._tell(reply)
        return operator, status

    def _tell(self, reply: bytes) -> None:
        for line in reply.decode("ascii").splitlines():
            self._on_wire("server", line)

    def observation(self) -> np.ndarray:
        block = self._block
        return np.clip(np.array([block.direction_deg, block.x_m, block.y_m,
                                 float(block.obstacle), *self._look]), _LOW, _HIGH)

    def _direction(self, direction: str | float | None) -> float | None:
        if direction is None:
            return None
        heading = self._block.direction_deg
        if direction == "sighting":
            return self._look[1] if self._look[0] else heading
        return heading + direction


class DecisionsEnv(WorldEnv):
    """Decisions in the worlds of `suite` (static, dynamic or graded-N) at disturbance
    `noise`."""

    def __init__(self, suite: str = "static", noise: float = 1.0,
                 render_mode: str | None = None):
        super().__init__(suite, noise, render_mode)
        self.action_space = spaces.Discrete(len(MENU))
        self.observation_space = spaces.Box(_LOW, _HIGH, dtype=np.float64)
        self._steps: DecisionSteps | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """The world `qbo eval --suite SUITE` builds for `seed` (WorldEnv._start)."""
        executor, world_seed = self._start(seed)
        self._steps = DecisionSteps(executor)
        return self._steps.observation(), {"seed": world_seed}

    def step(self, action):
        if self._steps is None:
            raise RuntimeError("step() before reset()")
        operator, status = self._steps.step(action)
        self._world.decisions = self._steps.decisions
        reward, terminated, truncated = self._scored(STEP_COST, status)
        return (self._steps.observation(), reward, terminated, truncated,
                {"operator": operator.name, "status": status})
