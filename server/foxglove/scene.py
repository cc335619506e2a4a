"""The world and the robot as Foxglove primitives, and the frame transforms of a pose.

Sizes come from where the simulation takes them: the world's from sim/world.py and the
scenario, the body's from sim/urdf/qbo.urdf (itself from docs/reference/qbo-facts.md).
"""

from __future__ import annotations

import math

from foxglove.messages import (
    Color,
    CubePrimitive,
    CylinderPrimitive,
    FrameTransform,
    Pose,
    Quaternion,
    SceneEntity,
    SceneUpdate,
    Timestamp,
    Vector3,
)

from server.foxglove.topics import (
    BASE_FRAME,
    CAMERA_FRAME,
    CAMERA_OPTICAL_FRAME,
    HEAD_PAN_FRAME,
    HEAD_TILT_FRAME,
    ODOM_BASE_FRAME,
    ODOM_FRAME,
    SONAR_FRAMES,
    WORLD_FRAME,
)
from sim.looks import (
    FLOOR,
    OBSTACLE_COLOURS,
    PLACED_COLOUR,
    POLE_GREY,
    TARGET_COLOURS,
    WHITE,
)
from sim.robot import (
    BODY_RADIUS_M,
    SHELL_AXIS_AHEAD_M,
    SONAR_MOUNTS,
    WHEEL_RADIUS_M,
    WHEEL_SEPARATION_M,
    Odometry,
)
from sim.scenario import Box, Distractor, Scenario, Target
from sim.world import (
    TARGET_BAND_M,
    TARGET_BANDS,
    TARGET_POLE_RADIUS_M,
    TARGET_POLE_TOP_M,
    TARGET_RADIUS_M,
)

# sim/urdf/qbo.urdf, relative to the axle's middle (base_link); the outline's figures
# are sim/robot.py's
SHELL_CENTRE_M, SHELL_LENGTH_M = (SHELL_AXIS_AHEAD_M, 0.0, 0.098), 0.32
SHELL_RADIUS_M = BODY_RADIUS_M
TYRE_Y_M, TYRE_WIDTH_M = WHEEL_SEPARATION_M / 2, 0.025
CASTER_CENTRE_M, CASTER_RADIUS_M = (0.11, 0.0, -0.072), 0.03
HEAD_PAN_ORIGIN_M = (0.03, 0.0, 0.258)  # head_pan_joint
HEAD_TILT_ORIGIN_M = (0.0, 0.0, 0.03)  # head_tilt_joint (axis -y: positive tilts up)
HEAD_RADIUS_M = 0.075
LEFT_EYE_ORIGIN_M = (0.07, 0.04, 0.025)  # left_eye_joint, on head_tilt_link
SONAR_HEIGHT_M = 0.048  # the srf10 joints' z
SHELL_COLOUR = (0.92, 0.92, 0.90, 1.0)
TYRE_COLOUR = (0.1, 0.1, 0.1, 1.0)
ODOMETRY_ALPHA = 0.35  # the believed body is drawn faint


def timestamp(t_s: float) -> Timestamp:
    nanoseconds = round(t_s * 1e9)
    return Timestamp(sec=nanoseconds // 1_000_000_000, nsec=nanoseconds % 1_000_000_000)


def yaw_quaternion(yaw_rad: float) -> Quaternion:
    return Quaternion(x=0.0, y=0.0, z=math.sin(yaw_rad / 2), w=math.cos(yaw_rad / 2))


def pitch_quaternion(pitch_rad: float) -> Quaternion:
    return Quaternion(x=0.0, y=math.sin(pitch_rad / 2), z=0.0, w=math.cos(pitch_rad / 2))


def _colour(rgba: tuple[float, float, float, float], alpha: float | None = None) -> Color:
    r, g, b, a = rgba
    return Color(r=r, g=g, b=b, a=a if alpha is None else alpha)


def _pose(x: float, y: float, z: float, yaw_deg: float = 0.0) -> Pose:
    return Pose(position=Vector3(x=x, y=y, z=z), orientation=yaw_quaternion(math.radians(yaw_deg)))


def _upright_to_y() -> Quaternion:
    """A cylinder's axis is z; a wheel's is y: a quarter turn about x."""
    return Quaternion(x=math.sin(math.pi / 4), y=0.0, z=0.0, w=math.cos(math.pi / 4))


# ------------------------------------------------------------------ the world

def box_entity(name: str, box: Box, t_s: float, *, placed: bool = False) -> SceneEntity:
    colour = PLACED_COLOUR if placed else OBSTACLE_COLOURS[0]
    sx, sy, sz = box.size
    return SceneEntity(timestamp=timestamp(t_s), frame_id=WORLD_FRAME, id=name, cubes=[
        CubePrimitive(pose=_pose(box.x, box.y, sz / 2, box.yaw_deg),
                      size=Vector3(x=sx, y=sy, z=sz), color=_colour(colour))])


def target_entity(target: Target, t_s: float, entity_id: str = "target") -> SceneEntity:
    """The striped post of sim/world.py: a grey pole, then bands of its colour and white."""
    x, y, colour = target.x, target.y, TARGET_COLOURS[target.name]
    pole = CylinderPrimitive(
        pose=_pose(x, y, TARGET_POLE_TOP_M / 2),
        size=Vector3(x=2 * TARGET_POLE_RADIUS_M, y=2 * TARGET_POLE_RADIUS_M, z=TARGET_POLE_TOP_M),
        bottom_scale=1.0, top_scale=1.0, color=_colour(POLE_GREY))
    bands = [CylinderPrimitive(
        pose=_pose(x, y, TARGET_POLE_TOP_M + TARGET_BAND_M * (i + 0.5)),
        size=Vector3(x=2 * TARGET_RADIUS_M, y=2 * TARGET_RADIUS_M, z=TARGET_BAND_M),
        bottom_scale=1.0, top_scale=1.0, color=_colour(colour if i % 2 == 0 else WHITE))
        for i in range(TARGET_BANDS)]
    return SceneEntity(timestamp=timestamp(t_s), frame_id=WORLD_FRAME, id=entity_id,
                       cylinders=[pole, *bands])


def distractor_entity(number: int, d: Distractor, t_s: float) -> SceneEntity:
    sx, sy, sz = d.size
    pose = _pose(d.x, d.y, sz / 2, d.yaw_deg)
    entity = {"timestamp": timestamp(t_s), "frame_id": WORLD_FRAME, "id": f"distractor {number}"}
    colour = _colour(TARGET_COLOURS[d.colour])
    if d.shape == "cylinder":
        diameter = max(sx, sy)
        return SceneEntity(**entity, cylinders=[CylinderPrimitive(
            pose=pose, size=Vector3(x=diameter, y=diameter, z=sz), bottom_scale=1.0,
            top_scale=1.0, color=colour)])
    return SceneEntity(**entity, cubes=[CubePrimitive(pose=pose, size=Vector3(x=sx, y=sy, z=sz),
                                                      color=colour)])


def world_scene(scenario: Scenario, obstacles: list[tuple[str, Box, bool]],
                t_s: float) -> SceneUpdate:
    """The whole world as it stands: (name, box, placed by an event) per obstacle."""
    floor = SceneEntity(timestamp=timestamp(t_s), frame_id=WORLD_FRAME, id="floor", cubes=[
        CubePrimitive(pose=_pose(0.0, 0.0, -0.005), size=Vector3(x=30.0, y=30.0, z=0.01),
                      color=_colour(FLOOR))])
    return SceneUpdate(entities=[
        floor,
        *(target_entity(t, t_s, "target" if len(scenario.targets) == 1 else f"target {t.name}")
          for t in scenario.targets),
        *(box_entity(name, box, t_s, placed=placed) for name, box, placed in obstacles),
        *(distractor_entity(i, d, t_s) for i, d in enumerate(scenario.distractors, 1))])


# ------------------------------------------------------------------ the robot

def body_entity(frame: str, t_s: float, alpha: float | None = None) -> SceneEntity:
    """Q.bo's outline in `frame` (its origin the axle's middle, at axle height)."""
    shell = CylinderPrimitive(
        pose=_pose(*SHELL_CENTRE_M),
        size=Vector3(x=2 * SHELL_RADIUS_M, y=2 * SHELL_RADIUS_M, z=SHELL_LENGTH_M),
        bottom_scale=1.0, top_scale=1.0, color=_colour(SHELL_COLOUR, alpha))
    tyres = [CylinderPrimitive(
        pose=Pose(position=Vector3(x=0.0, y=side * TYRE_Y_M, z=0.0), orientation=_upright_to_y()),
        size=Vector3(x=2 * WHEEL_RADIUS_M, y=2 * WHEEL_RADIUS_M, z=TYRE_WIDTH_M),
        bottom_scale=1.0, top_scale=1.0, color=_colour(TYRE_COLOUR, alpha)) for side in (1, -1)]
    caster = CylinderPrimitive(
        pose=_pose(*CASTER_CENTRE_M),
        size=Vector3(x=2 * CASTER_RADIUS_M, y=2 * CASTER_RADIUS_M, z=2 * CASTER_RADIUS_M),
        bottom_scale=1.0, top_scale=1.0, color=_colour(TYRE_COLOUR, alpha))
    return SceneEntity(timestamp=timestamp(t_s), frame_id=frame, id=frame, frame_locked=True,
                       cylinders=[shell, *tyres, caster])


def head_entity(t_s: float) -> SceneEntity:
    head = CylinderPrimitive(
        pose=_pose(0.0, 0.0, 0.0),
        size=Vector3(x=2 * HEAD_RADIUS_M, y=2 * HEAD_RADIUS_M, z=2 * HEAD_RADIUS_M),
        bottom_scale=1.0, top_scale=1.0, color=_colour(SHELL_COLOUR))
    eyes = [CubePrimitive(pose=_pose(0.07, side * 0.04, 0.025), size=Vector3(x=0.01, y=0.024,
                                                                           z=0.024),
                          color=_colour(TYRE_COLOUR)) for side in (1, -1)]
    return SceneEntity(timestamp=timestamp(t_s), frame_id=HEAD_TILT_FRAME, id="head",
                       frame_locked=True, cylinders=[head], cubes=eyes)


def robot_scene(t_s: float) -> SceneUpdate:
    return SceneUpdate(entities=[body_entity(BASE_FRAME, t_s), head_entity(t_s),
                                 body_entity(ODOM_BASE_FRAME, t_s, ODOMETRY_ALPHA)])


# ------------------------------------------------------------------ transforms

def _transform(t_s: float, parent: str, child: str, xyz: tuple[float, float, float],
               rotation: Quaternion) -> FrameTransform:
    x, y, z = xyz
    return FrameTransform(timestamp=timestamp(t_s), parent_frame_id=parent, child_frame_id=child,
                          translation=Vector3(x=x, y=y, z=z), rotation=rotation)


def static_transforms(t_s: float, start: tuple[float, float, float],
                      body: str) -> list[FrameTransform]:
    """The frames that never move within a run: where odometry began (`start`: x,
    y, yaw degrees), the sonar mounts on `body` (the true body, or the believed one on
    a robot with no ground truth), the left eye on the head, and its optical frame."""
    return [
        _transform(t_s, WORLD_FRAME, ODOM_FRAME, (start[0], start[1], 0.0),
                   yaw_quaternion(math.radians(start[2]))),
        *(_transform(t_s, body, frame, (forward, left, SONAR_HEIGHT_M),
                     yaw_quaternion(math.radians(yaw_deg)))
          for frame, (forward, left, yaw_deg) in zip(SONAR_FRAMES, SONAR_MOUNTS, strict=True)),
        _transform(t_s, HEAD_TILT_FRAME, CAMERA_FRAME, LEFT_EYE_ORIGIN_M,
                   Quaternion(x=0.0, y=0.0, z=0.0, w=1.0)),
        # x forward, z up -> x right, y down, z forward (REP 103's camera optical frame)
        _transform(t_s, CAMERA_FRAME, CAMERA_OPTICAL_FRAME, (0.0, 0.0, 0.0),
                   Quaternion(x=-0.5, y=0.5, z=-0.5, w=0.5)),
    ]


def pose_transforms(t_s: float, truth: tuple[float, float, float] | None,
                    odometry: Odometry, head_deg: tuple[float, float]) -> list[FrameTransform]:
    """The frames that move, at one instant: the truth (when known), the odometry in its
    frame, and the head's two joints (on the true body, or on the believed one on a
    robot with no ground truth)."""
    pan, tilt = head_deg
    frames = [_transform(t_s, ODOM_FRAME, ODOM_BASE_FRAME,
                         (odometry.x_m, odometry.y_m, WHEEL_RADIUS_M),
                         yaw_quaternion(math.radians(odometry.heading_deg)))]
    if truth is not None:
        x, y, yaw = truth
        frames.append(_transform(t_s, WORLD_FRAME, BASE_FRAME, (x, y, WHEEL_RADIUS_M),
                                 yaw_quaternion(math.radians(yaw))))
    return [
        *frames,
        _transform(t_s, body_frame(truth is not None), HEAD_PAN_FRAME, HEAD_PAN_ORIGIN_M,
                   yaw_quaternion(math.radians(pan))),
        # the tilt joint's axis is -y (sim/urdf/qbo.urdf): a positive tilt looks up
        _transform(t_s, HEAD_PAN_FRAME, HEAD_TILT_FRAME, HEAD_TILT_ORIGIN_M,
                   pitch_quaternion(-math.radians(tilt))),
    ]


def body_frame(has_truth: bool) -> str:
    """The frame the robot's parts hang on: the true body's, else the believed one's."""
    return BASE_FRAME if has_truth else ODOM_BASE_FRAME
