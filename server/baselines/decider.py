"""Running an in-process decider for one episode: the budget, the end, `finish`."""

from __future__ import annotations

from collections.abc import Callable

from server.actions.budget import DecisionBudget
from server.actions.executor import EndStatus, EpisodeResult, Executor
from server.actions.summary import GoalSummary


def run_decider(executor: Executor, max_decisions: int,
                decide: Callable[[Executor], EndStatus]) -> EndStatus:
    """`decide(budgeted)` drives the episode until it returns how it ended;
    `executor.finish` is called exactly once, also when `decide` raises (then the
    episode is recorded as INTERRUPTED, as an Episode records a stopped server)."""
    budgeted = DecisionBudget(executor, max_decisions)
    status = EndStatus.INTERRUPTED
    try:
        status = decide(budgeted)
    finally:
        executor.finish(EpisodeResult(status, budgeted.decisions))
    return status


def demo(name: str, decide: Callable[[Executor], EndStatus],
         scenario_name: str = "experiment1") -> GoalSummary:
    """Run `decide` for one episode on the simulated Q.bo in a small world (the paper's
    experiment 1 by default), print one line, return the episode's summary: what each
    baseline's `main()` does, so that any of them can be tried in one command."""
    from classifier.recognizer import load_or_train
    from server.actions.goal_executor import GoalExecutor
    from sim.scenario_file import load_scenario

    scenario = load_scenario(scenario_name)
    executor = GoalExecutor.start(scenario, load_or_train("svm"), None)
    run_decider(executor, scenario.limits.max_decisions, decide)
    s = executor.final_summary
    print(f"{name} in {scenario.name} (seed {scenario.seed}): {s.status} after "
          f"{s.decisions} decisions, {s.robot_time_s:.1f} s robot time, path "
          f"{s.path_length_m:.2f} m, {s.collisions} collisions, "
          f"{s.final_distance_m:.2f} m from the target")
    return s
