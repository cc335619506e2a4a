"""Whole runs that several tests read: each made once per test session, on one worker.

`qbo run experiment1` with decide.pl is what the golden test compares, what the
experiment test checks the events of and what the Foxglove tests read the file of; one
run serves them all, as one evaluation serves the resume tests as the one that never
stopped.  The xdist workers of a session share a folder (the parent of their own
temporary folders); the first worker to ask for a folder makes it while holding its
lock (fcntl.flock, released by the kernel if the worker dies), and the others wait for
it and read it.
"""

from __future__ import annotations

import fcntl
import json
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from server.run import RunOptions, run
from server.wire.decision_client import BELIEFS_PL, DECIDE_PL
from sim.scenario_file import load_scenario

PROGRAMS = {"decide": DECIDE_PL, "beliefs": BELIEFS_PL}
# decide.pl through pyswip and beliefs.pl through the swipl executable: both clients run
CLIENTS = {"decide": "pyswip", "beliefs": "swipl"}


@dataclass(frozen=True)
class Record:
    """A finished run's folder (transcript.txt, trace.jsonl, summary.json, run.mcap,
    log.txt ...) and what `qbo run` returned."""

    folder: Path
    exit_code: int

    @property
    def summary(self) -> dict:
        return json.loads((self.folder / "summary.json").read_text())

    @property
    def trace(self) -> list[dict]:
        return [json.loads(line) for line in (self.folder / "trace.jsonl").read_text()
                .splitlines()]

    @property
    def event_kinds(self) -> list[str]:
        return [event["kind"] for event in self.summary["events"]]


def record_run(scenario: str, seed: int, program: str, out: Path, *,
               pictures: bool = True) -> Record:
    """`qbo run SCENARIO --seed SEED` with `program` into `out`, now (`pictures`: False
    is --no-pictures)."""
    code = run(scenario, load_scenario(scenario), out,
               RunOptions(seed=seed, client=CLIENTS[program], program=PROGRAMS[program],
                          pictures=pictures))
    return Record(out, code)


def shared_run(shared: Path, scenario: str, seed: int, program: str) -> Record:
    """The run of (scenario, seed, program) in `shared`, made by the first caller."""
    folder = shared / f"{scenario}-seed{seed}-{program}"
    code = made_once(folder, lambda: record_run(scenario, seed, program, folder).exit_code)
    return Record(folder, code)


def made_once(folder: Path, make: Callable[[], int]) -> int:
    """`make()`'s exit code, having made `folder`, called by the first caller alone; a
    later caller waits for it and gets the same code."""
    done = folder.with_name(folder.name + ".exit")
    with folder.with_name(folder.name + ".lock").open("w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.exists():  # the exit code is written last: a folder cut short is redone
            done.write_text(str(make()))
    return int(done.read_text())
