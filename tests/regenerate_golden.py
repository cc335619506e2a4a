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

from server.run import run
from sim.scenario import load_scenario

GOLDEN = Path(__file__).parent / "golden"
RUNS = (("experiment1", 1), ("experiment2", 1))


def golden_path(scenario: str, seed: int) -> Path:
    return GOLDEN / f"{scenario}_seed{seed}.transcript"


def deterministic_lines(transcript: Path) -> list[str]:
    """Each entry without its wall-time column."""
    return [line.split("\t", 1)[1] for line in transcript.read_text().splitlines()]


def fresh_transcript(scenario: str, seed: int, out: Path) -> list[str]:
    run(scenario, load_scenario(scenario), out, seed=seed)
    return deterministic_lines(out / "transcript.txt")


def main() -> int:
    with tempfile.TemporaryDirectory() as tmp:
        for scenario, seed in RUNS:
            lines = fresh_transcript(scenario, seed, Path(tmp) / f"{scenario}-{seed}")
            golden_path(scenario, seed).write_text("\n".join(lines) + "\n")
            print(f"written: {golden_path(scenario, seed)} ({len(lines)} entries)",
                  file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
