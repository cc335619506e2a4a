"""The navigation methods the evaluation compares, each run on one scenario world.

- `paper`: prolog/decide.pl (the swipl executable) over TCP to the action server, the
  atomic actions on the robot: the faithful system.
- `paper-python`: the same rules in Python, in process, no Prolog and no TCP.
- `planner-strict`, `planner-replan`: the traditional planner (server/planner.py).
- `bug2`: the classical reactive navigator (server/bug2.py).

Every method drives the same SimExecutor (the same robot, recogniser, events and
scoring), so that the worlds and the judge are the same and only the deciding differs.
"""

from __future__ import annotations

import subprocess
import threading
from dataclasses import dataclass
from pathlib import Path

from classifier.recognizer import Recognizer
from server.bug2 import Bug2
from server.decision_client import DecisionProgramError, run_swipl
from server.episode import Episode, EpisodeResult
from server.executor import CLIENT_DISCONNECTED, INTERRUPTED
from server.listener import ActionServer
from server.paper_python import run_in_process
from server.planner import Planner
from server.sim_executor import SimExecutor
from server.transcript import Transcript
from sim.scenario import Scenario

METHODS = ("paper", "paper-python", "planner-strict", "planner-replan", "bug2")
PATH_EVERY = 10  # keep every 10th control tick of the true path (0.5 s) for the plots
IDLE_TIMEOUT_S = 60.0  # a decision program silent this long has hung


@dataclass
class EpisodeRun:
    """What one method did in one world."""

    summary: dict  # SimExecutor.summary: status, decisions, times, path length, ...
    operators: list[str]  # what was decided, in order (paper, paper-python: the wire's)
    path: list[tuple[float, float]]  # true positions, every PATH_EVERY ticks
    error: str = ""  # the decision program's own message, when it failed


def run_method(method: str, scenario: Scenario, recognizer: Recognizer,
               out_dir: Path | None = None) -> EpisodeRun:
    """One episode of `method` in `scenario`'s world; the record goes to out_dir if given
    (summary.json, trace.jsonl; for `paper` also transcript.txt and log.txt)."""
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}, expected one of {', '.join(METHODS)}")
    executor = SimExecutor(scenario, recognizer, out_dir, pictures=False)
    if method == "paper":
        operators, error = _paper_over_tcp(executor, scenario, out_dir)
    else:
        operators, error = _in_process(method, executor, scenario), ""
    path = [(round(x, 3), round(y, 3)) for _, x, y, _, _ in executor.robot.path[::PATH_EVERY]]
    return EpisodeRun(executor.final_summary, operators, path, error)


def _paper_over_tcp(executor: SimExecutor, scenario: Scenario,
                    out_dir: Path | None) -> tuple[list[str], str]:
    server = ActionServer("127.0.0.1", 0)  # a free port of its own: parallel runs never meet
    transcript = Transcript(None if out_dir is None else out_dir / "transcript.txt",
                            executor.sim_time_s)
    episode = Episode(executor, transcript, max_decisions=scenario.limits.max_decisions,
                      idle_timeout_s=IDLE_TIMEOUT_S)
    serving = threading.Thread(target=server.serve, args=(episode.run, 1), daemon=True)
    serving.start()
    error = ""
    log = None if out_dir is None else (out_dir / "log.txt").open("w")
    try:
        run_swipl(*server.address, stdout=log if log is not None else subprocess.DEVNULL)
    except DecisionProgramError as failure:
        error = str(failure)
    finally:
        if log is not None:
            log.close()
        serving.join(IDLE_TIMEOUT_S + 10)
        server.close()
        serving.join(5)
    if executor.final_summary is None:  # the program never connected: nothing was run
        executor.finish(EpisodeResult(CLIENT_DISCONNECTED, 0, 0, 0.0))
    operators = [text for side, text in transcript.entries if side == "client"]
    return operators, error


def _in_process(method: str, executor: SimExecutor, scenario: Scenario) -> list[str]:
    limit = scenario.limits.max_decisions
    if method == "paper-python":
        _, operators = run_in_process(executor, limit)
        return [str(operator) for operator in operators]
    navigator = (Bug2(executor, limit) if method == "bug2"
                 else Planner(executor, method == "planner-replan", limit))
    status = INTERRUPTED
    try:
        status = navigator.run()
    finally:
        executor.finish(EpisodeResult(status, executor.decisions, 0, 0.0))
    return executor.operators

