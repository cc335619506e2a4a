"""Rewrite the golden transcripts in tests/golden/ from fresh runs.

    make golden        # then review `git diff tests/golden` before committing

A golden transcript keeps each entry's robot time, side and text (not the wall time,
which varies run to run); PyBullet DIRECT is deterministic for identical commands, so
a run of the same scenario and seed reproduces it exactly on this kind of machine.
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

from tests.support.records import record_run

GOLDEN = Path(__file__).parents[1] / "golden"
# (scenario, seed, program): decide.pl's files keep their first names
RUNS = (("experiment1", 1, "decide"), ("experiment2", 1, "decide"),
        ("experiment1", 1, "beliefs"), ("experiment2", 1, "beliefs"))


def golden_path(scenario: str, seed: int, program: str = "decide") -> Path:
    suffix = "" if program == "decide" else f"_{program}"
    return GOLDEN / f"{scenario}_seed{seed}{suffix}.transcript"


def deterministic_lines(transcript: Path) -> list[str]:
    """Each entry without its wall-time column."""
    return [line.split("\t", 1)[1] for line in transcript.read_text().splitlines()]


def fresh_transcript(scenario: str, seed: int, out: Path, program: str = "decide") -> list[str]:
    record_run(scenario, seed, program, out, pictures=False)  # the transcript is all it reads
    return deterministic_lines(out / "transcript.txt")


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        for scenario, seed, program in RUNS:
            lines = fresh_transcript(scenario, seed, Path(tmp) / f"{scenario}-{seed}-{program}",
                                     program)
            path = golden_path(scenario, seed, program)
            path.write_text("\n".join(lines) + "\n")
            print(f"written: {path} ({len(lines)} entries)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
