"""decide.pl's rules written directly in Python: the `paper-python` method.

The same decisions as prolog/decide.pl (search_target/7, decide_action/6,
go_forward/4), run in the same process as the atomic actions, with no Prolog and no
TCP: a cross-check of the Prolog program (on every seed its operators must equal the
`paper` method's) and a measure of what the architecture costs.
"""

from __future__ import annotations

from server.actions.executor import EndStatus, Executor, Operator, OperatorName, SensorBlock, act
from server.baselines.decider import demo, run_decider


class PaperRules:
    """search_target/7: `none` the first time (recording the initial direction); then
    look, and go toward the target if found, else toward the initial direction; with
    an obstacle in front, search_Qbo, otherwise forward_Qbo."""

    def __init__(self):
        self.initial_direction: float | None = None

    def decide(self, block: SensorBlock, executor: Executor) -> Operator:
        if self.initial_direction is None:  # retract(first), assert(initial_state(D,X,Y))
            self.initial_direction = block.direction_deg
            return Operator(OperatorName.NONE)
        look = executor.looking_qbo()  # around_search/4
        direction = look.direction_deg if look.found else self.initial_direction
        return Operator(OperatorName.SEARCH if block.obstacle else OperatorName.FORWARD, direction)


def play(executor: Executor, rules: PaperRules, operators: list[Operator]) -> EndStatus:
    """Decide and act until the executor (within its budget) ends the episode; every
    operator, looking_Qbo included, is appended to `operators` as the wire carries it."""
    block = executor.sense()
    while True:
        operator = rules.decide(block, executor)
        if operator.name != OperatorName.NONE:
            operators.append(Operator(OperatorName.LOOKING))
        operators.append(operator)
        block = act(executor, operator)
        if (status := executor.end_status()) is not None:
            return status


def run_in_process(executor: Executor, max_decisions: int) -> tuple[EndStatus, list[Operator]]:
    """One episode without TCP: the end status and every operator."""
    rules, operators = PaperRules(), []
    status = run_decider(executor, max_decisions,
                         lambda budgeted: play(budgeted, rules, operators))
    return status, operators


def main() -> dict:
    """`python -m server.baselines.paper_python`: decide.pl's rules in experiment 1."""
    return demo("paper-python", lambda budgeted: play(budgeted, PaperRules(), []))


if __name__ == "__main__":
    main()
