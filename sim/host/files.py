"""Record files written whole: a temporary file beside the target, then a rename.

The one writer of every package's records (run summaries, evaluation rows, pictures,
trained models, reports): an interrupted run leaves the old file or the new one, never
half of one, and a disk that is full is a RecordError naming the file.  A record's last
file can be given room kept for it beforehand (`Reserve`), so that a run whose disk fills
still says why it ended; a file appended line by line is cut at its last whole line.
"""

from __future__ import annotations

import contextlib
import os
from pathlib import Path

from sim.errors import RecordError


def write_atomically(path: Path, content: str | bytes) -> None:
    """Write `content` (text as UTF-8, or bytes) to `path` in one rename."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        if isinstance(content, str):
            tmp.write_text(content, encoding="utf-8")
        else:
            tmp.write_bytes(content)
        tmp.replace(path)
    except OSError as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        raise cannot_write(path, exc) from exc


def cannot_write(path: Path | str, exc: OSError) -> RecordError:
    """The RecordError of a record file that could not be written (a full disk), its
    message naming the file and the system's reason."""
    return RecordError(f"cannot write {path}: {exc.strerror or exc}")


class Reserve:
    """Room kept on a record's disk for its last file: `size` bytes in a hidden file
    beside it, given back (removed) just before that file is written."""

    def __init__(self, folder: Path, size: int = 1 << 16):
        self.path = folder / ".reserved-for-the-summary"
        try:
            kept = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
            try:  # the blocks taken now, none written: zeros written and synced cost a
                os.posix_fallocate(kept, 0, size)  # journal commit, 0.2-190 ms on ext4
            finally:
                os.close(kept)
        except OSError:  # no room even for that: there is nothing to keep
            self.release()

    def release(self) -> None:
        with contextlib.suppress(OSError):
            self.path.unlink()


def cut_to_last_line(path: Path) -> None:
    """Drop what follows a file's last newline (a line that a full disk cut short)."""
    with contextlib.suppress(OSError), path.open("rb+") as file:
        data = file.read()
        file.truncate(data.rfind(b"\n") + 1)
