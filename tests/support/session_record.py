"""`pytest --record=FILE`: what a test session did, where and how long, as JSON.

The tests page of the documentation shows the committed records (docs/tests/*.json,
tools/docs/pages.py), so that how long `make test` takes is read from a file, with the
commit and the machine it ran on, not typed, and the machine's pace after the session
(physics steps/s, server/bench/body.py's `machine_pace`: about a second), since a day's
load on a shared host moves every timing.  CPU time is the whole tree's: the
controller's, its xdist workers' and everything they started and waited for (swipl,
masters, nodes, servers), which is what bounds the suite on a machine of few cores.
"""

from __future__ import annotations

import json
import resource
import time
from datetime import UTC, datetime
from pathlib import Path

import pytest

from server.bench.body import machine_pace
from sim.host.files import write_atomically
from sim.host.machine import describe_machine, source_commit

SESSION_RECORD = pytest.StashKey["SessionRecord"]()


class SessionRecord:
    """Made when the session starts (in the controller), written when it is over."""

    def __init__(self, config: pytest.Config):
        self.path = config.getoption("record")
        self.args = list(config.invocation_params.args)
        self.date = datetime.now(UTC).isoformat(timespec="seconds")
        self.started = time.perf_counter()
        self.outcomes: dict[str, int] = {}

    def write(self) -> None:
        if self.path is None:
            return
        own, children = (resource.getrusage(who) for who in
                         (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))
        record = {
            "command": " ".join(["pytest", *self.args]), "date": self.date,
            "commit": source_commit(), "machine": describe_machine(),
            "outcomes": self.outcomes,
            "wall_s": round(time.perf_counter() - self.started, 1),
            "cpu_s": round(sum(u.ru_utime + u.ru_stime for u in (own, children)), 1),
            # measured once the workers are done: the times above compare across days
            # and machines only beside how fast the machine ran
            "pace_steps_per_s": round(machine_pace()),
        }
        path = Path(self.path)
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(path, json.dumps(record, indent=2) + "\n")

