"""A run on Foxglove's channels: the RunObserver that feeds an MCAP file and
the live view.

Each call of the observer becomes messages on the topics of topics.py, stamped with the
robot's clock plus `clock_offset_s` (0 in a file: it spans the run's robot time; a
live session's clock goes on from one run to the next, server/foxglove/live.py).
With `mcap_path` the recorder writes the file (to `NAME.partial`, renamed when the
run ends, so that an `run.mcap` is always whole); with `pace` it holds each
control tick back until the wall clock has caught up with robot time / pace, for people
watching live, and tells `on_time` the time of each tick.
"""

from __future__ import annotations

import contextlib
import functools
import math
import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

import cv2
import foxglove
import numpy as np
from foxglove.mcap import MCAPWriteOptions
from foxglove.messages import (
    CameraCalibration,
    Color,
    CompressedImage,
    FrameTransforms,
    ImageAnnotations,
    JointState,
    JointStates,
    LaserScan,
    Log,
    LogLevel,
    Point2,
    PointsAnnotation,
    PointsAnnotationType,
    TextAnnotation,
)

from classifier.recognizer import Detection
from server.actions.echoes import ECHO_MAX_M
from server.foxglove.scene import (
    body_frame,
    pose_transforms,
    robot_scene,
    static_transforms,
    timestamp,
    world_scene,
)
from server.foxglove.topics import CAMERA_OPTICAL_FRAME, SONAR_FRAMES, Channels
from sim.errors import RecordError
from sim.geometry import normalize_degrees
from sim.qbo import SONAR_FAN_DEG, camera_intrinsics
from sim.robot import Odometry
from sim.scenario import Box, Scenario
from sim.scenario_file import dump_scenario
from sim.version import version

# robot seconds between two chunks written out to the file: a process killed outright
# (SIGKILL, a power cut) leaves a run.mcap.partial whose streaming read recovers
# everything up to at most this long before the kill (the writer's 1 MiB chunks held
# experiment 1's first 51 s, and a kill in them left nothing readable)
# The SDK's own log lines (one per message it could not write, once a disk is full)
# would repeat what the run's one RecordError says: below CRITICAL it says nothing
foxglove.set_log_level("CRITICAL")
FLUSH_EVERY_S = 1.0
JPEG_QUALITY = 80  # a 320x240 look is about 10 kB: experiment 1's file stays under 2 MB
WIRE_SOURCES = {"client": ("decision program", LogLevel.Info),
                "server": ("action server", LogLevel.Debug),
                "error": ("action server", LogLevel.Error),
                "end": ("action server", LogLevel.Info)}


def nanoseconds(t_s: float) -> int:
    return round(t_s * 1e9)


def _timed(method):
    """Count the wall time of an observer call in `busy_s` (what recording costs)."""
    @functools.wraps(method)
    def timed(self, *args):
        started = time.perf_counter()
        try:
            return method(self, *args)
        finally:
            self.busy_s += time.perf_counter() - started
    return timed


@dataclass(frozen=True)
class RunDescription:
    """What a run.mcap says it is a run of: its metadata record `qbo.run` and its
    attachments (the scenario as it ran, and the decision program's file when known)."""

    scenario: Scenario
    program: Path | None = None  # the decision program (`qbo serve` knows it when told)
    method: str = ""  # the evaluation's method, or "" outside an evaluation
    robot: str = "sim"  # sim, or ros (qbo serve --robot)

    def metadata(self) -> dict[str, str]:
        return {"scenario": self.scenario.name, "seed": str(self.scenario.seed),
                "noise_scale": f"{self.scenario.noise_scale:g}",
                "goals": " ".join(self.scenario.goals),
                "program": "" if self.program is None else self.program.name,
                "method": self.method, "robot": self.robot, "qbo_version": version()}

    def attachments(self) -> list[tuple[str, str, bytes]]:
        """(name, media type, content)."""
        # as TOML that `qbo run FILE` takes back: the same world, seed and events
        files = [(f"{self.scenario.name}.toml", "application/toml",
                  dump_scenario(self.scenario).encode())]
        if self.program is not None:
            files.append((self.program.name, "text/x-prolog", self.program.read_bytes()))
        return files


class FoxgloveRecorder:
    """Logs one run on `channels`; writes it to `mcap_path` when given, with what
    `description` says of the run as its metadata and attachments."""

    def __init__(self, channels: Channels, *, mcap_path: Path | None = None,
                 pace: float | None = None, clock_offset_s: float = 0.0,
                 on_time: Callable[[int], None] | None = None,
                 description: RunDescription | None = None):
        self.channels = channels
        self.mcap_path = mcap_path
        self.clock_offset_s = clock_offset_s
        self._pace = pace
        self._on_time = on_time
        self._writer = None
        if mcap_path is not None:
            mcap_path.parent.mkdir(parents=True, exist_ok=True)
            # one compression thread: a run process uses one core (sim/host/cores.py)
            self._writer = foxglove.open_mcap(
                self._partial_path(), allow_overwrite=True, context=channels.context,
                writer_options=MCAPWriteOptions(compression_threads=0))
            if description is not None:
                self._describe(description)
        self._lock = threading.Lock()  # the live view re-sends the scene from its thread
        self._scenario: Scenario | None = None
        self._obstacles: list[tuple[str, Box, bool]] = []
        self._start = (0.0, 0.0, 0.0)
        self._fixed: FrameTransforms | None = None  # /tf_static, from the first tick
        self._last_t_s = 0.0
        self._flushed_t_s = 0.0  # robot time of the last chunk written out
        self._paced_from: tuple[float, float] | None = None  # (wall, robot) at the start
        self.busy_s = 0.0  # wall time spent encoding and logging (pacing's waits not counted)

    def _describe(self, description: RunDescription) -> None:
        self._writer.write_metadata("qbo.run", description.metadata())
        now_ns = time.time_ns()
        for name, media_type, content in description.attachments():
            self._writer.attach(log_time=0, create_time=now_ns, name=name,
                                media_type=media_type, data=content)

    def _partial_path(self) -> Path:
        return self.mcap_path.with_name(self.mcap_path.name + ".partial")

    def _log(self, topic: str, message, t_s: float) -> None:
        self.channels[topic].log(message, log_time=nanoseconds(t_s))
        self._last_t_s = max(self._last_t_s, t_s)

    @property
    def last_t_s(self) -> float:
        """The time (robot time + clock_offset_s) of the last message logged."""
        return self._last_t_s

    # ------------------------------------------------------------ RunObserver

    @_timed
    def begin(self, scenario: Scenario, obstacles: Sequence[tuple[str, Box]],
              t_s: float) -> None:
        t_s += self.clock_offset_s
        with self._lock:
            self._scenario = scenario
            self._obstacles = [(name, box, False) for name, box in obstacles]
            self._start = (scenario.robot.x, scenario.robot.y, scenario.robot.yaw_deg)
            self._last_t_s = t_s
        self.send_scene()
        self._flush(t_s)  # the world is in the file from the start
        self._paced_from = (time.perf_counter(), t_s)

    @_timed
    def tick(self, t_s: float, truth, odometry: Odometry, head_deg: tuple[float, float]) -> None:
        t_s += self.clock_offset_s
        self._last_t_s = t_s
        if self._fixed is None:  # known now: whether the parts hang on a true body
            self._fixed = FrameTransforms(transforms=static_transforms(
                t_s, self._start, body_frame(truth is not None)))
            self._log("/tf_static", self._fixed, t_s)
        self._log("/tf", FrameTransforms(
            transforms=pose_transforms(t_s, truth, odometry, head_deg)), t_s)
        self._log("/joint_states", JointStates(timestamp=timestamp(t_s), joints=[
            JointState(name="head_pan_joint", position=math.radians(head_deg[0])),
            JointState(name="head_tilt_joint", position=math.radians(head_deg[1]))]), t_s)
        if truth is not None:
            believed = odometry.heading_deg + self._start[2]
            self._log("/heading_error", {"deg": normalize_degrees(truth[2] - believed)}, t_s)
        if t_s - self._flushed_t_s >= FLUSH_EVERY_S:
            self._flush(t_s)
        if self._on_time is not None:
            self._on_time(nanoseconds(t_s))
        self._hold_to_pace(t_s)

    @_timed
    def sonar(self, t_s: float, ranges_m: tuple[float, float]) -> None:
        t_s += self.clock_offset_s
        half_cone = math.radians(max(abs(a) for a in SONAR_FAN_DEG))
        # no echo: +inf, REP 117's "nothing within range" (no point drawn); null in plots
        heard = [None if reading >= ECHO_MAX_M else reading for reading in ranges_m]
        for topic, frame, reading in zip(("/sonar/front_left", "/sonar/front_right"),
                                         SONAR_FRAMES, heard, strict=True):
            self._log(topic, LaserScan(timestamp=timestamp(t_s), frame_id=frame,
                                       start_angle=-half_cone, end_angle=half_cone,
                                       ranges=[math.inf if reading is None else reading]
                                       * len(SONAR_FAN_DEG)), t_s)
        self._log("/sonar/ranges", {"left_m": heard[0], "right_m": heard[1]}, t_s)

    @_timed
    def image(self, t_s: float, image: np.ndarray, detection: Detection) -> None:
        t_s += self.clock_offset_s
        ok, jpeg = cv2.imencode(".jpg", cv2.cvtColor(image, cv2.COLOR_RGB2BGR),
                                [cv2.IMWRITE_JPEG_QUALITY, JPEG_QUALITY])
        if not ok:
            raise RuntimeError(f"OpenCV could not encode a {image.shape} camera image as JPEG")
        stamp = timestamp(t_s)
        height, width = image.shape[:2]
        self._log("/camera/image", CompressedImage(
            timestamp=stamp, frame_id=CAMERA_OPTICAL_FRAME, data=jpeg.tobytes(),
            format="jpeg"), t_s)
        self._log("/camera/calibration", camera_calibration(t_s, width, height), t_s)
        self._log("/camera/detection", detection_annotations(detection, t_s, width, height),
                  t_s)

    @_timed
    def obstacle_placed(self, t_s: float, name: str, box: Box) -> None:
        t_s += self.clock_offset_s
        with self._lock:
            self._obstacles.append((name, box, True))
        self._send_world(t_s)

    @_timed
    def decision(self, t_s: float, record: dict) -> None:
        t_s += self.clock_offset_s
        self._log("/decision", record, t_s)
        moved = f", moved {record['moved_m']:.2f} m" if record["moved_m"] else ""
        contacts = f", touched {len(record['contacts'])}" if record["contacts"] else ""
        goal = f" ({record['goal']})" if self._scenario.is_mission else ""
        self._log("/log", Log(timestamp=timestamp(t_s), level=LogLevel.Info, name="decision",
                              message=f"decision {record['decision']}{goal}: "
                                      f"{record['operator']} ended by {record['ended_by']}"
                                      f"{moved}{contacts}"), t_s)

    @_timed
    def event(self, t_s: float, event: dict) -> None:
        t_s += self.clock_offset_s
        self._log("/events", event, t_s)
        self._log("/log", Log(timestamp=timestamp(t_s), level=LogLevel.Warning, name="event",
                              message=event["kind"]), t_s)

    @_timed
    def wire(self, t_s: float, side: str, text: str) -> None:
        t_s += self.clock_offset_s
        name, level = WIRE_SOURCES[side]
        self._log("/log", Log(timestamp=timestamp(t_s), level=level, name=name,
                              message=f"{side}: {text}"), t_s)

    @_timed
    def end(self) -> None:
        """The file closed and named run.mcap; on a full disk its last chunk may be cut,
        the earlier ones read back (a streaming read), and it is named so all the same."""
        if self._writer is None:
            return
        writer, self._writer = self._writer, None
        with contextlib.suppress(RuntimeError):  # the SDK's error for a failed write
            writer.close()
        self._partial_path().replace(self.mcap_path)

    def _flush(self, t_s: float) -> None:
        """End the chunk under way and write it out (to the kernel: a SIGKILL of this
        process cannot lose it).  A write that fails (a full disk) ends the run."""
        if self._writer is not None:
            try:
                self._writer.flush()
            except RuntimeError as exc:  # the SDK says only "I/O error from writing"
                raise RecordError(f"cannot write {self.mcap_path}: {exc}") from exc
        self._flushed_t_s = t_s

    # ------------------------------------------------------------ the scene

    def send_scene(self) -> None:
        """The world, the robot's outline and the fixed frames as they stand (also for a
        late viewer)."""
        self._send_world(self._last_t_s)
        self._log("/robot", robot_scene(self._last_t_s), self._last_t_s)
        if self._fixed is not None:
            self._log("/tf_static", self._fixed, self._last_t_s)

    def _send_world(self, t_s: float) -> None:
        with self._lock:
            if self._scenario is None:
                return
            scene = world_scene(self._scenario, list(self._obstacles), t_s)
        self._log("/world", scene, t_s)

    def _hold_to_pace(self, t_s: float) -> None:
        if self._pace is None or self._paced_from is None:
            return
        wall0, robot0 = self._paced_from
        wait = wall0 + (t_s - robot0) / self._pace - time.perf_counter()
        if wait > 0:
            time.sleep(wait)
            self.busy_s -= wait  # waiting for the viewer is not the recording's cost


def camera_calibration(t_s: float, width: int, height: int) -> CameraCalibration:
    """The left eye as a pinhole camera without distortion (sim/qbo.py's intrinsics)."""
    fx, fy, cx, cy = camera_intrinsics(width, height)
    return CameraCalibration(timestamp=timestamp(t_s), frame_id=CAMERA_OPTICAL_FRAME,
                             width=width, height=height, distortion_model="plumb_bob",
                             D=[0.0] * 5, K=[fx, 0.0, cx, 0.0, fy, cy, 0.0, 0.0, 1.0],
                             R=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0],
                             P=[fx, 0.0, cx, 0.0, 0.0, fy, cy, 0.0, 0.0, 0.0, 1.0, 0.0])


def detection_annotations(detection: Detection, t_s: float, width: int,
                          height: int) -> ImageAnnotations:
    """The recogniser's best window as a box on the image (clipped to it: the scanning
    windows reach past its edges), with its score."""
    stamp = timestamp(t_s)
    colour = Color(r=0.1, g=0.9, b=0.2, a=1.0) if detection.present \
        else Color(r=0.9, g=0.3, b=0.2, a=1.0)
    label = (f"target, score {detection.score:.2f}, bearing {detection.bearing_deg:.1f} deg"
             if detection.present else f"no target (best score {detection.score:.2f})")
    points = []
    if detection.box is not None:
        x0, x1 = (min(max(x, 0.0), float(width)) for x in detection.box[0::2])
        y0, y1 = (min(max(y, 0.0), float(height)) for y in detection.box[1::2])
        points.append(PointsAnnotation(
            timestamp=stamp, type=PointsAnnotationType.LineLoop, outline_color=colour,
            thickness=2.0, points=[Point2(x=x0, y=y0), Point2(x=x1, y=y0), Point2(x=x1, y=y1),
                                   Point2(x=x0, y=y1)]))
    return ImageAnnotations(points=points, texts=[TextAnnotation(
        timestamp=stamp, position=Point2(x=4.0, y=14.0), text=label, font_size=12.0,
        text_color=colour, background_color=Color(r=0.0, g=0.0, b=0.0, a=0.6))])


def mcap_recorder(mcap_path: Path, description: RunDescription | None = None) \
        -> FoxgloveRecorder:
    """A recorder that writes one run to `mcap_path`, on channels of its own."""
    return FoxgloveRecorder(Channels(foxglove.Context()), mcap_path=mcap_path,
                            description=description)
