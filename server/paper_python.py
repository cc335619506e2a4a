"""decide.pl's rules written directly in Python: the `paper-python` method.

The same decisions as prolog/decide.pl (search_target/7, decide_action/6,
go_forward/4), run in the same process as the atomic actions, with no Prolog and no
TCP: a cross-check of the Prolog program (on every seed its operators must equal the
`paper` method's) and a measure of what the architecture costs.
"""

from __future__ import annotations

from server.episode import EpisodeResult
from server.executor import BUDGET_EXHAUSTED, INTERRUPTED, Executor
from server.protocol import FORWARD, LOOKING, NONE, SEARCH, Operator, SensorBlock


class PaperRules:
    """search_target/7: `none` the first time (recording the initial direction); then
    look, and go toward the target if found, else toward the initial direction; with
    an obstacle in front, search_Qbo, otherwise forward_Qbo."""

    def __init__(self):
        self.initial_direction: float | None = None

    def decide(self, block: SensorBlock, executor: Executor) -> Operator:
        if self.initial_direction is None:  # retract(first), assert(initial_state(D,X,Y))
            self.initial_direction = block.direction_deg
            return Operator(NONE)
        look = executor.looking_qbo()  # around_search/4
        direction = look.direction_deg if look.found else self.initial_direction
        return Operator(SEARCH if block.obstacle else FORWARD, direction)


def run_in_process(executor: Executor, max_decisions: int) -> tuple[str, list[Operator]]:
    """One episode without TCP: the end status and every operator, looking_Qbo included.
    `executor.finish` is called once at the end, as an Episode calls it."""
    rules = PaperRules()
    operators: list[Operator] = []
    status = INTERRUPTED
    try:
        status = _converse(rules, executor, operators, max_decisions)
    finally:
        executor.finish(EpisodeResult(status, len([o for o in operators if o.name != LOOKING]),
                                      0, 0.0))
    return status, operators


def _converse(rules: PaperRules, executor: Executor, operators: list[Operator],
              max_decisions: int) -> str:
    block = executor.sense()
    status = None
    decisions = 0
    while status is None:
        operator = rules.decide(block, executor)
        if operator.name != NONE:
            operators.append(Operator(LOOKING))
        operators.append(operator)
        if operator.name == FORWARD:
            block = executor.forward_qbo(operator.direction_deg)
        elif operator.name == SEARCH:
            block = executor.search_qbo(operator.direction_deg)
        else:
            block = executor.none()
        decisions += 1
        status = executor.end_status()
        if status is None and decisions >= max_decisions:
            status = BUDGET_EXHAUSTED
    return status
