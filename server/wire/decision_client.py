"""Run prolog/decide.pl, the decision program, against an action server.

Two ways, one program: through pyswip in this Python process (`run_pyswip`), or as
the `swipl` executable in a child process (`run_swipl`).  Both return when the
server ends the episode and raise DecisionProgramError with the program's own
message when it fails.  The server must run in another process (or thread).
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DECIDE_PL = REPO / "prolog" / "decide.pl"
_HOST = re.compile(r"[A-Za-z0-9.:-]+")

_consulted = False


class DecisionProgramError(RuntimeError):
    """decide.pl stopped with an error; the message is the program's."""


def top_goal(host: str, port: int) -> str:
    """The Prolog goal `top(Host, Port)` with the host quoted as an atom."""
    if not _HOST.fullmatch(host):
        raise ValueError(f"not a host name or address: {host!r}")
    return f"top('{host}', {int(port)})"


def _prolog():
    global _consulted
    from pyswip import Prolog  # imported here: loading libswipl costs ~50 ms

    if not _consulted:
        # consult/1 of a module file; done once per process, run_top/3 resets state
        list(Prolog.query(f"consult('{DECIDE_PL}')"))
        _consulted = True
    return Prolog


def run_pyswip(host: str, port: int) -> None:
    """Run `top(Host, Port)` in this process through pyswip; never halts Prolog."""
    prolog = _prolog()
    goal = top_goal(host, port).replace("top(", "decide:run_top(", 1)[:-1] + ", Error)"
    answers = list(prolog.query(goal))  # consumed fully: pyswip needs that
    sys.stdout.flush()
    error = answers[0]["Error"] if answers else "run_top/3 failed"
    if isinstance(error, bytes):  # pyswip hands Prolog strings over as bytes
        error = error.decode("utf-8", "replace")
    if error:
        raise DecisionProgramError(error)


def run_swipl(host: str, port: int, *, stdout=None) -> None:
    """Run `swipl -g 'top(Host,Port)' -t halt prolog/decide.pl` in a child process."""
    done = subprocess.run(
        ["swipl", "-q", "-g", top_goal(host, port), "-t", "halt", str(DECIDE_PL)],
        stdout=stdout, stderr=subprocess.PIPE, text=True, check=False)
    if done.returncode != 0:
        message = done.stderr.strip() or f"swipl exited with status {done.returncode}"
        raise DecisionProgramError(message)
    if done.stderr:
        sys.stderr.write(done.stderr)
