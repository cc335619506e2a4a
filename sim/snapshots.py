"""Third-person pictures of a run's moments, rendered in another process from its poses.

figure.png shows the world at a run's events.  Rendering each (480x360, PyBullet's tiny
renderer: 50-60 ms) in the run's own thread cost experiment 1's episode a sixth of its
wall time; so the run takes the world's pose (World.snapshot: the robot's base and joints,
the obstacles placed) and the drawing process (server/actions/picture_queue.py) renders it
in a copy of the world built from the same scenario while the run goes on: the same
picture, pixel for pixel (tests/sim/test_snapshots.py).
"""

from __future__ import annotations

import numpy as np

from sim.host.quiet import silenced
from sim.qbo import URDF
from sim.scenario import Scenario
from sim.world import World, WorldPose, p


class SnapshotWorld:
    """A copy of `scenario`'s world and its robot, posed and pictured on request."""

    def __init__(self, scenario: Scenario):
        self.world = World(scenario)
        with silenced():  # URDF warnings are printed from C to fd 1
            self._robot = self.world.bullet.loadURDF(str(URDF),
                                                     flags=p.URDF_USE_INERTIA_FROM_FILE)
        self.world.robot_body = self._robot

    def picture(self, pose: WorldPose) -> np.ndarray:
        """The world as it stood at `pose`, as World.picture renders it there."""
        b = self.world.bullet
        placed_here = sum(placed for _, _, placed in self.world.obstacles)
        for box in pose.placed[placed_here:]:  # those placed since the last picture
            self.world.add_obstacle(box, placed=True)
        b.resetBasePositionAndOrientation(self._robot, pose.base_position,
                                          pose.base_orientation)
        for joint, position in enumerate(pose.joints):
            b.resetJointState(self._robot, joint, position)
        return self.world.picture()

    def close(self) -> None:
        self.world.close()
