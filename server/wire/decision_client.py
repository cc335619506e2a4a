"""Run a decision program against an action server.

A decision program is a Prolog file that defines `top(+Host, +Port)` as the paper's
decide.pl does (prolog/qbo_wire.pl speaks the protocol for it), started as `swipl -q -g
'top(Host,Port)' -t halt FILE.pl`; a mission of several goals runs `mission(Host, Port,
Goals)` where the program defines it (beliefs.pl does), else `top/2` once per goal.
`run_swipl` runs the `swipl` executable in a child process, any program; given the
EpisodeThread that serves it, a child that never connects within CONNECT_TIMEOUT_S or is
still running GRACE_S after its episodes ended is killed by its pid.  `run_pyswip` runs it
in this process through pyswip (a module file), under qbo_wire.pl's `qbo_run/3`, which
never halts Prolog.  Both return when the server ends the episode and raise
DecisionProgramError with a one-line reason when the program fails; the server must run
in another process or thread.
"""

from __future__ import annotations

import re
import subprocess
import sys
import threading
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from sim import errors
from sim.errors import UsageError

if TYPE_CHECKING:
    from server.wire.serving import EpisodeThread

REPO = Path(__file__).resolve().parents[2]
DECIDE_PL = REPO / "prolog" / "decide.pl"  # the paper's program
BELIEFS_PL = REPO / "prolog" / "beliefs.pl"  # the paper's future work: beliefs
QBO_WIRE_PL = REPO / "prolog" / "qbo_wire.pl"  # the protocol's client side, qbo_run/3
_HOST = re.compile(r"[A-Za-z0-9.:-]+")
_GOAL = re.compile(r"[a-z][a-z0-9_]*")  # a goal's name, an atom without quotes
CONNECT_TIMEOUT_S = 30.0  # wall seconds a program may take to load and connect
GRACE_S = 5.0  # wall seconds a program may run on after the server ended its episodes
# qbo_main/1's exit statuses (qbo_wire.pl's exit_status/2), by kind
EXIT_KINDS = {1: "error", 3: "cannot_connect", 4: "protocol_error"}


class DecisionProgramError(errors.DecisionProgramError):
    """The decision program stopped with an error; the message says why, in one line,
    and `kind` what happened, for code to read (the message is for people):
    cannot_connect and protocol_error (qbo_wire.pl's qbo_error_kind/2), failed (its goal
    failed), error (anything else it raised), never_connected and outlived (killed by
    the watch of run_swipl), not_a_module (pyswip runs module programs only)."""

    def __init__(self, message: str, kind: str = "error"):
        super().__init__(message)
        self.kind = kind


def check_program(path: Path | str) -> Path:
    """`path` as an existing Prolog file, else ValueError naming it."""
    program = Path(path)
    if program.suffix != ".pl":
        raise UsageError(f"a decision program is a Prolog .pl file, not {str(path)!r}")
    if not program.is_file():
        raise UsageError(f"no decision program at {str(path)!r}")
    return program.resolve()


def top_goal(host: str, port: int) -> str:
    """The Prolog goal `top(Host, Port)` with the host quoted as an atom."""
    if not _HOST.fullmatch(host):
        raise UsageError(f"not a host name or address: {host!r}")
    return f"top('{host}', {int(port)})"


def goal_list(goals: Sequence[str]) -> str:
    """The goals as a Prolog list of atoms, `[red, blue, home]`."""
    for goal in goals:
        if not _GOAL.fullmatch(goal):
            raise UsageError(f"not a goal name: {goal!r}")
    return "[" + ", ".join(goals) + "]"


def program_goal(host: str, port: int, goals: Sequence[str] = ()) -> str:
    """The Prolog goal that runs a scenario: `top(Host, Port)` for one goal; for a
    mission, `mission(Host, Port, Goals)` when the program defines mission/3, else
    top/2 once per goal (decide.pl: its initial direction is then each goal's start)."""
    top = top_goal(host, port)
    if len(goals) <= 1:
        return top
    mission = f"mission('{host}', {int(port)}, {goal_list(goals)})"
    return f"(current_predicate(mission/3) -> {mission} ; {', '.join([top] * len(goals))})"


def load_program(program: Path):
    """Prolog (pyswip's), with the program loaded (once per process: Prolog knows which
    files it has loaded), and the program's module.  Nothing is imported into `user`:
    decide.pl and beliefs.pl both export top/2.  `qbo run` calls it while its server
    starts; run_pyswip finds it done."""
    from pyswip import Prolog  # imported here: loading libswipl costs ~50 ms

    path, wire = (str(file).replace("'", "\\'") for file in (program, QBO_WIRE_PL))
    loaded = f"module_property(M, file('{path}'))"
    answers = list(Prolog.query(loaded))
    if not answers:
        answers = list(Prolog.query(f"use_module('{wire}', []), use_module('{path}', []), "
                                    + loaded))
    if not answers:
        raise DecisionProgramError(f"{program.name} is not a module file: pyswip runs "
                                   f"module programs only (use --client swipl)",
                                   "not_a_module")
    return Prolog, str(answers[0]["M"])


def run_pyswip(host: str, port: int, *, program: Path = DECIDE_PL,
               goals: Sequence[str] = ()) -> None:
    """Run the scenario's goals (program_goal's) in this process through pyswip; never
    halts Prolog."""
    prolog, module = load_program(program)
    top = f"qbo_wire:qbo_run({module}:{top_goal(host, port)}, Kind, Error)"
    if len(goals) <= 1:
        _query(prolog, top)
    elif list(prolog.query(f"current_predicate({module}:mission/3)")):
        _query(prolog, f"qbo_wire:qbo_run({module}:mission('{host}', {int(port)}, "
                       f"{goal_list(goals)}), Kind, Error)")
    else:
        for _ in goals:
            _query(prolog, top)


def _query(prolog, goal: str) -> None:
    """Run one qbo_run(Goal, Kind, Error); raise DecisionProgramError unless Kind is ok."""
    answers = list(prolog.query(goal))  # consumed fully: pyswip needs that
    sys.stdout.flush()
    if not answers:  # qbo_run/3 is det: only a broken installation gets here
        raise DecisionProgramError(f"{goal} failed", "failed")
    kind, error = (answers[0][key] for key in ("Kind", "Error"))
    if isinstance(error, bytes):  # pyswip hands Prolog strings over as bytes
        error = error.decode("utf-8", "replace")
    if str(kind) != "ok":
        raise DecisionProgramError(error, str(kind))


def run_swipl(host: str, port: int, *, program: Path = DECIDE_PL, stdout=None,
              served: EpisodeThread | None = None, goals: Sequence[str] = ()) -> None:
    """Run `swipl -g 'qbo_wire:qbo_main(top(Host,Port))' -t halt qbo_wire.pl PROGRAM`
    (program_goal's goal for a mission) in a child process, to its end; what went wrong
    comes back as the exit status of its kind (qbo_wire.pl's exit_status/2)."""
    child = subprocess.Popen(
        ["swipl", "-q", "-g", f"qbo_wire:qbo_main({program_goal(host, port, goals)})",
         "-t", "halt", str(QBO_WIRE_PL), str(program)],
        stdout=stdout, stderr=subprocess.PIPE, text=True)
    errors: list[str] = []
    reader = threading.Thread(target=lambda: errors.extend(child.stderr), daemon=True)
    reader.start()  # read as it comes: a chatty program never blocks on a full pipe
    try:
        killed = _watch(child, served)
    finally:
        if child.poll() is None:  # an exception here (Ctrl-C): the child goes too
            child.kill()
            child.wait()
        reader.join(5)
    text = "".join(errors).strip()
    if killed:
        kind, why = killed
        raise DecisionProgramError(f"{program.name} {why}: killed"
                                   + (f" ({_first_line(text)})" if text else ""), kind)
    if child.returncode != 0:
        raise DecisionProgramError(_first_line(text) or f"{program.name}: swipl exited with "
                                                        f"status {child.returncode}",
                                   EXIT_KINDS.get(child.returncode, "error"))
    if text:
        sys.stderr.write(text + "\n")


def _watch(child: subprocess.Popen, served: EpisodeThread | None) -> tuple[str, str] | None:
    """Wait for the child; with `served`, kill it when it never connects or outlives its
    episodes, and say which, (kind, why); None when it ended by itself."""
    started, ended_at = time.monotonic(), None
    while True:
        try:
            child.wait(timeout=0.1)
            return None
        except subprocess.TimeoutExpired:
            pass
        if served is None:
            continue
        now = time.monotonic()
        if not served.connected and now - started > CONNECT_TIMEOUT_S:
            reason = "never_connected", f"did not connect within {CONNECT_TIMEOUT_S:g} s"
        elif served.finished:
            ended_at = ended_at or now
            if now - ended_at <= GRACE_S:
                continue
            reason = ("outlived",
                      f"was still running {GRACE_S:g} s after the server ended its episode")
        else:
            continue
        child.kill()
        child.wait()
        return reason


def _first_line(text: str) -> str:
    """The line of swipl's output that says what went wrong (its warnings and errors
    start with 'Warning:' or 'ERROR:'; the qbo wire's own start with 'qbo')."""
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    for line in lines:
        if line.startswith(("ERROR:", "qbo")):
            return line
    return lines[0] if lines else ""
