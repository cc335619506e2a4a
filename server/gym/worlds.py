"""What both environments share: the world of a seed, the executor on it, its end; the
render mode and its picture."""

from __future__ import annotations

from typing import ClassVar

import gymnasium as gym
import numpy as np

from server.actions.executor import EndStatus, EpisodeResult
from server.actions.goal_executor import GoalExecutor
from sim.generator import SUITES, random_scenario

REACHED_REWARD = 1.0  # both environments' rewards: reaching the target,
COLLISION_COST = 0.5  # and each thing the body begins to touch


class EpisodeWorld:
    """One environment's episodes: for each reset, a new world of the suite's seed and an
    executor on it (no record written), finished when the next reset or close comes."""

    def __init__(self, suite: str, noise: float):
        if suite not in SUITES or suite == "mission":
            raise ValueError(f"suite must be one of {[s for s in SUITES if s != 'mission']}, "
                             f"not {suite!r}")
        from classifier.recognizer import load_or_train

        self.suite, self.noise = suite, noise
        self.recognizer = load_or_train("svm")
        self.executor: GoalExecutor | None = None
        self.decisions = 0

    def start(self, seed: int) -> GoalExecutor:
        """The world `qbo eval` builds for `seed` of the suite, the robot settled on it."""
        self.end(EndStatus.INTERRUPTED)
        self.executor = GoalExecutor.start(random_scenario(seed, self.suite, self.noise),
                                           self.recognizer, None)
        self.decisions = 0
        return self.executor

    def end(self, status: EndStatus) -> None:
        """Finish the executor of the present episode, if one runs (once)."""
        if self.executor is not None and not self.executor.mission_over:
            self.executor.finish(EpisodeResult(status, self.decisions))

    def collisions(self) -> int:
        """Things the body has begun to touch since the episode began (ground truth)."""
        return len(self.executor.robot.truth.collisions)

    def eye_view(self) -> np.ndarray:
        """The left eye's view now, RGB, without the camera's noise (drawing none: a
        render must not change the run)."""
        from sim.robot import CAMERA_HEIGHT, CAMERA_WIDTH

        robot = self.executor.robot
        view, projection = robot.eye_matrices()
        return self.executor.world.render(view, projection, CAMERA_WIDTH, CAMERA_HEIGHT)[0]


class WorldEnv(gym.Env):
    """A Gymnasium environment on the worlds of `suite` (static or dynamic) at disturbance
    `noise`: its render mode, its episodes' world (EpisodeWorld), rendered and ended."""

    metadata: ClassVar[dict] = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(self, suite: str = "static", noise: float = 1.0,
                 render_mode: str | None = None):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        self.render_mode = render_mode
        self._world = EpisodeWorld(suite, noise)

    def _start(self, seed: int | None) -> tuple[GoalExecutor, int]:
        """reset()'s world: `qbo eval --suite SUITE`'s for `seed` (without one, a seed drawn
        from the environment's generator, itself seeded by the first seed given)."""
        super().reset(seed=seed)
        world_seed = seed if seed is not None else int(self.np_random.integers(1, 2**31))
        self._collisions = 0
        return self._world.start(world_seed), world_seed

    def _scored(self, step_cost: float, status: EndStatus | None) -> tuple[float, bool, bool]:
        """A step's (reward, terminated, truncated): its cost, COLLISION_COST for each
        thing newly touched, REACHED_REWARD on reaching; the episode finished when
        `status` (the executor's end_status, or None) ends it."""
        collisions = self._world.collisions()
        reward = -step_cost - COLLISION_COST * (collisions - self._collisions)
        self._collisions = collisions
        if status is not None:
            self._world.end(status)
            reward += REACHED_REWARD if status == EndStatus.REACHED else 0.0
        return (reward, status == EndStatus.REACHED,
                status is not None and status != EndStatus.REACHED)

    def render(self):
        """The eye's view (`rgb_array`) while an episode runs; None otherwise."""
        executor = self._world.executor
        if self.render_mode == "rgb_array" and executor is not None \
                and not executor.mission_over:
            return self._world.eye_view()
        return None

    def close(self) -> None:
        self._world.end(EndStatus.INTERRUPTED)
