"""The executor of one goal: the atomic actions on a Q.bo in a scenario's world.

It answers the decider's operators with the atomic actions (actions/atomic.py), fires
the scenario's events, decides when the goal is reached (by ground truth where the body
has it, for scoring only, else by what the robot senses: actions/sensed_end.py; the
sensor blocks carry odometry and the obstacle flag).  What happened is written down by
the goal's record (actions/goal_record.py: trace lines, events, the summary).

A scenario is a mission (the protocol, Missions): its goals in order, each one episode.
actions/mission.py's `Mission` holds what outlives a goal (the world, the robot and
its odometry, the echo memory, the events, the record); a `GoalExecutor` is one goal of
it, and `next_goal()` continues the mission from where the robot stands.  A
single-target scenario is a mission of one goal, and its record is what it always was.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path

from classifier.recognizer import Recognizer
from server.actions.atomic import OBSTACLE_THRESHOLD_M, forward_qbo, looking_qbo, search_qbo
from server.actions.executor import (
    ActionEnd,
    EndStatus,
    EpisodeResult,
    OperatorName,
    Outcome,
    SensorBlock,
    Sighting,
)
from server.actions.goal_record import GoalRecord
from server.actions.mission import Mission, rounded
from server.actions.picture_queue import PictureQueue
from server.actions.sensed_end import sensed_reached
from server.actions.summary import GoalSummary
from server.actions.watch import RunObserver
from sim.bodies import IN_PROCESS, BodySpec
from sim.geometry import world_from_odometry
from sim.looks import HOME
from sim.robot import Robot
from sim.scenario import Box, Scenario


class GoalExecutor:
    """The Executor of actions/executor.py for one goal of a mission, on the mission's
    body (this process's PyBullet, or a Q.bo over ROS): `start()` gives a new mission's
    first goal, `next_goal()` the one after."""

    def __init__(self, mission: Mission, goal_index: int):
        """Goal `goal_index` of `mission` (start() makes the first), from where the robot
        stands."""
        self.mission = mission
        self.scenario = mission.scenario
        self.recognizer = mission.recognizer
        self.world, self.robot, self.body = mission.world, mission.robot, mission.body
        self.observer = mission.observer
        self.echoes = mission.echoes
        self.goal_index = goal_index
        self.goal = self.scenario.goals[goal_index]
        self.record = GoalRecord(mission, goal_index)
        self._sighting: Sighting | None = None  # the last look's, while driving toward it
        self._sighted_at = (0.0, 0.0)  # where the robot was (odometry) when it looked
        self._sensed_end: dict | None = None  # when the sensed criterion first said so
        self.decisions = 0
        self.operators: list[str] = []  # every action performed, as its operator
        self._search_side = 0  # the side search_Qbo last went round an obstacle (+1 left)
        self.final_summary: GoalSummary | None = None  # set by finish()
        self._last_look: dict | None = None
        self._saw_target = False
        self._targets_found = 0
        self._sonar = self.body.sonar_ranges()
        self._obstacle = min(self._sonar) < OBSTACLE_THRESHOLD_M
        if goal_index > 0:
            self._event("goal_started")

    @classmethod
    def start(cls, scenario: Scenario, recognizer: Recognizer, out_dir: Path | None, *,
              body: BodySpec = IN_PROCESS, pictures: PictureQueue | None = None,
              observer: RunObserver | None = None, program: Path | None = None
              ) -> GoalExecutor:
        """A new mission of `scenario` (its world built, its record begun in `out_dir`):
        the executor of its first goal.  `body`: which body (sim/bodies.py), PyBullet in
        this process unless it says otherwise."""
        return cls(Mission(scenario, recognizer, out_dir, body=body, pictures=pictures,
                           observer=observer, program=program), 0)

    @property
    def mission_over(self) -> bool:
        """After finish(): no goal follows this one (the last, or this one unreached)."""
        return self.mission.over

    def next_goal(self) -> GoalExecutor | None:
        """After finish(): the executor of the mission's next goal, starting where the
        robot stands with the odometry running on; None once the mission is over."""
        if self.mission.over:
            return None
        return GoalExecutor(self.mission, self.goal_index + 1)

    # ----------------------------------------------------------- the Executor protocol

    def robot_time_s(self) -> float:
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
        if self.goal == HOME:  # the protocol, Missions: there is nothing to see of home
            self._last_look = {"found": False, "direction_deg": 0.0, "range_m": None,
                               "images": 0, "duration_s": 0.0}
            self._sighting = Sighting(False, 0.0)
            return self._sighting
        sighting, outcome = looking_qbo(self.body, self.recognise)
        self.sighted(sighting, outcome.detail["images"], outcome.duration_s)
        return sighting

    def sighted(self, sighting: Sighting, images: int = 1, duration_s: float = 0.0) -> None:
        """What a look saw (looking_qbo's, or a decider's own eye on the body: `images`
        shown to the recogniser over `duration_s` robot seconds): the events it begins
        (target found or lost, and what an event places when the target is first seen),
        and the sighting a sensed end and a drive toward it go by."""
        found = sighting.found
        self._last_look = {"found": found, "direction_deg": sighting.direction_deg,
                           "range_m": sighting.range_m, "images": images,
                           "duration_s": duration_s}
        if found and not self._saw_target:
            self._targets_found += 1
            self._event("target_found",
                        "target_found" if self._targets_found == 1 else "target_found_again")
            if self._targets_found == 1:
                self._fire("target_first_seen")
            else:  # one of these a sighting, so that each falls ahead of the robot anew
                self._fire("target_seen_again", at_most=1)
        elif not found and self._saw_target:
            self._event("target_lost")
        self._saw_target = found
        self._sighting = sighting
        odo = self.robot.odometry()
        self._sighted_at = (odo.x_m, odo.y_m)

    def forward_qbo(self, direction_deg: float) -> SensorBlock:
        block = self.perform(f"forward_Qbo({direction_deg})",
                             lambda robot: forward_qbo(robot, direction_deg, self.echoes))
        if not block.obstacle:
            self._search_side = 0  # a free step: whatever was being gone round is passed
        return block

    def search_qbo(self, direction_deg: float) -> SensorBlock:
        def search(robot: Robot) -> Outcome:
            mission = self.mission
            outcome = search_qbo(robot, direction_deg, self._search_side, self.echoes,
                                 mission.scan_sign)
            mission.scan_sign = -mission.scan_sign
            self._search_side = outcome.detail.get("side", self._search_side)
            return outcome

        return self.perform(f"search_Qbo({direction_deg})", search)

    def perform(self, name: str, move: Callable[[Robot], Outcome]) -> SensorBlock:
        """Run one move on the robot as a decision: new motor gains, the trace, events.
        The atomic actions come through here, and so do the baselines' own moves."""
        self.robot.begin_action(name)
        return self._after(move(self.body), name)

    def end_status(self) -> EndStatus | None:
        sensed = self._sensed_reached()
        distance = self.record.distance_to_target()
        if sensed and self._sensed_end is None:  # compared with the truth, where known
            self._sensed_end = {"decision": self.decisions,
                                "true_distance_m": rounded(distance, 4)}
        reached = sensed if distance is None \
            else distance <= self.scenario.limits.reach_distance_m
        if reached:
            return EndStatus.REACHED
        if self.record.robot_time_s() >= self.scenario.limits.max_robot_time_s:
            return EndStatus.BUDGET_EXHAUSTED
        return None

    def finish(self, result: EpisodeResult) -> None:
        """This goal is over: its summary joins the mission's; the mission ends with it
        unless it was reached and another goal follows."""
        if result.status == EndStatus.REACHED:
            self._event("reached")
        self.final_summary = self.record.summary(result, self._sensed_end)
        self.mission.goal_ended(self.final_summary)

    def _sensed_reached(self) -> bool:
        """A real robot's criterion, with no ground truth (actions/sensed_end.py)."""
        odo = self.robot.odometry()
        return sensed_reached(self.goal, self._sighting, self._sighted_at,
                              (odo.x_m, odo.y_m, odo.heading_deg), self._sonar,
                              self.scenario.limits.reach_distance_m)

    def _after(self, outcome: Outcome, operator: str) -> SensorBlock:
        self.decisions += 1
        if outcome.action != OperatorName.FORWARD:  # a look's sighting holds while driving to it
            self._sighting = None
        self.operators.append(operator)
        block = self.sense()
        if outcome.found_obstacle:
            block = replace(block, obstacle=True)
        if block.obstacle and not self._obstacle:
            self._event("obstacle_found")
        elif not block.obstacle and self._obstacle and outcome.action == OperatorName.SEARCH:
            self._event("obstacle_avoided")
        self._obstacle = block.obstacle
        self.record.decision(self.decisions, operator, outcome, block, self._sonar,
                             self._last_look)
        self._last_look = None
        return block

    def recognise(self, image):
        """The eye on one camera image (the goal's target), timed for the summary and
        shown to the observer."""
        started = time.perf_counter()
        detection = self.recognizer.detect(image, self.goal)
        self.mission.recognition_s += time.perf_counter() - started
        if self.observer is not None:
            self.observer.image(self.robot.time_s(), image, detection)
        return detection

    def _event(self, kind: str, picture: str | None = None) -> None:
        self.record.event(kind, self.decisions, picture)

    def _fire(self, when: str, at_most: int | None = None) -> None:
        """Place the obstacles of the events that happen now, `ahead` and `lateral` of
        where the robot is (its true pose) on the line to the target.  In a real world
        the operator places it: the request is printed, and sent to the world (which a
        simulated Q.bo standing on its own honours, at the robot's believed pose)."""
        pending = self.mission.pending_events
        for event in [e for e in pending if e.when == when][:at_most]:
            pending.remove(event)
            x, y = self.robot.true_pose()[:2] if self.mission.has_truth else self._believed_xy()
            tx, ty = self.record.goal_position
            heading = math.atan2(ty - y, tx - x)
            cx = x + event.ahead * math.cos(heading) - event.lateral * math.sin(heading)
            cy = y + event.ahead * math.sin(heading) + event.lateral * math.cos(heading)
            box = Box(cx, cy, event.size, math.degrees(heading))
            if not self.mission.has_truth:
                print(f"qbo serve: {when}: place the scenario's obstacle now, "
                      f"{event.ahead:g} m ahead of the robot toward the target and "
                      f"{event.lateral:g} m to its left (at x {cx:.2f} m, y {cy:.2f} m)",
                      flush=True)
                self.world.add_obstacle(box, placed=True)
                self._event("obstacle_to_place")
                continue
            body = self.world.add_obstacle(box, placed=True)
            if self.observer is not None:
                self.observer.obstacle_placed(self.robot.time_s(), self.world.body_name(body), box)
            self._event("obstacle_placed")

    def _believed_xy(self) -> tuple[float, float]:
        """Where the odometry puts the robot in the world (m)."""
        start, odometry = self.scenario.robot, self.robot.odometry()
        return world_from_odometry(start.x, start.y, start.yaw_deg, odometry.x_m, odometry.y_m)
