"""The executor of a simulated episode: the atomic actions on a Q.bo in a scenario world.

It answers the decider's operators with the atomic actions (actions/atomic.py), fires
the scenario's events, decides when the target is reached (ground truth, for scoring
only: the sensor blocks carry odometry and the obstacle flag), and writes the record:
trace.jsonl (one line per decision) and summary.json, each written so that an
interrupted run leaves no half file; the pictures are drawn off the episode's path
(actions/pictures.py's PictureQueue).
"""

from __future__ import annotations

import json
import math
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from classifier.recognizer import Recognizer
from server.actions.atomic import OBSTACLE_THRESHOLD_M, forward_qbo, looking_qbo, search_qbo
from server.actions.echoes import EchoMemory
from server.actions.executor import (
    ActionEnd,
    EndStatus,
    EpisodeResult,
    Outcome,
    SensorBlock,
    Sighting,
)
from server.actions.watch import EpisodeObserver, WatchedRobot
from sim.disturbances import Disturbances
from sim.files import write_atomically
from sim.geometry import normalize_degrees
from sim.qbo import SimQbo
from sim.robot import Robot
from sim.scenario import Box, Scenario
from sim.world import World

if TYPE_CHECKING:  # drawing imports matplotlib: only a server that draws loads it
    from server.actions.pictures import PictureQueue


class SimExecutor:
    """The Executor of actions/executor.py on a simulated Q.bo in `scenario`'s world."""

    def __init__(self, scenario: Scenario, recognizer: Recognizer, out_dir: Path | None, *,
                 gui: bool = False, pictures: PictureQueue | None = None,
                 observer: EpisodeObserver | None = None):
        self.scenario = scenario
        # trajectory.png and figure.png, drawn by this queue (None: no pictures, and no
        # snapshots taken for them)
        self.pictures = pictures
        self.recognizer = recognizer
        self.out_dir = out_dir
        self.world = World(scenario, gui=gui)
        self.robot = SimQbo(self.world, scenario.robot,
                            Disturbances(scenario.seed, scenario.noise_scale))
        for _ in range(5):  # settle on the floor before the first sensor block
            self.robot.tick()
        self.robot.reset_odometry()  # PROTOCOL.md: 0.0 at the start pose of an episode
        # the Robot the actions (and the baselines) drive: watched when someone observes
        self.observer = observer
        self.body: Robot = self.robot
        if observer is not None:
            watched = WatchedRobot(self.robot, observer, self.robot.true_pose)
            observer.begin(scenario, [(self.world.body_name(body), box)
                                      for body, box, _ in self.world.obstacles],
                           self.robot.time_s())
            watched.observe_tick()
            self.body = watched
        self._started_wall = time.perf_counter()
        self._pending_events = list(scenario.events)
        self.events: list[dict] = []
        self.decisions = 0
        self.operators: list[str] = []  # every action performed, as its operator
        self._search_side = 0  # the side search_Qbo last went round an obstacle (+1 left)
        self.echoes = EchoMemory()  # what the last scans saw, for the next actions
        self._scan_sign = 1  # search_Qbo's scans turn left and right in turn
        self.final_summary: dict | None = None  # set by finish()
        self.recognition_s = 0.0
        self._last_look: dict | None = None
        self._saw_target = False
        self._targets_found = 0
        self._sonar = self.body.sonar_ranges()
        self._obstacle = min(self._sonar) < OBSTACLE_THRESHOLD_M
        self.snapshots: list[tuple[str, object]] = []
        self._contacts_traced = 0  # robot.contacts already written to the trace
        self._trace = None
        if out_dir is not None:
            out_dir.mkdir(parents=True, exist_ok=True)
            self._trace = (out_dir / "trace.jsonl").open("w", encoding="utf-8", buffering=1)
            self._snapshot("start")

    # ----------------------------------------------------------- the Executor protocol

    def sim_time_s(self) -> float:
        return self.robot.time_s()

    def sense(self) -> SensorBlock:
        odo = self.robot.odometry()
        # one sonar reading, kept for the trace: the record must not draw sonar noise
        # of its own, or recording would change the run
        self._sonar = self.body.sonar_ranges()
        return SensorBlock(odo.heading_deg, odo.x_m, odo.y_m,
                           min(self._sonar) < OBSTACLE_THRESHOLD_M)

    def none(self) -> SensorBlock:
        return self._after(Outcome("none", ActionEnd.NOTHING), "none")

    def looking_qbo(self) -> Sighting:
        sighting, outcome = looking_qbo(self.body, self._recognise)
        found = sighting.found
        self._last_look = {"found": found, "direction_deg": sighting.direction_deg,
                           "range_m": sighting.range_m, "images": outcome.detail["images"],
                           "duration_s": outcome.duration_s}
        if found and not self._saw_target:
            self._targets_found += 1
            self._event("target_found",
                        "target_found" if self._targets_found == 1 else "target_found_again")
            self._fire("target_first_seen")
        elif not found and self._saw_target:
            self._event("target_lost")
        self._saw_target = found
        return sighting

    def forward_qbo(self, direction_deg: float) -> SensorBlock:
        block = self.perform(f"forward_Qbo({direction_deg})",
                             lambda robot: forward_qbo(robot, direction_deg, self.echoes))
        if not block.obstacle:
            self._search_side = 0  # a free step: whatever was being gone round is passed
        return block

    def search_qbo(self, direction_deg: float) -> SensorBlock:
        def search(robot: Robot) -> Outcome:
            outcome = search_qbo(robot, direction_deg, self._search_side, self.echoes,
                                 self._scan_sign)
            self._scan_sign = -self._scan_sign
            self._search_side = outcome.detail.get("side", self._search_side)
            return outcome

        return self.perform(f"search_Qbo({direction_deg})", search)

    def perform(self, name: str, move: Callable[[Robot], Outcome]) -> SensorBlock:
        """Run one move on the robot as a decision: new motor gains, the trace, events.
        The atomic actions come through here, and so do the baselines' own moves."""
        self.robot.begin_action()
        return self._after(move(self.body), name)

    def end_status(self) -> EndStatus | None:
        if self.distance_to_target() <= self.scenario.limits.reach_distance_m:
            return EndStatus.REACHED
        if self.robot.time_s() >= self.scenario.limits.max_sim_time_s:
            return EndStatus.BUDGET_EXHAUSTED
        return None

    def finish(self, result: EpisodeResult) -> None:
        try:
            if result.status == EndStatus.REACHED:
                self._event("reached")
            if self._trace is not None:
                self._trace.close()
            if self.observer is not None:  # first: its finishing counts in the summary
                self.observer.end()
            self.final_summary = self.summary(result)
            if self.out_dir is not None:
                write_atomically(self.out_dir / "summary.json",
                                 json.dumps(self.final_summary, indent=2) + "\n")
                if self.pictures is not None:
                    self.pictures.draw(self.out_dir, self.scenario,
                                       [(box, placed) for _, box, placed in self.world.obstacles],
                                       list(self.robot.path), self.events, self.snapshots,
                                       result.status)
        finally:
            self.world.close()

    # ----------------------------------------------------------- record

    def distance_to_target(self) -> float:
        x, y, _ = self.robot.true_pose()
        return math.dist((x, y), self.scenario.target)

    def odometry_heading_error_deg(self) -> float:
        """How far the odometry heading is from the truth (slip, scrapes, drift)."""
        _, _, yaw = self.robot.true_pose()
        believed = self.robot.odometry().heading_deg + self.scenario.robot.yaw_deg
        return normalize_degrees(yaw - believed)

    def summary(self, result: EpisodeResult) -> dict:
        wall = time.perf_counter() - self._started_wall
        spent = {"physics": self.robot.wall_s["physics"], "camera": self.robot.wall_s["camera"],
                 "recognition": self.recognition_s,
                 "decision_program_and_protocol": result.client_wait_s,
                 "recording": 0.0 if self.observer is None else self.observer.busy_s}
        spent["other"] = wall - sum(spent.values())
        return {
            "scenario": self.scenario.name, "seed": self.scenario.seed,
            "status": result.status, "reached": result.status == EndStatus.REACHED,
            "decisions": result.decisions, "bad_lines": result.bad_lines,
            "sim_time_s": round(self.robot.time_s(), 3), "wall_time_s": round(wall, 3),
            "wall_time_split_s": {k: round(v, 3) for k, v in spent.items()},
            "path_length_m": round(self.robot.path_length_m, 4),
            "start_distance_m": round(math.dist((self.scenario.robot.x, self.scenario.robot.y),
                                                self.scenario.target), 4),
            "final_distance_m": round(self.distance_to_target(), 4),
            "odometry_heading_error_deg": round(self.odometry_heading_error_deg(), 2),
            "collisions": len(self.robot.collisions),
            "contacts": self._contact_counts(),
            "noise_scale": self.scenario.noise_scale,
            "events": self.events,
        }

    def _after(self, outcome: Outcome, operator: str) -> SensorBlock:
        self.decisions += 1
        self.operators.append(operator)
        block = self.sense()
        if outcome.found_obstacle:
            block = replace(block, obstacle=True)
        if block.obstacle and not self._obstacle:
            self._event("obstacle_found")
        elif not block.obstacle and self._obstacle and outcome.action == "search_Qbo":
            self._event("obstacle_avoided")
        self._obstacle = block.obstacle
        if self._trace is not None or self.observer is not None:
            x, y, yaw = self.robot.true_pose()
            left, right = self._sonar
            record = {
                "decision": self.decisions, "sim_time_s": round(self.robot.time_s(), 3),
                "truth": {"x_m": x, "y_m": y, "yaw_deg": yaw},
                "odometry": {"x_m": block.x_m, "y_m": block.y_m,
                             "heading_deg": block.direction_deg},
                "sonar_m": [left, right], "obstacle": block.obstacle, "look": self._last_look,
                "operator": operator, "ended_by": outcome.ended_by,
                "moved_m": round(outcome.moved_m, 4), "action_s": round(outcome.duration_s, 3),
                "detail": outcome.detail, "distance_to_target_m": self.distance_to_target(),
                "contacts": self._new_contacts(),
            }
            if self._trace is not None:
                self._trace.write(json.dumps(record) + "\n")
            if self.observer is not None:
                self.observer.decision(self.robot.time_s(), record)
        self._last_look = None
        return block

    def _contact_counts(self) -> dict:
        """How many contacts began, per part of the body and per thing touched."""
        parts: dict[str, int] = {}
        things: dict[str, int] = {}
        for _, part, body in self.robot.contacts:
            parts[part] = parts.get(part, 0) + 1
            name = self.world.body_name(body)
            things[name] = things.get(name, 0) + 1
        return {"total": len(self.robot.contacts), "by_part": parts, "by_object": things}

    def _new_contacts(self) -> list[dict]:
        """The contacts that began since the last decision: when, which part of the body,
        with what (a contact is a defect of the actions: issue 11)."""
        new = self.robot.contacts[self._contacts_traced:]
        self._contacts_traced = len(self.robot.contacts)
        return [{"t_s": round(t, 2), "part": part, "with": self.world.body_name(body)}
                for t, part, body in new]

    def _recognise(self, image):
        started = time.perf_counter()
        detection = self.recognizer.detect(image)
        self.recognition_s += time.perf_counter() - started
        if self.observer is not None:
            self.observer.image(self.robot.time_s(), image, detection)
        return detection

    def _event(self, kind: str, picture: str | None = None) -> None:
        """Record an event (where the robot truly was), with a snapshot the first time."""
        x, y, _ = self.robot.true_pose()
        self.events.append({"decision": self.decisions,
                            "sim_time_s": round(self.robot.time_s(), 3), "kind": kind,
                            "x_m": round(x, 4), "y_m": round(y, 4)})
        if self.observer is not None:
            self.observer.event(self.robot.time_s(), self.events[-1])
        self._snapshot(picture or kind)

    def _snapshot(self, key: str) -> None:
        """A third-person picture for figure.png, once per kind of moment."""
        if self.out_dir is not None and self.pictures is not None \
                and key not in {k for k, _ in self.snapshots}:
            self.snapshots.append((key, self.world.snapshot()))

    def _fire(self, when: str) -> None:
        """Place the obstacles of the events that happen now (ground truth geometry)."""
        for event in [e for e in self._pending_events if e.when == when]:
            self._pending_events.remove(event)
            x, y, _ = self.robot.true_pose()
            tx, ty = self.scenario.target
            heading = math.atan2(ty - y, tx - x)
            cx = x + event.ahead * math.cos(heading) - event.lateral * math.sin(heading)
            cy = y + event.ahead * math.sin(heading) + event.lateral * math.cos(heading)
            box = Box(cx, cy, event.size, math.degrees(heading))
            body = self.world.add_obstacle(box, placed=True)
            if self.observer is not None:
                self.observer.obstacle_placed(self.robot.time_s(), self.world.body_name(body), box)
            self._event("obstacle_placed")
