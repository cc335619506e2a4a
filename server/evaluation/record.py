"""An evaluation's record, kept so that nothing finished is lost and nothing is done twice.

`plan.json` says what the evaluation is (its runs, by key, and how each runs); a second
`qbo eval` with the same plan and `--out` goes on with the runs not yet done, one with
another plan is refused (UsageError naming the difference) unless started `fresh`.
`journal.jsonl` gets one line per finished run, its row and its path, written with one
system call and synced: a kill at any moment leaves whole lines, and a torn last line (a
disk that filled) is dropped when read.  results.csv grows as runs end, for whoever
watches; the harness rewrites it, and paths.jsonl, from the journal at the end.
"""

from __future__ import annotations

import csv
import io
import json
import os
import shutil
from pathlib import Path

from sim.errors import UsageError
from sim.host.files import write_atomically

PLAN, JOURNAL = "plan.json", "journal.jsonl"
# what an earlier evaluation in the same folder left, removed by a fresh start
RECORD_FILES = (PLAN, JOURNAL, "results.csv", "paths.jsonl", "summary.json", "workers.log")


def describe_plan(jobs_list) -> dict:
    """What makes two evaluations the same: every run's key, its program or policy, its
    mcap."""
    policies = sorted({f"{job.method}={job.policy}" for job in jobs_list if job.policy})
    return {"runs": [job.key for job in jobs_list],
            "programs": sorted({f"{job.method}={job.program}" for job in jobs_list
                                if job.program}),
            "mcap": sorted({job.mcap for job in jobs_list}),
            **({"policies": policies} if policies else {})}


def _difference(there: dict, here: dict) -> str:
    """How two plans differ, in a few words."""
    for what, name in (("programs", "--program files"), ("policies", "--policy"),
                       ("mcap", "--mcap")):
        if there.get(what) != here.get(what):
            return f"{name}: {there.get(what)} there, {here.get(what)} here"
    gone = [key for key in there["runs"] if key not in set(here["runs"])]
    new = [key for key in here["runs"] if key not in set(there["runs"])]
    said = [f"{len(new)} runs it does not plan (e.g. {new[0]})"] if new else []
    said += [f"{len(gone)} runs it planned are not in this one (e.g. {gone[0]})"] if gone \
        else []
    return "; ".join(said) or "the runs' order"


def check_plan(out: Path, jobs_list) -> None:
    """UsageError when `out` holds another evaluation than `jobs_list`'s (said before
    anything starts)."""
    there = _read_plan(out)
    plan = describe_plan(jobs_list)
    if there is not None and there != plan:
        raise UsageError(f"{out} holds another evaluation ({_difference(there, plan)}): "
                         "the same command goes on with it; --fresh starts this one "
                         "afresh there, or give another --out")


def _read_plan(out: Path) -> dict | None:
    path = out / PLAN
    if not path.exists():
        if (out / "results.csv").exists():
            raise UsageError(f"{out} holds an evaluation from before plans were kept: "
                             "--fresh starts this one afresh there, or give another --out")
        return None
    try:
        return json.loads(path.read_text())
    except ValueError as exc:
        raise UsageError(f"{path}: not a plan ({exc}); --fresh starts afresh") from exc


class EvalRecord:
    """The folder's plan and journal; `done` maps a finished run's key to its entry."""

    def __init__(self, out: Path, jobs_list, *, fresh: bool = False):
        self.out = out
        plan = describe_plan(jobs_list)
        if fresh:
            for name in RECORD_FILES:
                (out / name).unlink(missing_ok=True)
            shutil.rmtree(out / "runs", ignore_errors=True)
        check_plan(out, jobs_list)
        out.mkdir(parents=True, exist_ok=True)
        if not (out / PLAN).exists():
            write_atomically(out / PLAN, json.dumps(plan, indent=1) + "\n")
        planned = set(plan["runs"])
        self.done: dict[str, dict] = {key: entry for key, entry in self._read_journal().items()
                                      if key in planned}
        self._journal = os.open(out / JOURNAL, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)

    def _read_journal(self) -> dict[str, dict]:
        path = self.out / JOURNAL
        if not path.exists():
            return {}
        entries = {}
        for line in path.read_text().splitlines(keepends=True):
            try:
                entry = json.loads(line) if line.endswith("\n") else None
            except ValueError:  # torn, and another appended to it: both are done again
                entry = None
            if entry is not None:
                entries[entry["key"]] = entry
        return entries

    def finished(self, entry: dict) -> None:
        """A run ended: its entry ({"key", "row", "path" or None}) made durable at once."""
        os.write(self._journal, (json.dumps(entry) + "\n").encode())
        os.fsync(self._journal)
        self.done[entry["key"]] = entry

    def close(self) -> None:
        os.close(self._journal)


def write_rows(path: Path, columns, rows: list[dict]) -> None:
    """results.csv, whole, at once."""
    text = io.StringIO(newline="")
    writer = csv.DictWriter(text, columns)
    writer.writeheader()
    writer.writerows(rows)
    write_atomically(path, text.getvalue())
