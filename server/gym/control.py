"""`qbo/Control-v0`: the control tick, below the atomic actions.

A step is one control tick (0.05 s robot time): the action, four numbers in [-1, 1], is the
base's linear and angular velocity (scaled to LINEAR_MPS and ANGULAR_RADPS) and the head's
pan and tilt targets (scaled to the head's limits).  The observation: the two sonars (m),
the head's measured pan and tilt (degrees), the odometry (x, y in metres, heading in
degrees), and the eye's last answer (found, the target's absolute direction in degrees),
the recogniser shown the camera's image every EYE_EVERY ticks.  What the eye sees is told
to the executor as a look's sighting is, so that the dynamic suite's obstacle is placed
when the target is first seen.  Rewards and ends as in Decisions-v0 (decisions.py), the
step cost a tick's; truncated at the goal's robot-time budget (and by TimeLimit).
"""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from gymnasium import spaces

from server.actions.executor import Sighting
from server.gym.worlds import WorldEnv
from sim.geometry import normalize_degrees
from sim.robot import HEAD_PAN_LIMIT_DEG, HEAD_TILT_MAX_DEG, HEAD_TILT_MIN_DEG, SONAR_MAX_M

LINEAR_MPS = 0.3  # the base's speed at action +-1 (qbo_webi's teleoperation: 0.2-0.3 m/s)
ANGULAR_RADPS = 1.0  # its turn rate at +-1
EYE_EVERY = 4  # ticks between two images shown to the recogniser: 5 a robot second
TICK_COST = 0.0005  # a tick's share of a decision's cost (a forward_Qbo is some 20 ticks)
_LOW = np.array([0.0, 0.0, -HEAD_PAN_LIMIT_DEG, HEAD_TILT_MIN_DEG, -150.0, -150.0,
                 -180.0, 0.0, -180.0])
_HIGH = np.array([SONAR_MAX_M, SONAR_MAX_M, HEAD_PAN_LIMIT_DEG, HEAD_TILT_MAX_DEG,
                  150.0, 150.0, 180.0, 1.0, 180.0])


class ControlEnv(WorldEnv):
    """Control ticks in the worlds of `suite` (static or dynamic) at disturbance `noise`."""

    metadata: ClassVar[dict] = {**WorldEnv.metadata, "render_fps": 20}

    def __init__(self, suite: str = "static", noise: float = 1.0,
                 render_mode: str | None = None):
        super().__init__(suite, noise, render_mode)
        self.action_space = spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
        self.observation_space = spaces.Box(_LOW, _HIGH, dtype=np.float64)
        self._ticks = 0
        self._eye = (0.0, 0.0)  # found, direction: the eye's last answer

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        """The world `qbo eval --suite SUITE` builds for `seed` (WorldEnv._start)."""
        _, world_seed = self._start(seed)
        self._ticks, self._eye = 0, (0.0, 0.0)
        return self._observation(), {"seed": world_seed}

    def step(self, action):
        executor = self._world.executor
        if executor is None:
            raise RuntimeError("step() before reset()")
        linear, angular, pan, tilt = (float(v) for v in np.clip(action, -1.0, 1.0))
        body = executor.body
        body.set_base_velocity(linear * LINEAR_MPS, angular * ANGULAR_RADPS)
        low, high = HEAD_TILT_MIN_DEG, HEAD_TILT_MAX_DEG
        body.set_head(pan * HEAD_PAN_LIMIT_DEG, low + (tilt + 1.0) / 2.0 * (high - low))
        body.tick()
        self._ticks += 1
        if self._ticks % EYE_EVERY == 0:
            self._look()
        status = executor.end_status()
        observation = self._observation()  # before the end releases the world
        reward, terminated, truncated = self._scored(TICK_COST, status)
        return observation, reward, terminated, truncated, {"status": status}

    def _look(self) -> None:
        executor = self._world.executor
        body = executor.body
        detection = executor.recognise(body.camera_image())
        direction = 0.0
        if detection.present:
            direction = normalize_degrees(body.odometry().heading_deg
                                          + body.head_position()[0] + detection.bearing_deg)
        executor.sighted(Sighting(detection.present, direction, detection.range_m))
        self._eye = (float(detection.present), direction)

    def _observation(self) -> np.ndarray:
        body = self._world.executor.body
        odometry = body.odometry()
        return np.clip(np.array([*body.sonar_ranges(), *body.head_position(), odometry.x_m,
                                 odometry.y_m, odometry.heading_deg, *self._eye]),
                       _LOW, _HIGH)
