"""The world of a scenario in PyBullet: floor, targets, obstacles, distractors.

A target is a striped post (bands of its colour and white on a thin grey pole) at
about camera height: recognisable by shape and texture, not by colour alone, since
distractors share its colours (sim/looks.py).  Obstacles are grey-brown boxes.
Ground truth lives here and is for scoring, events and pictures only.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from sim.host.quiet import import_pybullet, silenced
from sim.looks import (
    FLOOR,
    OBSTACLE_COLOURS,
    PLACED_COLOUR,
    POLE_GREY,
    TARGET_COLOURS,
    WHITE,
)
from sim.scenario import Box, Distractor, Scenario, Target

p = import_pybullet()
from pybullet_utils.bullet_client import BulletClient  # noqa: E402  (after the quiet import)


class _Client(BulletClient):
    """pybullet_utils' BulletClient, each function looked up once.

    BulletClient.__getattr__ wraps the pybullet function in a new functools.partial on
    every call (after an inspect.isbuiltin): 141,000 calls in one mission1 run, 3 % of
    the server's CPU (cProfile).  Kept on the instance, the next lookup finds the
    partial there and never reaches __getattr__; the calls themselves are the same."""

    def __getattr__(self, name):
        attribute = super().__getattr__(name)
        if name != "disconnect":  # BulletClient marks itself disconnected on each lookup
            setattr(self, name, attribute)
        return attribute


PHYSICS_STEP_S = 1.0 / 240.0  # PyBullet's default step; stable for wheel contacts
# PyBullet's default solver iterations, kept: `qbo bench --part solver` (2-core Xeon,
# 2026-12-18, docs/bench/solver.json) put a 20 s drive in the open within 0.17 mm of 400
# iterations' path (7.7 mm at 10) and one that runs into an obstacle within 28 mm (201 mm
# at 10); a step at 10 costs 0.6-0.8 of one at 50: too little saved for what it changes
SOLVER_ITERATIONS = 50
# Half the floor's side: farther than a robot wandering at 0.2 m/s goes in a goal's
# default budget of 600 s robot time (a mission's lost goal must not drive off it).
FLOOR_HALF_M = 150.0

# Collision filter bits.  A robot's wheel contact spheres may touch the floor only
# (sim/qbo.py).  PyBullet lets a pair collide when *either* body's group meets the
# other's mask (measured: a static box with the default filter, group 2 and mask
# "all but 2", touched a wheel sphere whose mask left the box's group out), so every
# solid body of the world leaves the wheel bit out of its own mask.
FLOOR_GROUP, SOLID_GROUP, WHEEL_GROUP = 1, 2, 4
SOLID_MASK = ~WHEEL_GROUP  # everything but the wheel spheres

# The target: eight 5 cm bands, r 0.10 m, from 0.25 m to 0.65 m above the floor, on a
# pole of r 3 cm.  The Q.bo's left eye is at 0.415 m, the middle of the striped part;
# its sonars, at 0.15 m, see the pole only (the bands are above their plane): thick
# enough to be seen, thin enough that the paper's 0.3 m obstacle stop comes only
# within the 0.5 m reach (0.3 m + the sonars 0.156 m ahead of the axle + 0.03 m
# = 0.486 m), so that a target is reached before it is taken for an obstacle, and a
# mission's earlier targets are obstacles the sonars see.
TARGET_RADIUS_M = 0.10
TARGET_BAND_M = 0.05
TARGET_BANDS = 8
TARGET_POLE_TOP_M = 0.25
TARGET_POLE_RADIUS_M = 0.03
TARGET_TOP_M = TARGET_POLE_TOP_M + TARGET_BANDS * TARGET_BAND_M


@dataclass(frozen=True)
class Light:
    """Renderer lighting: direction (world frame) and the ambient/diffuse mix."""

    direction: tuple[float, float, float] = (0.4, 0.3, 1.0)
    ambient: float = 0.8
    diffuse: float = 0.5
    specular: float = 0.05


@dataclass(frozen=True)
class WorldPose:
    """The moving part of a world at one moment: its robot's base (PyBullet's centre of
    mass pose) and joint positions (rad), and the obstacles events placed so far."""

    base_position: tuple[float, float, float]
    base_orientation: tuple[float, float, float, float]
    joints: tuple[float, ...]
    placed: tuple[Box, ...]


class World:
    """A PyBullet world built from a scenario (headless unless `gui`)."""

    def __init__(self, scenario: Scenario, *, gui: bool = False):
        with silenced():
            self.bullet = _Client(connection_mode=p.GUI if gui else p.DIRECT)
        b = self.bullet
        b.setGravity(0, 0, -9.81)
        b.setTimeStep(PHYSICS_STEP_S)
        b.setPhysicsEngineParameter(numSolverIterations=SOLVER_ITERATIONS)
        self.scenario = scenario
        self.light = Light()
        floor_half = [FLOOR_HALF_M, FLOOR_HALF_M, 0.05]
        floor_shape = b.createCollisionShape(p.GEOM_BOX, halfExtents=floor_half)
        floor_look = b.createVisualShape(p.GEOM_BOX, halfExtents=floor_half, rgbaColor=FLOOR)
        self.floor = b.createMultiBody(0, floor_shape, floor_look, basePosition=[0, 0, -0.05])
        b.changeDynamics(self.floor, -1, lateralFriction=1.0)
        b.setCollisionFilterGroupMask(self.floor, -1, FLOOR_GROUP, -1)
        self.solid_ids: set[int] = set()  # solid_bodies() as a set, kept as bodies come
        self.robot_body: int | None = None  # the robot's (sim/qbo.py sets it)
        # name -> body, in the scenario's order
        self.targets = {t.name: self._add_target(t) for t in scenario.targets}
        self.obstacles: list[tuple[int, Box, bool]] = []  # (body, box, placed by an event)
        for i, box in enumerate(scenario.obstacles):
            self.add_obstacle(box, OBSTACLE_COLOURS[i % len(OBSTACLE_COLOURS)])
        self.distractors = [self._add_distractor(d) for d in scenario.distractors]

    # -------------------------------------------------------------- building

    def _add_target(self, target: Target) -> int:
        b = self.bullet
        x, y, colour = target.x, target.y, TARGET_COLOURS[target.name]
        pole_height = TARGET_POLE_TOP_M
        pole_shape = b.createCollisionShape(p.GEOM_CYLINDER, radius=TARGET_POLE_RADIUS_M,
                                            height=pole_height)
        pole_look = b.createVisualShape(p.GEOM_CYLINDER, radius=TARGET_POLE_RADIUS_M,
                                        length=pole_height, rgbaColor=POLE_GREY)
        band_shape = b.createCollisionShape(p.GEOM_CYLINDER, radius=TARGET_RADIUS_M,
                                            height=TARGET_BAND_M)
        bands = [b.createVisualShape(p.GEOM_CYLINDER, radius=TARGET_RADIUS_M,
                                     length=TARGET_BAND_M,
                                     rgbaColor=colour if i % 2 == 0 else WHITE)
                 for i in range(TARGET_BANDS)]
        n = TARGET_BANDS
        target = b.createMultiBody(
            0, pole_shape, pole_look, basePosition=[x, y, pole_height / 2],
            linkMasses=[0] * n, linkCollisionShapeIndices=[band_shape] * n,
            linkVisualShapeIndices=bands,
            linkPositions=[[0, 0, pole_height / 2 + TARGET_BAND_M * (i + 0.5)] for i in range(n)],
            linkOrientations=[[0, 0, 0, 1]] * n, linkInertialFramePositions=[[0, 0, 0]] * n,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * n, linkParentIndices=[0] * n,
            linkJointTypes=[p.JOINT_FIXED] * n, linkJointAxis=[[0, 0, 1]] * n)
        return self._solid(target, links=n)

    def add_obstacle(self, box: Box, colour=OBSTACLE_COLOURS[0], *, placed: bool = False) -> int:
        b = self.bullet
        half = [s / 2 for s in box.size]
        body = b.createMultiBody(
            0, b.createCollisionShape(p.GEOM_BOX, halfExtents=half),
            b.createVisualShape(p.GEOM_BOX, halfExtents=half,
                                rgbaColor=PLACED_COLOUR if placed else colour),
            basePosition=[box.x, box.y, half[2]],
            baseOrientation=b.getQuaternionFromEuler([0, 0, math.radians(box.yaw_deg)]))
        self._solid(body)
        self.obstacles.append((body, box, placed))
        return body

    def _add_distractor(self, d: Distractor) -> int:
        b = self.bullet
        sx, sy, sz = d.size
        colour = TARGET_COLOURS[d.colour]
        if d.shape == "cylinder":
            radius = max(sx, sy) / 2
            shape = b.createCollisionShape(p.GEOM_CYLINDER, radius=radius, height=sz)
            look = b.createVisualShape(p.GEOM_CYLINDER, radius=radius, length=sz, rgbaColor=colour)
        else:
            half = [sx / 2, sy / 2, sz / 2]
            shape = b.createCollisionShape(p.GEOM_BOX, halfExtents=half)
            look = b.createVisualShape(p.GEOM_BOX, halfExtents=half, rgbaColor=colour)
        return self._solid(b.createMultiBody(
            0, shape, look, basePosition=[d.x, d.y, sz / 2],
            baseOrientation=b.getQuaternionFromEuler([0, 0, math.radians(d.yaw_deg)])))

    def _solid(self, body: int, links: int = 0) -> int:
        """Give a solid body (and its links) the filter that keeps wheel spheres off it."""
        for link in range(-1, links):
            self.bullet.setCollisionFilterGroupMask(body, link, SOLID_GROUP, SOLID_MASK)
        self.solid_ids.add(body)
        return body

    # -------------------------------------------------------------- truth

    def solid_bodies(self) -> list[int]:
        """Everything a robot can bump into (not the floor)."""
        return [*self.targets.values(), *(body for body, _, _ in self.obstacles),
                *self.distractors]

    def body_name(self, body: int) -> str:
        """What a solid body is, as the record names it: `target` (the one of a world with
        one; else `target NAME`), `obstacle N` (N from 1, in the scenario's order),
        `placed obstacle` (an event's), `distractor N`."""
        for name, target in self.targets.items():
            if body == target:
                return "target" if len(self.targets) == 1 else f"target {name}"
        static = [b for b, _, placed in self.obstacles if not placed]
        if body in static:
            return f"obstacle {static.index(body) + 1}"
        if any(b == body for b, _, _ in self.obstacles):
            return "placed obstacle"
        if body in self.distractors:
            return f"distractor {self.distractors.index(body) + 1}"
        raise ValueError(f"body {body} is not a solid body of this world")

    def render(self, view: list[float], projection: list[float], width: int, height: int,
               *, segmentation: bool = False) -> tuple[np.ndarray, np.ndarray | None]:
        """RGB uint8 and, if asked, each pixel's `body + ((link + 1) << 24)` (-1: none)."""
        flags = p.ER_SEGMENTATION_MASK_OBJECT_AND_LINKINDEX if segmentation \
            else p.ER_NO_SEGMENTATION_MASK
        light = self.light
        _, _, rgba, _, seg = self.bullet.getCameraImage(
            width, height, view, projection, renderer=p.ER_TINY_RENDERER, flags=flags,
            lightDirection=list(light.direction), lightAmbientCoeff=light.ambient,
            lightDiffuseCoeff=light.diffuse, lightSpecularCoeff=light.specular, shadow=0)
        rgb = np.asarray(rgba, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
        mask = np.asarray(seg, dtype=np.int32).reshape(height, width) if segmentation else None
        return np.ascontiguousarray(rgb), mask

    def snapshot(self) -> WorldPose | None:
        """What a third-person picture of the world now needs, to be rendered elsewhere
        (sim/snapshots.py): the robot's pose and the obstacles placed so far; None
        without a robot in it."""
        if self.robot_body is None:
            return None
        b = self.bullet
        position, orientation = b.getBasePositionAndOrientation(self.robot_body)
        joints = tuple(state[0] for state in b.getJointStates(
            self.robot_body, range(b.getNumJoints(self.robot_body))))
        return WorldPose(position, orientation, joints,
                         tuple(box for _, box, placed in self.obstacles if placed))

    def picture(self, width: int = 480, height: int = 360,
                eye: tuple[float, float, float] | None = None,
                look_at: tuple[float, float, float] | None = None) -> np.ndarray:
        """A third-person picture: by default from behind and above the start, at the target."""
        start, target = self.scenario.robot, self.scenario.target
        if look_at is None:
            look_at = ((start.x + target[0]) / 2, (start.y + target[1]) / 2, 0.2)
        if eye is None:
            dx, dy = target[0] - start.x, target[1] - start.y
            length = math.hypot(dx, dy) or 1.0
            eye = (start.x - 1.2 * dx / length - 0.6 * dy / length,
                   start.y - 1.2 * dy / length + 0.6 * dx / length, 1.8)
        view = self.bullet.computeViewMatrix(eye, look_at, [0, 0, 1])
        projection = self.bullet.computeProjectionMatrixFOV(55, width / height, 0.05, 30)
        return self.render(view, projection, width, height)[0]

    def close(self) -> None:
        with silenced():
            self.bullet.disconnect()
