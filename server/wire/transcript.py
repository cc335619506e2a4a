"""The transcript of an episode: every wire line in and out, with side and time.

One entry a line, tab-separated, flushed as it is written so that an interrupted run
keeps everything up to its last line:

    wall_s  sim_s  side  text

`wall_s` is seconds since the episode began (varies run to run); `sim_s` is the
robot's clock (deterministic in simulation).  Sides: `server` (a line sent),
`client` (a line received), `error` (a bad line and why), `end` (the status).
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TextIO

from sim.host.files import cannot_write, cut_to_last_line

SIDES = ("server", "client", "error", "end")
TranscriptListener = Callable[[float, str, str], None]  # (sim_s, side, text)


class Transcript:
    """Appends entries to a file (or keeps them in memory when `path` is None)."""

    def __init__(self, path: Path | None, sim_clock: Callable[[], float] = lambda: 0.0, *,
                 listener: TranscriptListener | None = None):
        """`listener(sim_s, side, text)`, when given, is told each entry as it is added
        (the Foxglove recorder's `wire`)."""
        self._sim_clock = sim_clock
        self._listener = listener
        self._start = time.perf_counter()
        self._file: TextIO | None = None
        self.entries: list[tuple[str, str]] = []
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            self._file = path.open("w", encoding="ascii", buffering=1)

    def record(self, side: str, text: str) -> None:
        """Add one entry; `text` must be one line of ASCII."""
        if side not in SIDES:
            raise ValueError(f"unknown transcript side {side!r}, expected one of {SIDES}")
        self.entries.append((side, text))
        if self._listener is not None:
            self._listener(self._sim_clock(), side, text)
        if self._file is not None:
            wall = time.perf_counter() - self._start
            try:
                self._file.write(f"{wall:.6f}\t{self._sim_clock():.3f}\t{side}\t{text}\n")
            except OSError as exc:  # the disk is full: the file keeps its whole lines
                self._fail(exc)

    def record_sent(self, payload: bytes) -> None:
        """One `server` entry per line of a reply that went out in one send."""
        for line in payload.decode("ascii").splitlines():
            self.record("server", line)

    def _fail(self, exc: OSError) -> None:
        name = self._file.name
        with contextlib.suppress(OSError):
            self._file.close()
        self._file = None
        cut_to_last_line(Path(name))
        raise cannot_write(name, exc) from exc

    def close(self) -> None:
        if self._file is not None:
            try:
                self._file.close()
            except OSError as exc:
                self._fail(exc)
            self._file = None


def transcript_name(goals: Sequence[str], index: int) -> str:
    """The file of goal `index` (from 0): transcript.txt for a single goal; for a mission
    of several one per goal, `transcript-2-blue.txt` (docs/reference/protocol.md, Missions)."""
    if len(goals) == 1:
        return "transcript.txt"
    return f"transcript-{index + 1}-{goals[index]}.txt"


def read_transcript(path: Path) -> list[tuple[str, str, str]]:
    """The (sim_s, side, text) of each entry of a transcript file, wall time dropped."""
    entries = []
    for number, line in enumerate(path.read_text(encoding="ascii").splitlines(), 1):
        fields = line.split("\t", 3)
        if len(fields) != 4 or fields[2] not in SIDES:
            raise ValueError(f"{path}:{number}: not a transcript entry: {line!r}")
        entries.append((fields[1], fields[2], fields[3]))
    return entries
