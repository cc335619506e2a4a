"""Gymnasium policies as evaluation methods: `qbo eval --policy SPEC`.

A policy maps a qbo/Decisions-v0 observation to a menu entry (server/gym/decisions.py).
SPEC is a saved model of the learned baseline (a `.npz` that `qbo learn` wrote: the
method is named after the file) or `module:name`, a callable or a class made with no
arguments (named `name`); either way one fresh policy a run.  The run drives the run's
executor through the same DecisionSteps the environment steps, within the decision
budget, and writes the wire lines a decision program would have exchanged to
transcript.txt, so that a policy's run is recorded as a program's is.  A policy that
only looks is stopped after STEPS_A_DECISION steps a decision, as TimeLimit stops it.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from pathlib import Path

import numpy as np

from server.actions.executor import EndStatus, Executor
from server.actions.goal_executor import GoalExecutor
from server.baselines.decider import run_decider
from server.gym import STEPS_A_DECISION
from server.gym.decisions import DecisionSteps
from server.wire.transcript import Transcript
from sim.errors import UsageError

Policy = Callable[[np.ndarray], int]


def policy_name(spec: str) -> str:
    """The method name of a policy SPEC: a model's file stem, a callable's name."""
    return Path(spec).stem if spec.endswith(".npz") else spec.rsplit(":", 1)[-1]


def policy_factory(spec: str) -> Callable[[], Policy]:
    """What makes one run's policy; a SPEC that names nothing loadable is a UsageError."""
    if spec.endswith(".npz"):
        from server.gym.learned import LearnedPolicy

        try:
            table = LearnedPolicy.load(Path(spec)).q  # read once: each run's policy is new
        except (OSError, ValueError, KeyError) as error:
            raise UsageError(f"--policy {spec}: not a learned model ({error})") from None
        return lambda: LearnedPolicy(table)
    module, _, name = spec.partition(":")
    try:
        found = getattr(importlib.import_module(module), name) if name else None
    except (ImportError, AttributeError) as error:
        raise UsageError(f"--policy {spec}: {error}") from None
    if not callable(found):
        raise UsageError(f"--policy {spec}: expected a model FILE.npz or module:callable")
    return found if isinstance(found, type) else lambda: found


def run_policy(make: Callable[[], Policy], executor: GoalExecutor, max_decisions: int,
               out_dir: Path | None) -> list[str]:
    """One run of a fresh policy on `executor`; the operators it sent, in order."""
    policy, operators = make(), []
    observer = executor.observer  # run.mcap's recorder (--mcap), or None
    transcript = Transcript(None if out_dir is None else out_dir / "transcript.txt",
                            executor.robot.time_s,
                            listener=None if observer is None else observer.wire)

    def decide(budgeted: Executor) -> EndStatus:
        steps = DecisionSteps(budgeted, transcript.record)
        for _ in range(STEPS_A_DECISION * max_decisions):
            operator, status = steps.step(policy(steps.observation()))
            operators.append(str(operator))
            if status is not None:
                return status
        return EndStatus.BUDGET_EXHAUSTED

    try:
        status = run_decider(executor, max_decisions, decide)
        transcript.record("end", str(status))
    finally:
        transcript.close()
    return operators
