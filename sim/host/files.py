"""Record files written whole: a temporary file beside the target, then a rename.

The one writer of every package's records (run summaries, evaluation rows,
pictures, trained models, reports): an interrupted run leaves the old file or the new
one, never half of one.  (sim/host/: the machine's helpers)
"""

from __future__ import annotations

from pathlib import Path


def write_atomically(path: Path, content: str | bytes) -> None:
    """Write `content` (text as UTF-8, or bytes) to `path` in one rename."""
    tmp = path.with_name(path.name + ".tmp")
    if isinstance(content, str):
        tmp.write_text(content, encoding="utf-8")
    else:
        tmp.write_bytes(content)
    tmp.replace(path)
