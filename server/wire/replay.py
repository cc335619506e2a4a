"""A recorded episode played back to a decision program: the Executor without a body.

It answers from recorded sensor blocks and looking_Qbo replies (a transcript's, the
paper's Fig. 4, or a few made up for a test), in order, and records the operators it
was sent, so that a decision program can be checked against a recording line by
line.  Played once, the episode is `reached` when the blocks run out; played in a
loop (`cycle=True`) it never ends by itself and its actions take no time: the
protocol benchmark measures the wire's own cost with it.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Iterator, Sequence

from server.actions.executor import (
    EndStatus,
    EpisodeResult,
    Operator,
    OperatorName,
    SensorBlock,
    Sighting,
)


class ReplayExecutor:
    """Plays `blocks` (the first is the one sent on connect) and `looks` back."""

    body = None  # no body: a decider that makes moves of its own cannot be replayed

    def __init__(self, blocks: Sequence[SensorBlock], looks: Sequence[Sighting] = (), *,
                 cycle: bool = False):
        if not blocks:
            raise ValueError("a replay needs at least one sensor block")
        self._blocks: Iterator[SensorBlock] = itertools.cycle(blocks) if cycle \
            else iter(blocks)
        self._looks: Iterator[Sighting] = itertools.cycle(looks) if cycle and looks \
            else iter(looks)
        self._last = blocks[0]
        self._ran_out = False
        self.operators: list[Operator] = []
        self.result: EpisodeResult | None = None
        self.first_sensed_s: float | None = None  # perf_counter at sense(), for benchmarks
        self.finished_s: float | None = None  # perf_counter at finish()

    def robot_time_s(self) -> float:
        return float(len(self.operators))  # one "second" an operator: a readable clock

    def sense(self) -> SensorBlock:
        if self.first_sensed_s is None:
            self.first_sensed_s = time.perf_counter()
        return self._next_block()

    def looking_qbo(self) -> Sighting:
        self.operators.append(Operator(OperatorName.LOOKING))
        return next(self._looks, Sighting(False))

    def none(self) -> SensorBlock:
        self.operators.append(Operator(OperatorName.NONE))
        return self._next_block()

    def forward_qbo(self, direction_deg: float) -> SensorBlock:
        self.operators.append(Operator(OperatorName.FORWARD, direction_deg))
        return self._next_block()

    def search_qbo(self, direction_deg: float) -> SensorBlock:
        self.operators.append(Operator(OperatorName.SEARCH, direction_deg))
        return self._next_block()

    def perform(self, name: str, move: Callable) -> SensorBlock:
        raise TypeError(f"a replayed episode has no body to perform {name!r} on")

    def end_status(self) -> EndStatus | None:
        return EndStatus.REACHED if self._ran_out else None

    def finish(self, result: EpisodeResult) -> None:
        if self.result is not None:
            raise RuntimeError(f"finish called twice ({self.result.status}, then "
                               f"{result.status})")
        self.result = result
        self.finished_s = time.perf_counter()

    def _next_block(self) -> SensorBlock:
        block = next(self._blocks, None)
        if block is None:
            self._ran_out = True
        else:
            self._last = block
        return self._last
