"""The methods an evaluation compares, registered by name.

Every method drives the same GoalExecutor (the same robot, recogniser, events and judge),
so that only the deciding differs.  A method is a function that runs one run on a fresh
executor and returns what it decided; a new method is one `register(...)` call, and a
name registered twice is an error.  `paper` is prolog/decide.pl and `beliefs`
prolog/beliefs.pl (the swipl executable, over TCP), as is any user's program (`qbo eval
--program FILE.pl`, named after its file); `paper-python` is decide.pl's rules in Python,
in process; `planner-strict`, `planner-replan` and `bug2` are the baselines (server/
baselines/); a Gymnasium policy (`qbo eval --policy SPEC`, policies.py) is one too.
A mission (several goals) is run by the decision programs only, one connection a goal
(`Method.missions`); the others navigate to one target.
"""

from __future__ import annotations

import subprocess
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from classifier.recognizer import Recognizer
from server.actions.executor import EndStatus, EpisodeResult
from server.actions.goal_executor import GoalExecutor
from server.actions.summary import Summary
from server.baselines.bug2 import Bug2
from server.baselines.decider import run_decider
from server.baselines.paper_python import run_in_process
from server.baselines.planner import Planner
from server.wire.decision_client import (
    BELIEFS_PL,
    DECIDE_PL,
    DecisionProgramError,
    check_program,
    run_swipl,
)
from server.wire.serving import EpisodeThread, MissionGoals
from server.wire.transcript import transcript_name
from sim.errors import UsageError
from sim.scenario import Scenario

PATH_EVERY = 10  # keep every 10th control tick of the true path (0.5 s) for the plots
IDLE_TIMEOUT_S = 60.0  # a decision program silent this long has hung


@dataclass(frozen=True)
class Decided:
    """What a method decided in one run."""

    operators: list[str]  # in order (paper, paper-python: as the wire carries them)
    error: str = ""  # the decision program's own message, when it failed


# A method makes one run: (executor, max_decisions, record folder or None) -> Decided.
# It must end with executor.finish called exactly once.
MethodRun = Callable[[GoalExecutor, int, "Path | None"], Decided]


@dataclass(frozen=True)
class Method:
    name: str
    run: MethodRun
    description: str
    missions: bool = False  # it runs scenarios of several goals too
    program: Path | None = None  # the decision program it runs over TCP, if any


_REGISTRY: dict[str, Method] = {}


def register(name: str, run: MethodRun, description: str, *, missions: bool = False,
             program: Path | None = None) -> Method:
    """Add a method under `name`; a name already registered raises ValueError."""
    if name in _REGISTRY:
        raise ValueError(f"method {name!r} is already registered "
                         f"({_REGISTRY[name].description})")
    _REGISTRY[name] = Method(name, run, description, missions, program)
    return _REGISTRY[name]


def method_names() -> tuple[str, ...]:
    """Every registered method, in registration order (the order of tables and plots)."""
    return tuple(_REGISTRY)


def get_method(name: str) -> Method:
    if name not in _REGISTRY:
        raise UsageError(f"unknown method {name!r}, expected one of {', '.join(_REGISTRY)}")
    return _REGISTRY[name]


def program_name(path: Path | str) -> str:
    """A user's program's method name: its file's name without `.pl`."""
    return Path(path).stem


def program_method(path: Path | str) -> Method:
    """The method that runs the decision program at `path` (any file defining top/2)
    over TCP, named after the file; a name a registered method has is an error."""
    program = check_program(path)
    name = program_name(program)
    if name in _REGISTRY:
        raise UsageError(f"the program {str(path)!r} would be named {name!r}, which is "
                         f"already a method ({_REGISTRY[name].description}): rename the file")
    return Method(name, _program_over_tcp(program), f"{program} over TCP", missions=True,
                  program=program)


@dataclass
class RunResult:
    """What one method did in one world."""

    summary: Summary  # the mission's (summary.json): status, decisions, times, path, ...
    operators: list[str]
    path: list[tuple[float, float]]  # true positions, every PATH_EVERY ticks
    error: str = ""


def policy_method(spec: str) -> Method:
    """The method that runs the Gymnasium policy `spec` (policies.py), named after it; a
    name a registered method has is an error."""
    from server.evaluation.policies import policy_factory, policy_name, run_policy

    name, make = policy_name(spec), policy_factory(spec)
    if name in _REGISTRY:
        raise UsageError(f"the policy {spec!r} would be named {name!r}, which is already a "
                         f"method ({_REGISTRY[name].description}): rename it")

    def run(executor: GoalExecutor, max_decisions: int, out_dir: Path | None) -> Decided:
        return Decided(run_policy(make, executor, max_decisions, out_dir))
    return Method(name, run, f"the Gymnasium policy {spec}")


def run_method(name: str, scenario: Scenario, recognizer: Recognizer,
               out_dir: Path | None = None, program: str = "", mcap: bool = False,
               policy: str = "") -> RunResult:
    """One run of method `name` (or of the decision program at `program`, or of the
    policy `policy`) in `scenario`'s world; the record goes to out_dir if given
    (summary.json, trace.jsonl; for a decision program or a policy also transcript.txt,
    for a program log.txt; with `mcap` run.mcap)."""
    method = program_method(program) if program else \
        policy_method(policy) if policy else get_method(name)
    if scenario.is_mission and not method.missions:
        raise UsageError(f"method {method.name!r} does not run missions of several goals "
                         f"({scenario.name}: {', '.join(scenario.goals)}); the decision "
                         "programs do")
    observer = None
    if mcap and out_dir is not None:
        # the SDK only where it is used
        from server.foxglove.recorder import RunDescription, mcap_recorder

        observer = mcap_recorder(out_dir / "run.mcap", RunDescription(
            scenario, method.program, method=method.name))
    executor = GoalExecutor.start(scenario, recognizer, out_dir, observer=observer)
    decided = method.run(executor, scenario.limits.max_decisions, out_dir)
    path = [(round(x, 3), round(y, 3)) for _, x, y, _, _ in executor.robot.truth.path[::PATH_EVERY]]
    return RunResult(executor.mission.final_summary, decided.operators, path, decided.error)


def _program_over_tcp(program: Path) -> MethodRun:
    def run(executor: GoalExecutor, max_decisions: int, out_dir: Path | None) -> Decided:
        return run_program(program, executor, max_decisions, out_dir)
    return run


def run_program(program: Path, executor: GoalExecutor, max_decisions: int,
                out_dir: Path | None, *, idle_timeout_s: float = IDLE_TIMEOUT_S) -> Decided:
    """One run of a decision program (swipl, a free port of its own, so that parallel
    runs never meet); for a mission, its goals one connection each.  A program that
    fails to load, throws, hangs or speaks badly ends its run with the server's
    status, and `error` says why in one line."""
    error, kind = "", ""
    mission = executor.mission
    goals = executor.scenario.goals
    names = [transcript_name(goals, i) for i in range(len(goals))]
    log = None if out_dir is None else (out_dir / "log.txt").open("w")
    try:
        observer = executor.observer
        with EpisodeThread(MissionGoals(lambda: executor, 1, goals=len(goals)),
                           transcript_paths=[None if out_dir is None else out_dir / name
                                             for name in names],
                           transcript_listeners=[None if observer is None else observer.wire]
                           * len(goals),
                           max_decisions=max_decisions, idle_timeout_s=idle_timeout_s,
                           join_timeout_s=idle_timeout_s + 10) as served:
            try:
                run_swipl(*served.address, program=program, served=served, goals=goals,
                          stdout=log if log is not None else subprocess.DEVNULL)
            except DecisionProgramError as failure:
                error, kind = str(failure), failure.kind
    finally:
        if log is not None:
            log.close()
    if not mission.over:  # the program left before the mission ended
        if not mission.goal_summaries:  # it never connected: nothing was run
            executor.finish(EpisodeResult(EndStatus.CLIENT_DISCONNECTED, 0))
            error = error or f"{program.name} ended without connecting to the action server"
        else:  # it did not come back for the next goal
            mission.end(EndStatus.CLIENT_DISCONNECTED)
            error = error or f"{program.name} ended before the mission's next goal"
    elif len(mission.goal_summaries) < len(goals) and kind in ("cannot_connect", "outlived"):
        error = ""  # a goal ended unreached: the mission is over, its next goal refused
    entries = [entry for t in served.transcripts for entry in t.entries]
    if not error and mission.final_summary.status == EndStatus.PROTOCOL_ERROR:
        error = next((text for side, text in entries if side == "error"), "")
    operators = [text for side, text in entries if side == "client"]
    return Decided(operators, error)


def _paper_python(executor: GoalExecutor, max_decisions: int, _out: Path | None) -> Decided:
    _, operators = run_in_process(executor, max_decisions)
    return Decided([str(operator) for operator in operators])


def _navigator(make: Callable) -> MethodRun:
    def run(executor: GoalExecutor, max_decisions: int, _out: Path | None) -> Decided:
        run_decider(executor, max_decisions, lambda budgeted: make(budgeted).run())
        return Decided(executor.operators)
    return run


register("paper", _program_over_tcp(DECIDE_PL),
         "prolog/decide.pl over TCP, the faithful system", missions=True, program=DECIDE_PL)
register("beliefs", _program_over_tcp(BELIEFS_PL),
         "prolog/beliefs.pl over TCP: beliefs from past perceptions", missions=True,
         program=BELIEFS_PL)
register("paper-python", _paper_python, "decide.pl's rules in Python, in process")
register("planner-strict", _navigator(lambda e: Planner(e, replan=False)),
         "sweep, A*, open-loop moves; stops at the first deviation")
register("planner-replan", _navigator(lambda e: Planner(e, replan=True)),
         "sweep, A*, open-loop moves; perceives and plans again on a deviation")
register("bug2", _navigator(Bug2), "Bug2 along the m-line with probing boundary following")
