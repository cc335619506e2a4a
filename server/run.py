"""`qbo run`: one whole run, the action server and a decision program against it.

It starts `qbo serve` (server/serve.py) in its own process on a free port (forked as the
program starts: prestart_server), learns its address from the handshake
(wire/handshake.py), runs the program against it (through pyswip, or the swipl
executable) with its log on stdout and in log.txt, and reports how the episode (or
mission) ended once the server has written the whole record.
"""

from __future__ import annotations

import contextlib
import os
import signal
import subprocess
import sys
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

from server.ros.client.options import RosOptions
from server.serve import LISTENING, ServeOptions
from server.wire.decision_client import (
    DECIDE_PL,
    DecisionProgramError,
    load_program,
    run_pyswip,
    run_swipl,
)
from server.wire.handshake import await_handshake
from server.wire.prestart import Prestarted
from sim.errors import SetupError
from sim.host.exiting import wait_for_exit
from sim.host.tee import tee_stdout
from sim.scenario import Scenario

if TYPE_CHECKING:  # the records are read only once the run is over: its start goes first
    from server.actions.summary import Summary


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
    ros: RosOptions | None = None  # the robot over ROS 1; None: PyBullet in the server

    def serve_argv(self, scenario_arg: str, out: Path) -> list[str]:
        """The `qbo serve` command line (after `qbo`) that makes this run's server."""
        serve = ServeOptions(port=self.port, out=out, runs=1, gui=self.gui, mcap=self.mcap,
                             pictures=self.pictures, ros=self.ros, program=self.program)
        seed = [] if self.seed is None else ["--seed", str(self.seed)]
        return ["serve", scenario_arg, *serve.argv(), *seed]


def run(scenario_arg: str, scenario: Scenario, out: Path,
        options: RunOptions = RunOptions()) -> int:
    """`qbo serve SCENARIO_ARG` in a process of its own and the decision program against
    it; the record in `out`; the exit code `qbo run` returns."""
    client, program = options.client, options.program
    out.mkdir(parents=True, exist_ok=True)
    summary_path = out / "summary.json"
    summary_path.unlink(missing_ok=True)
    server, ready_read = _start_server(options.serve_argv(scenario_arg, out))
    # the server's own lines go to stderr, so that stdout is the decision log
    said = threading.Thread(target=_to_stderr, args=(server.stdout,), daemon=True)
    said.start()
    interrupted = False
    try:
        if client == "pyswip":  # SWI-Prolog and the program load while the server starts
            load_program(program)
        said_so = await_handshake(ready_read)
        if said_so is None or "error" in said_so:  # it could not serve (a scenario, ROS)
            code = server.wait()
            said.join(10)
            if said_so is None:  # it died first: its own stderr said what it could
                return code
            print(f"qbo run: {said_so['error']}", file=sys.stderr)
            return said_so["exit"]
        address = (said_so["address"][0], int(said_so["address"][1]))
        with tee_stdout(out / "log.txt"), signals_passed_on(server):
            # swipl's stdout is our file descriptor 1, which is teed, as is pyswip's
            (run_swipl if client == "swipl" else run_pyswip)(*address, program=program,
                                                             goals=scenario.goals)
        wait_for_exit(server, 60)
    except DecisionProgramError as error:
        with contextlib.suppress(subprocess.TimeoutExpired):
            server.wait(5)
        if server.returncode == SetupError.exit_code:  # it stopped first and said why
            return SetupError.exit_code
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
    from server.actions.summary import read_summary

    if server.returncode == SetupError.exit_code and not interrupted:
        return SetupError.exit_code  # the server stopped (its record says so) and said why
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


def prestart_server(program: Callable[[], NoReturn]) -> None:
    """Fork the server of this process's `qbo run` now, as the program starts, to load
    what `qbo serve` needs while the run parses its command line and loads SWI-Prolog
    (wire/prestart.py); `run` gives it its command line, and it runs `program`."""
    global _PRESTARTED
    _PRESTARTED = Prestarted.fork(_load_for_serving, program)


_PRESTARTED: Prestarted | None = None  # prestart_server's, until run() takes it


def _load_for_serving() -> None:
    """What every `qbo serve` loads before its first decision, the recogniser's numpy
    and OpenCV among them (each limited to one thread first, as `qbo` does)."""
    from sim.host.cores import limit_to_one_core

    limit_to_one_core()
    import classifier.recognizer  # noqa: F401
    import server.actions.goal_executor
    import server.actions.picture_queue
    import server.foxglove.recorder
    import server.wire.listener
    import server.wire.serving
    import server.wire.transcript  # noqa: F401


def _start_server(argv: list[str]) -> tuple[Prestarted | subprocess.Popen, int]:
    """`qbo serve` with `argv`, and the read end of its ready pipe: the prestarted child
    if this process has one (the program `qbo run`), else a new interpreter (`run`
    called in another program, a test's)."""
    global _PRESTARTED
    prestarted, _PRESTARTED = _PRESTARTED, None
    if prestarted is not None:
        prestarted.start([*argv, "--ready-fd", str(prestarted.ready_fd)])
        return prestarted, prestarted.ready_read
    ready_read, ready_write = os.pipe()
    server = subprocess.Popen([sys.executable, "-m", "server.cli", *argv, "--ready-fd",
                               str(ready_write)], stdout=subprocess.PIPE, text=True,
                              pass_fds=(ready_write,))
    os.close(ready_write)  # the server's now: EOF once it closes its end or exits
    return server, ready_read


@contextlib.contextmanager
def signals_passed_on(server: Prestarted | subprocess.Popen) -> Iterator[None]:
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


def _await_exit(server: Prestarted | subprocess.Popen, timeout_s: float) -> None:
    """Wait for the server to write its record and exit; kill it (by its pid) after
    `timeout_s` seconds."""
    try:
        wait_for_exit(server, timeout_s)
    except subprocess.TimeoutExpired:
        print(f"qbo run: the server did not stop within {timeout_s:g} s: killed",
              file=sys.stderr)
        server.kill()
        server.wait()


def _outcome(summary: Summary) -> str:
    """How the episode (or mission) ended, in one line."""
    from server.actions.summary import MissionSummary

    if summary.reason and not summary.decisions:  # it failed before it began
        return f"{summary.scenario} seed {summary.seed}: {summary.status}: {summary.reason}"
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
    from server.actions.summary import MissionSummary, read_summary

    if not summary_path.exists():
        return False
    summary = read_summary(summary_path.parent)
    return isinstance(summary, MissionSummary) and summary.status != "under_way" \
        and len(summary.per_goal) < len(summary.goals)


def _to_stderr(stream) -> None:
    """The server's lines, but the one that says where it listens: `qbo run` knows it
    from the handshake, and the user has nothing to connect there."""
    for line in stream:
        if not line.startswith(LISTENING):
            sys.stderr.write(line)
