"""A mission on the simulated Q.bo: one world for every goal of a scenario.

docs/reference/protocol.md, Missions: the goals of a scenario in order, each one episode (one
connection), in a world that is not reset between them.  `Mission` is what outlives
a goal: the world and the robot (its odometry runs on), the echo memory and the scan
direction of the atomic actions, the scenario's events (each fires once a mission),
the record (trace.jsonl, summary.json with a row per goal, the pictures, the observer).
actions/goal_executor.py's GoalExecutor is one goal of it.
"""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

from classifier.recognizer import Recognizer
from server.actions.echoes import EchoMemory
from server.actions.executor import EndStatus
from server.actions.picture_queue import PictureQueue
from server.actions.summary import GoalSummary, MissionSummary, Summary
from server.actions.watch import RunObserver, WatchedRobot
from sim.bodies import IN_PROCESS, BodySpec, make_body
from sim.geometry import normalize_degrees
from sim.host.files import Reserve, cut_to_last_line, write_atomically
from sim.robot import MissionWorld, Robot, TrackedRobot, settle
from sim.scenario import Scenario

# trajectory.png and figure.png take some 0.5 MB: on a disk with less room (a run that
# ended because it filled) they are not drawn, and the summary says why the run ended
PICTURES_ROOM_BYTES = 2 << 20


class Mission:
    """One world for all the goals of a scenario: built once, kept across its goals.
    The record folder (`out_dir`) is the mission's; summary.json holds a row per goal.

    Lifecycle: construction (the world, the settled robot, its odometry zeroed at the
    start pose; once), then `goal_ended` once per goal as each goal's executor finishes,
    and `end` exactly once: called by the last `goal_ended`, by a goal not reached, or by
    the server when the mission is interrupted between two goals.
    """

    def __init__(self, scenario: Scenario, recognizer: Recognizer, out_dir: Path | None, *,
                 body: BodySpec = IN_PROCESS, pictures: PictureQueue | None = None,
                 observer: RunObserver | None = None, program: Path | None = None):
        """`body`: which body sim/bodies.py's factory makes (PyBullet in this process,
        or a Q.bo over ROS: a simulated node, or a real robot); `program`: the decision
        program that will play it, named in the summary when known."""
        self.program = None if program is None else str(program)
        self.scenario = scenario
        # trajectory.png and figure.png, drawn by this queue (None: no pictures, and no
        # snapshots taken for them)
        self.pictures = pictures
        self.recognizer = recognizer
        self.out_dir = out_dir
        self.observer = observer
        self.started_wall = time.perf_counter()
        self.pending_events = list(scenario.events)  # each fires once a mission
        self.events: list[dict] = []  # every goal's, in order, each naming its goal
        self.echoes = EchoMemory()  # what the last scans saw, for the next actions
        self.scan_sign = 1  # search_Qbo's scans turn left and right in turn
        self.recognition_s = 0.0
        self.goal_summaries: list[GoalSummary] = []  # one per goal ended
        self.final_summary: Summary | None = None  # set when the mission is over
        self.snapshots: list[str] = []  # the kinds of moment figure.png pictures, in order
        self.contacts_traced = 0  # robot.truth.contacts already written to the trace
        self.trace = None
        self._reserve: Reserve | None = None  # room kept for summary.json on its disk
        self.world: MissionWorld | None = None  # None only while a mission cannot start
        self.robot: TrackedRobot | None = None
        try:
            self._begin(body, observer)
        except Exception as error:  # a robot lost before the first goal: still a record
            self.end(EndStatus.SERVER_ERROR, reason=f"the mission did not start: {error}")
            raise

    def _begin(self, body: BodySpec, observer: RunObserver | None) -> None:
        """The body made and settled, the observer told, the record begun."""
        made = make_body(body, self.scenario, self.out_dir)
        self.world, self.robot = made.world, made.robot
        settle(self.robot)  # the protocol: odometry 0.0 at the start pose of a mission
        # the Robot the actions (and the baselines) drive: watched when someone observes
        self.body: Robot = self.robot
        if observer is not None:
            watched = WatchedRobot(self.robot, observer, self.robot.true_pose)
            observer.begin(self.scenario, [(self.world.body_name(thing), box)
                                           for thing, box, _ in self.world.obstacles],
                           self.robot.time_s())
            watched.observe_tick()
            self.body = watched
        if self.out_dir is not None:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            self._reserve = Reserve(self.out_dir)
            self.trace = (self.out_dir / "trace.jsonl").open("w", encoding="utf-8",
                                                             buffering=1)
            self.snapshot("start")

    @property
    def has_truth(self) -> bool:
        """The body knows where it truly is (a simulation); a real robot does not."""
        return self.robot is not None and self.robot.truth is not None

    @property
    def over(self) -> bool:
        """The mission has ended: its last goal, or a goal not reached."""
        return self.final_summary is not None

    def goal_ended(self, summary: GoalSummary) -> None:
        """A goal's executor finished with this summary (once per goal): the mission ends
        with its last goal or any goal not reached; summary.json is written after every
        goal, whole each time, so that a mission interrupted later keeps it."""
        self.goal_summaries.append(summary)
        last = len(self.goal_summaries) == len(self.scenario.goals)
        if last or not summary.reached:
            self.end(summary.status)
        elif self.out_dir is not None:
            write_atomically(self.out_dir / "summary.json",
                             json.dumps(self.summary(None).to_json(), indent=2) + "\n")

    def end(self, status: str, reason: str | None = None) -> None:
        """The mission is over, with `status` (its last goal's, `interrupted` between
        goals, or `server_error` with its `reason` when it could not start): the record's
        last write, the pictures, and the world released.  Once."""
        drawn = False
        try:
            if self.trace is not None:
                try:
                    self.trace.close()
                except OSError:  # a full disk: the trace keeps its whole lines
                    cut_to_last_line(Path(self.trace.name))
            if self.observer is not None:  # first: its finishing counts in the summary
                self.observer.end()
            self.final_summary = self.summary(status, reason)
            if self.out_dir is not None:
                if self._reserve is not None:  # its room, given back just for it
                    self._reserve.release()
                write_atomically(self.out_dir / "summary.json",
                                 json.dumps(self.final_summary.to_json(), indent=2) + "\n")
                if self.pictures is not None and self.robot is not None \
                        and shutil.disk_usage(self.out_dir).free >= PICTURES_ROOM_BYTES:
                    path = list(self.robot.truth.path) if self.has_truth else []
                    self.pictures.draw(self.out_dir, self.scenario,
                                       [(box, placed) for _, box, placed in self.world.obstacles],
                                       path, self.events, status)
                    drawn = True
        finally:
            if self.snapshots and not drawn:  # the drawing process's copy of the world goes
                self.pictures.forget(self.out_dir)
            if self._reserve is not None:
                self._reserve.release()
            if self.world is not None:
                self.world.close()

    def summary(self, status: str | None, reason: str | None = None) -> Summary:
        """One goal's summary as it is, for a mission of one; else the mission's, with a
        row per goal (`status` None: under way)."""
        if not self.scenario.is_mission and self.goal_summaries:
            return self.goal_summaries[0]
        rows = self.goal_summaries
        reached = [row for row in rows if row.reached]
        wall = time.perf_counter() - self.started_wall
        return MissionSummary(
            scenario=self.scenario.name, seed=self.scenario.seed,
            goals=list(self.scenario.goals),
            status=status or "under_way",
            reached=len(reached) == len(self.scenario.goals),
            goals_reached=len(reached),
            decisions=sum(row.decisions for row in rows),
            robot_time_s=0.0 if self.robot is None else round(self.robot.time_s(), 3),
            wall_time_s=round(wall, 3),
            path_length_m=round(self.robot.truth.path_length_m, 4) if self.has_truth else None,
            odometry_heading_error_deg=rounded(odometry_heading_error_deg(self), 2),
            collisions=len(self.robot.truth.collisions) if self.has_truth else None,
            contacts=contact_counts(self),
            noise_scale=self.scenario.noise_scale,
            per_goal=[row.row() for row in rows],
            events=self.events,
            program=self.program,
            reason=reason,
        )

    def decided(self) -> None:
        """A decision was recorded: the run goes on, and the snapshot taken since the last
        is rendered now (one taken after the last decision goes with the pictures)."""
        if self.out_dir is not None and self.pictures is not None:
            self.pictures.render_held(self.out_dir)

    def snapshot(self, key: str) -> None:
        """A third-person picture for figure.png, once per kind of moment: the world's
        pose now, rendered by the drawing process while the run goes on."""
        if self.out_dir is not None and self.pictures is not None and key not in self.snapshots:
            pose = self.world.snapshot()
            if pose is not None:  # None: the world renders elsewhere (a ROS node)
                self.snapshots.append(key)
                self.pictures.snapshot(self.out_dir, self.scenario, key, pose)



def rounded(value: float | None, digits: int) -> float | None:
    """A record's number, or None where it is not known (a real robot's truth)."""
    return None if value is None else round(value, digits)


def odometry_heading_error_deg(mission: Mission) -> float | None:
    """How far the odometry heading is from the truth (slip, scrapes, drift)."""
    truth = None if mission.robot is None else mission.robot.true_pose()
    if truth is None:
        return None
    yaw = truth[2]
    believed = mission.robot.odometry().heading_deg + mission.scenario.robot.yaw_deg
    return normalize_degrees(yaw - believed)


def contact_counts(mission: Mission) -> dict | None:
    """How many contacts began, per part of the body and per thing touched (None: no
    simulator tells)."""
    if not mission.has_truth:
        return None
    parts: dict[str, int] = {}
    things: dict[str, int] = {}
    contacts = mission.robot.truth.contacts
    for _, part, body in contacts:
        parts[part] = parts.get(part, 0) + 1
        name = mission.world.body_name(body)
        things[name] = things.get(name, 0) + 1
    return {"total": len(contacts), "by_part": parts, "by_object": things}
