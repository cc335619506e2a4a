"""`qbo serve` and `qbo run`: the action server on a scenario, and one whole run.

`serve` waits for the decision program and runs one episode per connection, resetting
the world after each; a mission's goals (docs/reference/protocol.md, Missions) are one connection
each in one world, reset when the mission is over.  The record's pictures are drawn
in a background process, so the next client is answered at once.  `run` starts
`serve` in its own process on a free port, runs prolog/decide.pl against it (through
pyswip, or the swipl executable) with its log on stdout and in log.txt, and reports
how the episode (or mission) ended once the server has written the whole record.
"""

from __future__ import annotations

import contextlib
import json
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from server.actions.executor import EndStatus, EpisodeResult
from server.actions.summary import MissionSummary, Summary, read_summary
from server.wire.decision_client import DECIDE_PL, DecisionProgramError, run_pyswip, run_swipl
from server.wire.listener import ActionServer, ServerError, is_loopback
from server.wire.serving import serve_episode
from server.wire.transcript import Transcript, transcript_name
from sim.host.stopping import deferred
from sim.host.tee import tee_stdout
from sim.scenario import Scenario

if TYPE_CHECKING:  # the simulation (and ROS) load only where they run
    from server.actions.goal_executor import GoalExecutor
    from server.ros.missions import RosOptions

LISTENING = "qbo serve: listening on"
SETUP_ERROR = 2  # qbo serve's exit for a usage, scenario, robot or ROS set-up error
LIVE = "qbo serve: live view on"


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
    ready_fd: int | None = None  # the handshake's file descriptor (announce_ready)


def announce_ready(fd: int, address: tuple[str, int], live: tuple[str, int] | None) -> None:
    """The handshake of a program that starts `qbo serve` (`--ready-fd FD`, as s6's
    notification-fd): once it listens, one JSON line on `fd`, then `fd` closed:
    {"address": [host, port], "live": [host, port] or null}.  A server that exits first
    closes it with nothing written.  stdout stays for people."""
    line = json.dumps({"address": list(address), "live": None if live is None else list(live)})
    with os.fdopen(fd, "w") as ready:
        ready.write(line + "\n")


def serve(scenario: Scenario, options: ServeOptions) -> None:
    """One mission per connection, until `options.runs` are over or a stop.  With
    `options.ros`, the robot is driven over ROS 1 (server/ros): a simulated Q.bo node
    that stays up from the start, its world reset for each mission, or the real robot of
    ROS_MASTER_URI.  `options.program` goes into the records' metadata (`qbo run` says
    which program it starts)."""
    from classifier.recognizer import load_or_train

    recognizer = load_or_train("svm")
    with contextlib.ExitStack() as stack:
        ros = options.ros
        session = None if ros is None else stack.enter_context(ros_session(ros))
        _serve(scenario, recognizer, options, session)


def ros_session(ros: RosOptions):
    """This process's node on a master: its own (with --ros-sim), else ROS_MASTER_URI's."""
    from server.ros.errors import RosSetupError
    from server.ros.session import RosSession, ros_available

    missing = ros_available()
    if missing is not None:
        raise RosSetupError(missing)
    return RosSession(own_master=ros.simulate)


def _serve(scenario: Scenario, recognizer, options: ServeOptions, session) -> None:
    from server.actions.goal_executor import GoalExecutor
    from server.actions.picture_queue import PictureQueue
    from server.foxglove.recorder import RunDescription, mcap_recorder
    from server.ros.errors import RobotLost  # imports no ROS

    out, runs, ros = options.out, options.runs, options.ros
    if ros is not None:
        from server.ros.missions import mission_body
        if ros.simulate:  # up before the first client: /clock runs, its topics are there
            session.standing_sim(scenario, ros.interface_file, ros.real_time_factor,
                                 lockstep=ros.lockstep)
    server = ActionServer(options.host, options.port, allow_remote=options.allow_remote)
    print(f"{LISTENING} {server.address[0]}:{server.address[1]} "
          f"(scenario {scenario.name}, seed {scenario.seed}"
          f"{'' if ros is None else ', robot over ROS at ' + session.master_uri})", flush=True)
    missions = 0
    pictures = PictureQueue()
    # a real robot's record has no truth to draw
    drawn = pictures if options.pictures and (ros is None or ros.simulate) else None
    view = None if options.live is None else start_live_view(options.live,
                                                              options.allow_remote)
    if options.ready_fd is not None:
        announce_ready(options.ready_fd, server.address, None if view is None else view.address)
    current: GoalExecutor | None = None  # the goal just served, while its mission goes on

    def new_mission() -> GoalExecutor:
        """The first goal's executor of a new mission, in a fresh world."""
        nonlocal missions
        missions += 1
        folder = None if out is None else (out if runs == 1 else
                                           out / f"run{missions}")
        mcap_path = None if folder is None or not options.mcap else folder / "run.mcap"
        about = RunDescription(scenario, options.program, robot="sim" if ros is None else "ros")
        if view is not None:
            recorder = view.recorder(mcap_path, about)
        else:
            recorder = None if mcap_path is None else mcap_recorder(mcap_path, about)
        body = None if ros is None else mission_body(session, scenario, ros, folder)
        return GoalExecutor.start(scenario, recognizer, folder, gui=options.gui, pictures=drawn,
                          observer=recorder, body=body)

    def episode(conn) -> None:
        nonlocal current
        executor = transcript = None
        try:
            with deferred():  # a world half built would leave half files: a stop waits
                executor = current.next_goal() if current is not None else new_mission()
                folder = executor.mission.out_dir
                recorder = executor.observer
                name = transcript_name(scenario.goals, executor.goal_index)
                transcript = Transcript(None if folder is None else folder / name,
                                        executor.robot_time_s,
                                        listener=None if recorder is None else recorder.wire)
            result = serve_episode(conn, executor, transcript,
                                   max_decisions=scenario.limits.max_decisions,
                                   idle_timeout_s=options.idle_timeout_s)
        except RobotLost as lost:  # recorded as server_error; the next client, a fresh robot
            print(f"qbo serve: run {missions}: {lost}; the next client gets a fresh "
                  f"{'node' if ros.simulate else 'connection to the robot'}", file=sys.stderr,
                  flush=True)
            current = None
            if ros.simulate:
                session.drop_sim()
            if runs is not None and missions >= runs:
                server.close()
            return
        except KeyboardInterrupt:
            if executor is not None and executor.final_summary is None:
                with deferred():  # stopped before the conversation began: still a record
                    transcript.record("end", EndStatus.INTERRUPTED)
                    transcript.close()
                    executor.finish(EpisodeResult(EndStatus.INTERRUPTED, 0, 0, 0.0))
            raise
        where = f", record in {folder}" if folder is not None else ""
        goal = f" goal {executor.goal_index + 1} ({executor.goal})" if scenario.is_mission else ""
        print(f"qbo serve: run {missions}{goal}: {result.status} after {result.decisions} "
              f"decisions{where}", flush=True)
        current = None if executor.mission_over else executor
        if current is None and runs is not None and missions >= runs:
            server.close()  # the last mission is over: serve() returns

    if out is not None and drawn is not None:  # the runs will have pictures
        pictures.start()
    try:
        server.serve(episode)
    finally:  # the records are whole before the server exits, interrupted or not
        if current is not None and not current.mission.over:  # stopped between two goals
            current.mission.end(EndStatus.INTERRUPTED)
        pictures.close()
        if view is not None:
            view.close()


@dataclass(frozen=True)
class LiveOptions:
    """`qbo serve --live`: where the Foxglove WebSocket server listens, and the pace
    (robot seconds per wall second) the runs are held to; None: not held, the
    robot's own clock sets it (a ROS robot, real or simulated)."""

    host: str = "127.0.0.1"
    port: int = 8765  # Foxglove's default
    pace: float | None = 1.0


def start_live_view(live: LiveOptions, allow_remote: bool):
    from server.foxglove.live import LiveView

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


@dataclass(frozen=True)
class RunOptions:
    """How `qbo run` makes its run: the server's flags and the decision program."""

    port: int = 0  # the server's; 0: a free one
    seed: int | None = None  # the disturbances' seed instead of the scenario's
    client: str = "pyswip"  # how the program runs: pyswip in this process, or swipl
    gui: bool = False
    program: Path = DECIDE_PL
    mcap: bool = True
    pictures: bool = True
    robot_options: tuple[str, ...] = ()  # `qbo serve`'s robot flags (--robot ros ...)


def run(scenario_arg: str, scenario: Scenario, out: Path,
        options: RunOptions = RunOptions()) -> int:
    """`qbo serve SCENARIO_ARG` in a process of its own and the decision program against
    it; the record in `out`; the exit code `qbo run` returns."""
    port, seed, client, program = options.port, options.seed, options.client, options.program
    out.mkdir(parents=True, exist_ok=True)
    summary_path = out / "summary.json"
    summary_path.unlink(missing_ok=True)
    command = [sys.executable, "-m", "server.cli", "serve", scenario_arg, "--port", str(port),
               "--out", str(out), "--runs", "1", "--record-program", str(program)]
    if seed is not None:
        command += ["--seed", str(seed)]
    if options.gui:
        command.append("--gui")
    if not options.mcap:
        command.append("--no-mcap")
    if not options.pictures:
        command.append("--no-pictures")
    command += options.robot_options
    ready_read, ready_write = os.pipe()
    command += ["--ready-fd", str(ready_write)]
    server = subprocess.Popen(command, stdout=subprocess.PIPE, text=True,
                              pass_fds=(ready_write,))
    os.close(ready_write)  # the server's now: EOF once it closes its end or exits
    # the server's own lines go to stderr, so that stdout is the decision log
    said = threading.Thread(target=_to_stderr, args=(server.stdout,), daemon=True)
    said.start()
    interrupted = False
    try:
        address = _await_ready(ready_read)
        if address is None:  # it said why on stderr (a scenario, robot or ROS error)
            code = server.wait()
            said.join(10)
            return code
        with tee_stdout(out / "log.txt"), signals_passed_on(server):
            # swipl's stdout is our file descriptor 1, which is teed, as is pyswip's
            (run_swipl if client == "swipl" else run_pyswip)(*address, program=program,
                                                             goals=scenario.goals)
        server.wait(60)
    except DecisionProgramError as error:
        with contextlib.suppress(subprocess.TimeoutExpired):
            server.wait(5)
        if server.returncode == SETUP_ERROR:  # it stopped first and said why (no ROS ...)
            return SETUP_ERROR
        if not _mission_ended_early(summary_path):  # else: its next goal found no server
            print(f"qbo run: the decision program failed: {error}", file=sys.stderr)
        server.terminate()
        server.wait(30)
    except KeyboardInterrupt:
        # a terminal's Ctrl-C reached the server as well, and signals_passed_on passed
        # on any other; once more in case it came before (the server takes only the first)
        interrupted = True
        server.send_signal(signal.SIGINT)
        _await_exit(server, 60)
    if not summary_path.exists() and server.returncode == SETUP_ERROR and not interrupted:
        return SETUP_ERROR  # the server stopped first and said why on stderr
    if not summary_path.exists():
        print(f"qbo run: stopped before the run began: no record in {out}" if interrupted
              else f"qbo run: the server left no summary in {out} (exit {server.returncode})",
              file=sys.stderr)
    else:
        summary = read_summary(out)
        print(f"qbo run: {_outcome(summary)}; record in {out}")
    if interrupted:
        raise KeyboardInterrupt  # the caller's exit code says which signal
    return 0 if summary_path.exists() and summary.reached else 1


@contextlib.contextmanager
def signals_passed_on(server: subprocess.Popen) -> Iterator[None]:
    """SIGINT and SIGTERM sent to this process are passed on to `server` at once.

    Python runs a signal's handler only between two bytecodes of the main thread, and
    through pyswip the main thread spends the whole episode inside one call of
    libswipl: a `kill -TERM` of `qbo run` would act only once the program had ended.
    The C-level handler writes the signal's number to a wakeup file descriptor at
    once, and a thread (ctypes lets go of the GIL while Prolog runs) passes it on; the
    server ends the episode, the program sees the connection close and returns, and
    the handler runs.  Outside the main thread (no wakeup fd): nothing is passed on.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    read_end, write_end = os.pipe()
    os.set_blocking(write_end, False)
    previous = signal.set_wakeup_fd(write_end, warn_on_full_buffer=False)

    def pass_on() -> None:
        while numbers := os.read(read_end, 16):
            for number in numbers:
                if number in (signal.SIGINT, signal.SIGTERM) and server.poll() is None:
                    server.send_signal(number)

    thread = threading.Thread(target=pass_on, daemon=True, name="qbo-signals")
    thread.start()
    try:
        yield
    finally:
        signal.set_wakeup_fd(previous)
        os.close(write_end)  # the thread reads EOF and ends
        thread.join(5)
        os.close(read_end)


def _await_exit(server: subprocess.Popen, timeout_s: float) -> None:
    """Wait for the server to write its record and exit; kill it (by its pid) after
    `timeout_s` seconds."""
    try:
        server.wait(timeout_s)
    except subprocess.TimeoutExpired:
        print(f"qbo run: the server did not stop within {timeout_s:g} s: killed",
              file=sys.stderr)
        server.kill()
        server.wait()


def _outcome(summary: Summary) -> str:
    """How the episode (or mission) ended, in one line."""
    kinds = " -> ".join(event["kind"] for event in summary.events)
    goals = ""
    if isinstance(summary, MissionSummary):
        goals = " (goals " + ", ".join(f"{row.goal} {row.status}"
                                       for row in summary.per_goal) + ")"
    return (f"{summary.scenario} seed {summary.seed}: {summary.status}{goals} "
            f"after {summary.decisions} decisions, {summary.robot_time_s:.1f} s robot "
            f"time, {summary.wall_time_s:.1f} s wall, {_truth_said(summary)}; "
            f"events: {kinds}")


def _truth_said(summary: Summary) -> str:
    """The path and collisions, which only a simulation knows."""
    if summary.path_length_m is None:
        return "no ground truth (a real robot)"
    return f"path {summary.path_length_m:.2f} m, {summary.collisions} collisions"


def _mission_ended_early(summary_path: Path) -> bool:
    """A mission's goal ended unreached before its last: the server ended the mission."""
    if not summary_path.exists():
        return False
    summary = read_summary(summary_path.parent)
    return isinstance(summary, MissionSummary) and summary.status != "under_way" \
        and len(summary.per_goal) < len(summary.goals)


def _await_ready(ready_fd: int) -> tuple[str, int] | None:
    """The server's address from its handshake (announce_ready); None when it exited
    without listening."""
    with os.fdopen(ready_fd, "r") as ready:
        line = ready.readline()
    if not line:
        return None
    host, port = json.loads(line)["address"]
    return host, int(port)


def _to_stderr(stream) -> None:
    """The server's lines, but the one that says where it listens: `qbo run` knows it
    from the handshake, and the user has nothing to connect there."""
    for line in stream:
        if not line.startswith(LISTENING):
            sys.stderr.write(line)
