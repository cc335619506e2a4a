"""The queue that draws a run's pictures (server/actions/pictures.py) in a process of its
own, so that neither the listener nor the server's start waits for them: this module
does not import matplotlib, which only the drawing process loads.
"""

from __future__ import annotations

import atexit
import multiprocessing
import os
import pickle
import sys
import tempfile
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path

from sim.host.lifetime import children_ignore_ctrl_c, ignore_ctrl_c_and_end_with_parent
from sim.scenario import Box, Scenario


def _start_drawing(parent_pid: int) -> None:
    """The drawing process's start: it leaves Ctrl-C to its parent, ends with it, and
    loads matplotlib while the first run goes on."""
    ignore_ctrl_c_and_end_with_parent(parent_pid)
    # its end, once the pool lets it go: at once, not after the interpreter's teardown
    # of matplotlib (0.13-0.17 s the server waited for it): every picture it drew is
    # written whole and renamed into place by then (sim/host/files.py)
    atexit.register(os._exit, 0)
    import server.actions.pictures  # noqa: F401


def _draw_in_this_process(data_path: str) -> None:
    """The drawing process's task."""
    from server.actions.pictures import draw_record_from

    draw_record_from(data_path)


class PictureQueue:
    """Draws the runs' pictures in one background process, in the order they ended.

    Drawing takes 0.3-0.7 s a run; done on the listener's path it kept the next
    client waiting (answered `busy`) that long.  Here the run hands its data over
    and the listener is free at once.  The process is started by `start` (or on the
    first picture) and stopped, by `close`, after every picture handed over is written.

    The data goes through a file, and only its name through the pool's pipe: a snapshot
    is 230 kB, and when the drawing process dies (killed, out of memory; a Ctrl-C no
    longer can: it is born ignoring SIGINT) with the pipe full, Python 3.11's pool
    never finishes shutting down (CPython gh-94777, fixed in 3.12): the server hung.
    A pool whose process died is replaced at the next picture.
    """

    def __init__(self):
        self._pool: ProcessPoolExecutor | None = None
        self._pending: list[tuple[Path, Path, Future]] = []  # (data file, record, drawing)

    def start(self) -> None:
        """Start the drawing process now, when a server starts, so that loading
        matplotlib (about as long as drawing) overlaps the first run instead of
        following it.  Once; later calls do nothing."""
        if self._pool is None:
            with children_ignore_ctrl_c():  # a Ctrl-C must not end it while it imports
                self._pool = ProcessPoolExecutor(
                    1, mp_context=multiprocessing.get_context("spawn"),
                    initializer=_start_drawing, initargs=(os.getpid(),))
                self._pool.submit(int)  # a pool starts its process on the first task

    def draw(self, out_dir: Path, scenario: Scenario, obstacles: list[tuple[Box, bool]],
             track: list, events: list[dict], snapshots: list[tuple[str, object]],
             status: str) -> None:
        """Queue one run's pictures (see draw_record); returns at once."""
        self.start()
        descriptor, data_path = tempfile.mkstemp(prefix="qbo-pictures-", suffix=".pickle")
        with os.fdopen(descriptor, "wb") as data:
            pickle.dump((out_dir, scenario, obstacles, track, events, snapshots, str(status)),
                        data, protocol=pickle.HIGHEST_PROTOCOL)
        try:
            drawing = self._pool.submit(_draw_in_this_process, data_path)
        except BrokenProcessPool:  # its process died (killed, out of memory): a new one
            self._pool.shutdown(wait=True)
            self._pool = None
            self.start()
            drawing = self._pool.submit(_draw_in_this_process, data_path)
        self._pending.append((Path(data_path), out_dir, drawing))

    def wait(self) -> None:
        """Block until every queued picture is written; a failure is reported on stderr
        (the run's record stays valid without its pictures)."""
        while self._pending:
            data_path, out_dir, future = self._pending[0]
            try:
                future.result()
            except Exception as error:
                print(f"qbo: the pictures of {out_dir} were not drawn: {error!r}",
                      file=sys.stderr, flush=True)
            data_path.unlink(missing_ok=True)  # a drawing process that died left it
            self._pending.pop(0)

    def close(self) -> None:
        """Wait for the queued pictures, then stop the drawing process (joined); also
        when interrupted, the drawing process finishing what it was given."""
        try:
            self.wait()
        finally:
            if self._pool is not None:
                self._pool.shutdown(wait=True)
                self._pool = None
            for data_path, _, _ in self._pending:
                data_path.unlink(missing_ok=True)
            self._pending.clear()
