"""`qbo serve`: the action server on a scenario, one episode per connection.

A mission's goals (the protocol's Missions) are one connection each in one world; a new
mission, in a new world, begins with the next connection once one is over
(wire/serving.py's MissionGoals).  The record's pictures are drawn in a background
process, so the next client is answered at once.  `ServeOptions` is what its command line
says, to and from its flags in one place (`qbo run` starts it with `argv()`).
"""

from __future__ import annotations

import argparse
import contextlib
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from server.cli_values import display_needed
from server.ros.client.options import RosOptions
from server.wire.handshake import Handshake
from sim.bodies import BodySpec
from sim.errors import RecordError, UsageError
from sim.host.stopping import deferred
from sim.scenario import Scenario

if TYPE_CHECKING:
    from server.ros.errors import RobotLost

# the actions, the listener and the transcript are imported where they are used, not
# here: `qbo run` imports this module for ServeOptions, and starts its server 15 ms sooner

LISTENING = "qbo serve: listening on"
LIVE = "qbo serve: live view on"


@dataclass(frozen=True)
class LiveOptions:
    """`qbo serve --live`: where the Foxglove WebSocket server listens, and the pace
    (robot seconds per wall second) the runs are held to; None: not held, the
    robot's own clock sets it (a ROS robot, real or simulated)."""

    host: str = "127.0.0.1"
    port: int = 8765  # Foxglove's default
    pace: float | None = 1.0


@dataclass(frozen=True)
class ServeOptions:
    """How `qbo serve` serves: where it listens, what it records, what it drives."""

    host: str = "127.0.0.1"
    port: int = 0  # 0: a free port, said on stdout (LISTENING)
    out: Path | None = None  # each run's record, when given
    runs: int | None = None  # runs (missions) to serve before it exits; None: until stopped
    gui: bool = False  # PyBullet's window
    idle_timeout_s: float = 300.0  # a silent client is dropped after this
    allow_remote: bool = False  # listen on an address that is not loopback
    mcap: bool = True  # run.mcap in each record
    pictures: bool = True  # trajectory.png and figure.png in each record
    live: LiveOptions | None = None  # a Foxglove WebSocket server streams every run
    ros: RosOptions | None = None  # the robot over ROS 1 (server/ros)
    program: Path | None = None  # the decision program that will connect, when known
    handshake: Handshake | None = field(default=None, compare=False)  # --ready-fd's

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> ServeOptions:
        """From `qbo serve`'s parsed flags (the handshake apart: the caller makes it
        first, so that a bad flag is said on it too); UsageError names a bad one."""
        ros = RosOptions.from_args(args)
        if args.gui:
            display_needed("--gui")
        if args.live_speed is not None and args.live_speed <= 0:
            raise UsageError(f"--live-speed must be positive, got {args.live_speed:g}")
        if args.live_speed is not None and ros is not None:
            raise UsageError("--live-speed: with --robot ros the robot's own clock sets the "
                             "pace (--real-time-factor for the simulated one)")
        pace = None if ros is not None else args.live_speed or 1.0
        live = LiveOptions(args.host, args.live_port, pace) if args.live else None
        return cls(args.host, args.port, args.out, runs=args.runs, gui=args.gui,
                   idle_timeout_s=args.idle_timeout, allow_remote=args.allow_remote,
                   mcap=not args.no_mcap, pictures=not args.no_pictures, live=live, ros=ros,
                   program=args.record_program)

    def argv(self) -> list[str]:
        """The flags that make these options again (but the handshake's descriptor)."""
        flags = ["--host", self.host, "--port", str(self.port),
                 "--idle-timeout", repr(self.idle_timeout_s)]
        for flag, value in (("--out", self.out), ("--runs", self.runs),
                            ("--record-program", self.program)):
            flags += [] if value is None else [flag, str(value)]
        for flag, given in (("--gui", self.gui), ("--allow-remote", self.allow_remote),
                            ("--no-mcap", not self.mcap), ("--no-pictures", not self.pictures)):
            flags += [flag] if given else []
        if self.live is not None:
            flags += ["--live", "--live-port", str(self.live.port)]
            flags += [] if self.live.pace is None else ["--live-speed", repr(self.live.pace)]
        return flags + ([] if self.ros is None else self.ros.argv())


def serve(scenario: Scenario, options: ServeOptions) -> int:
    """One mission per connection, until `options.runs` are over or a stop.  With
    `options.ros`, the robot is driven over ROS 1 (server/ros): a simulated Q.bo node
    that stays up from the start, its world reset for each mission, or the real robot of
    ROS_MASTER_URI.  `options.program` goes into the records' metadata.  Returns how
    many runs lost their robot (each still left a whole record)."""
    from classifier.recognizer import load_or_train

    recognizer = load_or_train("svm")
    with contextlib.ExitStack() as stack:
        ros = options.ros
        session = None if ros is None else stack.enter_context(ros_session(ros))
        server = _Server(scenario, recognizer, options, session)
        server.serve()
        return server.lost


def ros_session(ros: RosOptions):
    """This process's node on a master: its own (with --ros-sim), else ROS_MASTER_URI's."""
    from server.ros.client.session import RosSession, ros_available
    from server.ros.errors import RosSetupError

    missing = ros_available()
    if missing is not None:
        raise RosSetupError(missing)
    return RosSession(own_master=ros.simulate)


class _Server:
    """One `qbo serve`: its listener, its missions, their records and viewers."""

    def __init__(self, scenario: Scenario, recognizer, options: ServeOptions, session):
        from server.actions.picture_queue import PictureQueue
        from server.wire.listener import ActionServer
        from server.wire.serving import MissionGoals

        self.scenario, self.recognizer, self.options = scenario, recognizer, options
        self.session, ros = session, options.ros
        if ros is not None and ros.simulate:  # up before the first client: /clock runs
            session.standing_sim(scenario, ros.interface_file, ros.real_time_factor,
                                 lockstep=ros.lockstep)
        self.body = BodySpec("sim", {"gui": options.gui}) if ros is None \
            else BodySpec("ros", {"session": session, "options": ros})
        self.listener = ActionServer(options.host, options.port,
                                     allow_remote=options.allow_remote)
        where = '' if ros is None else ', robot over ROS at ' + session.master_uri
        print(f"{LISTENING} {self.listener.address[0]}:{self.listener.address[1]} "
              f"(scenario {scenario.name}, seed {scenario.seed}{where})", flush=True)
        self.pictures = PictureQueue()
        # a real robot's record has no truth to draw
        self.drawn = self.pictures if options.pictures and (ros is None or ros.simulate) \
            else None
        self.view = None if options.live is None else start_live_view(options.live,
                                                                       options.allow_remote)
        if options.handshake is not None:
            options.handshake.ready(self.listener.address,
                                    None if self.view is None else self.view.address)
        self.goals = MissionGoals(self._new_mission, options.runs)
        self.lost = 0  # runs whose robot stopped answering

    def _folder(self) -> Path | None:
        out, runs = self.options.out, self.options.runs
        return None if out is None else out if runs == 1 else out / f"run{self.goals.begun}"

    def _new_mission(self):
        """The first goal's executor of a new mission, in a fresh world."""
        from server.actions.goal_executor import GoalExecutor
        from server.foxglove.recorder import RunDescription, mcap_recorder

        folder = self._folder()
        mcap_path = None if folder is None or not self.options.mcap else folder / "run.mcap"
        about = RunDescription(self.scenario, self.options.program,
                               robot="sim" if self.options.ros is None else "ros")
        recorder = self.view.recorder(mcap_path, about) if self.view is not None \
            else None if mcap_path is None else mcap_recorder(mcap_path, about)
        return GoalExecutor.start(self.scenario, self.recognizer, folder, body=self.body,
                                  pictures=self.drawn, observer=recorder,
                                  program=self.options.program)

    def _episode(self, conn) -> None:
        from server.actions.executor import EndStatus, EpisodeResult
        from server.ros.errors import RobotLost  # imports no ROS
        from server.wire.serving import serve_episode
        from server.wire.transcript import Transcript, transcript_name

        scenario, executor, transcript = self.scenario, None, None
        try:
            with deferred():  # a world half built would leave half files: a stop waits
                executor = self.goals.popleft()
                if executor is None:  # the last mission is over: nobody more to serve
                    self.listener.close()
                    return
                folder = executor.mission.out_dir
                recorder = executor.observer
                transcript = Transcript(
                    None if folder is None else folder / transcript_name(scenario.goals,
                                                                         executor.goal_index),
                    executor.robot_time_s, listener=None if recorder is None else recorder.wire)
            result = serve_episode(conn, executor, transcript,
                                   max_decisions=scenario.limits.max_decisions,
                                   idle_timeout_s=self.options.idle_timeout_s)
        except RobotLost as lost:  # recorded as server_error; the next client, a fresh robot
            self._robot_lost(lost)
            return
        except RecordError as full:  # recorded as far as it could be: nothing more to serve
            self.lost += 1
            print(f"qbo serve: run {self.goals.begun}: {full}; the record is cut there",
                  file=sys.stderr, flush=True)
            self.listener.close()
            return
        except KeyboardInterrupt:
            if executor is not None and executor.final_summary is None:
                with deferred():  # stopped before the conversation began: still a record
                    transcript.record("end", EndStatus.INTERRUPTED)
                    transcript.close()
                    executor.finish(EpisodeResult(EndStatus.INTERRUPTED, 0, 0, 0.0))
            raise
        where = f", record in {folder}" if folder is not None else ""
        goal = f" goal {executor.goal_index + 1} ({executor.goal})" if scenario.is_mission \
            else ""
        print(f"qbo serve: run {self.goals.begun}{goal}: {result.status} after "
              f"{result.decisions} decisions{where}", flush=True)
        if self.goals.over:
            self.listener.close()  # the last mission is over: serve() returns

    def _robot_lost(self, lost: RobotLost) -> None:
        simulated = self.options.ros is not None and self.options.ros.simulate
        self.lost += 1
        print(f"qbo serve: run {self.goals.begun}: {lost}; the next client gets a fresh "
              f"{'node' if simulated else 'connection to the robot'}", file=sys.stderr,
              flush=True)
        self.goals.current = None
        if simulated:
            self.session.drop_sim()
        runs = self.options.runs
        if runs is not None and self.goals.begun >= runs:
            self.listener.close()

    def serve(self) -> None:
        if self.options.out is not None and self.drawn is not None:  # pictures to draw
            self.pictures.start()
        try:
            self.listener.serve(self._episode)
        finally:  # the records are whole before the server exits, interrupted or not
            current = self.goals.current
            if current is not None and not current.mission.over:  # between two goals
                from server.actions.executor import EndStatus

                current.mission.end(EndStatus.INTERRUPTED)
            self.pictures.close()
            if self.view is not None:
                self.view.close()


def start_live_view(live: LiveOptions, allow_remote: bool):
    from server.foxglove.live import LiveView
    from server.wire.listener import ServerError, is_loopback

    if not is_loopback(live.host) and not allow_remote:
        raise ServerError(f"refusing to serve the live view on {live.host}:{live.port}: it is "
                          "not a loopback address (pass --allow-remote to mean it)")
    try:
        view = LiveView(live.host, live.port, pace=live.pace)
    except RuntimeError as exc:  # the SDK's error for a port it cannot bind
        raise ServerError(f"cannot serve the live view on {live.host}:{live.port}: {exc}") \
            from exc
    pace = "as the robot's clock runs" if live.pace is None else f"robot time x {live.pace:g}"
    print(f"{LIVE} ws://{view.address[0]}:{view.address[1]} (Foxglove: open a connection, "
          f"Foxglove WebSocket; {pace})", flush=True)
    return view
