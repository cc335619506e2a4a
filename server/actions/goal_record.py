"""The record of one goal: its trace lines, its events and its summary.

A goal's executor (actions/goal_executor.py) decides and acts; this writes down what
happened, into the mission's record (actions/mission.py): one trace.jsonl line per
decision, the mission's event list (with a snapshot for figure.png the first time each
kind happens), the observer's copy of both (the MCAP file, the live view), and the
goal's summary.  Each write that two places hold (the trace and the observer, the
events and the observer) is made while signals are deferred, so that an interrupted
run leaves the same decisions and events in every file.

The goal's counts start where the goal did: its robot time, path and wall-time split
from its own start, the first goal's from the world's (its settling included), as a
single-target run always counted.
"""

from __future__ import annotations

import json
import math
import time

from server.actions.executor import EndStatus, EpisodeResult, Outcome, SensorBlock
from server.actions.mission import (
    Mission,
    contact_counts,
    odometry_heading_error_deg,
    rounded,
)
from server.actions.summary import GoalSummary
from sim.host.files import cannot_write
from sim.host.stopping import deferred


class GoalRecord:
    """What one goal of `mission` leaves in the mission's record.

    Made once, when the goal starts; `decision` and `event` are called as they happen,
    `summary` once, when the goal is over."""

    def __init__(self, mission: Mission, goal_index: int):
        self.mission = mission
        self.robot = mission.robot
        self.goal = mission.scenario.goals[goal_index]
        self.goal_position = mission.scenario.goal_position(self.goal)
        self._started_wall = time.perf_counter()
        self.started_s = 0.0 if goal_index == 0 else self.robot.time_s()
        self._started_path_m = 0.0 if goal_index == 0 or not mission.has_truth \
            else self.robot.truth.path_length_m
        # physics, camera, recognition, recording so far: the split counts from here too
        self._spent_before = {} if goal_index == 0 else self._spent_so_far()
        self._events_before = len(mission.events)
        self.start_distance_m = self.distance_to_target()

    def robot_time_s(self) -> float:
        """Robot seconds since the goal started."""
        return self.robot.time_s() - self.started_s

    def distance_to_target(self) -> float | None:
        """From the robot's true centre to the goal's place (a target's centre, or home);
        None on a real robot, which has no ground truth."""
        truth = self.robot.true_pose()
        if truth is None:
            return None
        return math.dist(truth[:2], self.goal_position)

    def decision(self, number: int, operator: str, outcome: Outcome, block: SensorBlock,
                 sonar_m: tuple[float, float], look: dict | None) -> None:
        """Decision `number` is over: its trace line, to the file and the observer."""
        mission = self.mission
        if mission.trace is None and mission.observer is None:
            return
        truth = self.robot.true_pose()
        left, right = sonar_m
        line = {
            "goal": self.goal, "decision": number,
            "sim_time_s": round(self.robot.time_s(), 3),
            "truth": None if truth is None
            else {"x_m": truth[0], "y_m": truth[1], "yaw_deg": truth[2]},
            "odometry": {"x_m": block.x_m, "y_m": block.y_m,
                         "heading_deg": block.direction_deg},
            "sonar_m": [left, right], "obstacle": block.obstacle, "look": look,
            "operator": operator, "ended_by": outcome.ended_by,
            "moved_m": round(outcome.moved_m, 4), "action_s": round(outcome.duration_s, 3),
            "detail": outcome.detail, "distance_to_target_m": self.distance_to_target(),
            "contacts": self._new_contacts(),
        }
        with deferred():
            if mission.trace is not None:
                try:
                    mission.trace.write(json.dumps(line) + "\n")
                except OSError as exc:  # a full disk: the run ends, the trace is cut
                    raise cannot_write(mission.trace.name, exc) from exc
            if mission.observer is not None:
                mission.observer.decision(self.robot.time_s(), line)
        mission.decided()

    def event(self, kind: str, decisions: int, picture: str | None = None) -> None:
        """An event after `decisions` decisions, where the robot truly was (if known),
        with a snapshot named `picture` (default: `kind`) the first time."""
        truth = self.robot.true_pose()
        mission = self.mission
        with deferred():
            mission.events.append({"goal": self.goal, "decision": decisions,
                                   "sim_time_s": round(self.robot.time_s(), 3), "kind": kind,
                                   "x_m": None if truth is None else round(truth[0], 4),
                                   "y_m": None if truth is None else round(truth[1], 4)})
            if mission.observer is not None:
                mission.observer.event(self.robot.time_s(), mission.events[-1])
        mission.snapshot(picture or kind)

    def summary(self, result: EpisodeResult, sensed_end: dict | None) -> GoalSummary:
        """The goal's summary.json row, once it is over (`sensed_end`: when the sensed
        criterion first said it was reached, and the true distance then)."""
        mission = self.mission
        scenario = mission.scenario
        wall = time.perf_counter() - self._started_wall
        spent = {key: value - self._spent_before.get(key, 0.0)
                 for key, value in self._spent_so_far().items()}
        spent["decision_program_and_protocol"] = result.client_wait_s
        spent["other"] = wall - sum(spent.values())
        return GoalSummary(
            scenario=scenario.name, seed=scenario.seed, goal=self.goal,
            status=result.status, reached=result.status == EndStatus.REACHED,
            decisions=result.decisions, bad_lines=result.bad_lines,
            robot_time_s=round(self.robot_time_s(), 3),
            wall_time_s=round(wall, 3),
            wall_time_split_s={k: round(v, 3) for k, v in spent.items()},
            path_length_m=None if not mission.has_truth
            else round(self.robot.truth.path_length_m - self._started_path_m, 4),
            start_distance_m=rounded(self.start_distance_m, 4),
            final_distance_m=rounded(self.distance_to_target(), 4),
            odometry_heading_error_deg=rounded(odometry_heading_error_deg(mission), 2),
            collisions=len(self.robot.truth.collisions) if mission.has_truth else None,
            contacts=contact_counts(mission),
            noise_scale=scenario.noise_scale,
            sensed_reached=sensed_end,
            events=mission.events[self._events_before:],
            ros_timing=self.robot.timing(),
            program=mission.program,
            reason=result.reason or None,
        )

    def _spent_so_far(self) -> dict[str, float]:
        """Wall seconds the mission has spent so far, per part (its clocks run on)."""
        observer = self.mission.observer
        return {**self.robot.wall_s,  # the body's: physics and camera, or waiting on ROS
                "recognition": self.mission.recognition_s,
                "recording": 0.0 if observer is None else observer.busy_s}

    def _new_contacts(self) -> list[dict]:
        """The contacts that began since the last decision: when, which part of the body,
        with what (a contact is a defect of the actions: issue 11)."""
        mission = self.mission
        if not mission.has_truth:
            return []
        contacts = self.robot.truth.contacts
        new = contacts[mission.contacts_traced:]
        mission.contacts_traced = len(contacts)
        return [{"t_s": round(t, 2), "part": part, "with": mission.world.body_name(body)}
                for t, part, body in new]
