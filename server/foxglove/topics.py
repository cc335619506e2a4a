"""Every channel a run is logged on, as data; the layout and the tests read it too.

Times: every message's log time is the robot's clock in nanoseconds (0 when the world
was built), so an MCAP file spans [0, the run's robot time].
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import foxglove
from foxglove import channels as fc

WORLD_FRAME = "world"  # the scenario's frame: x, y in metres, yaw CCW from +x
BASE_FRAME = "base_link"  # the true pose (the axle's middle), sim/urdf/qbo.urdf's base link
ODOM_FRAME = "odom"  # where odometry began: the scenario's start pose
ODOM_BASE_FRAME = "odom_base_link"  # where odometry believes the robot is
HEAD_PAN_FRAME, HEAD_TILT_FRAME = "head_pan_link", "head_tilt_link"
SONAR_FRAMES = ("front_left_srf10", "front_right_srf10")  # the URDF's sonar links
CAMERA_FRAME = "left_eye"  # the URDF's eye link: x along the optical axis
# the same eye in the optical convention a camera model is given in (x right, y down,
# z along the axis): what the images and the calibration are in
CAMERA_OPTICAL_FRAME = "left_eye_optical"


@dataclass(frozen=True)
class Topic:
    name: str
    channel: type  # a foxglove.channels class, or foxglove.Channel for JSON
    carries: str
    schema: foxglove.Schema | None = None  # a JSON channel's schema (plots read its fields)


def _json_schema(name: str, **numbers: str) -> foxglove.Schema:
    """A named JSON schema: an object with these number fields (each described), or any
    object when none are given."""
    schema = {"title": name, "type": "object"}
    if numbers:  # null: no value (a sonar that heard no echo)
        schema["properties"] = {field: {"type": ["number", "null"], "description": text}
                                for field, text in numbers.items()}
    return foxglove.Schema(name=name, encoding="jsonschema", data=json.dumps(schema).encode())


TOPICS = (
    Topic("/world", fc.SceneUpdateChannel,
          "floor, obstacles, target, distractors; an event's obstacle when it is placed"),
    Topic("/robot", fc.SceneUpdateChannel,
          "the body's outline in base_link (truth) and, faint, in odom_base_link (odometry)"),
    Topic("/tf", fc.FrameTransformsChannel,
          "world->base_link (truth), odom->odom_base_link (odometry), the head's joints"),
    Topic("/tf_static", fc.FrameTransformsChannel,
          "the fixed frames, once: world->odom (the start), the sonars, the left eye"),
    Topic("/joint_states", fc.JointStatesChannel, "head pan and tilt, radians"),
    Topic("/sonar/front_left", fc.LaserScanChannel,
          "the left SRF10's reading as a cone (+inf, no point, when nothing echoed)"),
    Topic("/sonar/front_right", fc.LaserScanChannel, "the right SRF10's reading as a cone"),
    Topic("/sonar/ranges", foxglove.Channel,
          "both readings in metres, for plots (null when nothing echoed)",
          _json_schema("qbo.SonarRanges", left_m="front left SRF10, metres",
                       right_m="front right SRF10, metres")),
    Topic("/heading_error", foxglove.Channel,
          "true heading minus the odometry's, degrees, every tick, for plots",
          _json_schema("qbo.HeadingError", deg="true heading minus odometry heading, degrees")),
    Topic("/camera/image", fc.CompressedImageChannel, "each image the recogniser saw, JPEG"),
    Topic("/camera/calibration", fc.CameraCalibrationChannel,
          "the left eye's pinhole model, with each image (as ROS's camera_info)"),
    Topic("/camera/detection", fc.ImageAnnotationsChannel,
          "the recogniser's best window on that image, and its score"),
    Topic("/log", fc.LogChannel,
          "each operator, each wire line (decision program and server), each event"),
    Topic("/decision", foxglove.Channel, "each decision's trace record (trace.jsonl's line)",
          _json_schema("qbo.Decision")),
    Topic("/events", foxglove.Channel, "each event of the run (summary.json's)",
          _json_schema("qbo.Event")),
)
TOPIC_NAMES = tuple(topic.name for topic in TOPICS)


class Channels:
    """One channel per topic in `context`; made once per context (topics are unique)."""

    def __init__(self, context: foxglove.Context):
        self.context = context
        self._by_name = {topic.name: (topic.channel(topic.name, context=context)
                                      if topic.schema is None else
                                      topic.channel(topic.name, schema=topic.schema,
                                                    message_encoding="json", context=context))
                         for topic in TOPICS}

    def __getitem__(self, name: str):
        return self._by_name[name]
