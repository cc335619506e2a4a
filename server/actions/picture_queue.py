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
from typing import TYPE_CHECKING

from sim.host.lifetime import children_ignore_ctrl_c, ignore_ctrl_c_and_end_with_parent
from sim.host.stopping import deferred
from sim.scenario import Box, Scenario

if TYPE_CHECKING:
    from sim.world import WorldPose


def _start_drawing(parent_pid: int) -> None:
    """The drawing process's start: it leaves Ctrl-C to its parent, ends with it, and
    loads matplotlib (its fonts too) and PyBullet while the first run goes on."""
    ignore_ctrl_c_and_end_with_parent(parent_pid)
    # its end, once the pool lets it go: at once, not after the interpreter's teardown
    # of matplotlib (0.13-0.17 s the server waited for it): every picture it drew is
    # written whole and renamed into place by then (sim/host/files.py)
    atexit.register(os._exit, 0)
    import server.actions.pictures
    import sim.snapshots  # noqa: F401

    server.actions.pictures.warm_up()


# in the drawing process: each run's copy of its world and the snapshots rendered in it
# so far, by the run's record folder, until its pictures are drawn
_SNAPSHOTS: dict[str, tuple[object, list[tuple[str, object]]]] = {}


def _render_in_this_process(run: str, scenario: Scenario, key: str, pose) -> None:
    """A drawing process's task: one snapshot of a run (sim/snapshots.py)."""
    from sim.snapshots import SnapshotWorld

    if run not in _SNAPSHOTS:
        _SNAPSHOTS[run] = (SnapshotWorld(scenario), [])
    copy, taken = _SNAPSHOTS[run]
    taken.append((key, copy.picture(pose)))


def _draw_in_this_process(data_path: str, run: str, scenario: Scenario,
                          last: tuple[str, WorldPose] | None) -> None:
    """A drawing process's task: a run's pictures, with the snapshots rendered for it
    and its `last` (key, pose), which the child that draws figure.png renders."""
    from server.actions.pictures import draw_record_from
    from sim.snapshots import SnapshotWorld

    copy, taken = _SNAPSHOTS.pop(run, (None, []))
    if last is not None and copy is None:
        copy = SnapshotWorld(scenario)

    def snapshots() -> list[tuple[str, object]]:
        if last is not None:
            taken.append((last[0], copy.picture(last[1])))
        return taken

    try:
        draw_record_from(data_path, snapshots if taken or last is not None else None)
    finally:
        if copy is not None:
            copy.close()


def _forget_in_this_process(run: str) -> None:
    """A drawing process's task: a run that is drawn no pictures lets its snapshots go
    (returning nothing: its images stay out of the pool's pipe)."""
    copy, _ = _SNAPSHOTS.pop(run, (None, []))
    if copy is not None:
        copy.close()


class PictureQueue:
    """Draws the runs' pictures in one background process, in the order they ended.

    Drawing takes 0.3-0.7 s a run; done on the listener's path it kept the next
    client waiting (answered `busy`) that long.  Here the run hands its data over
    and the listener is free at once.  The process is started by `start` (or on the
    first picture) and stopped, by `close`, after every picture handed over is written.

    It renders the runs' snapshots too (sim/snapshots.py), which the run's own thread
    did at 50-60 ms each: each as the run goes on after it, and one taken after the
    run's last decision (its goal reached) in the child that draws figure.png, beside
    the map, rather than before both (the server's exit waited for it).  The data goes
    through a file and only its name through the pool's pipe (a snapshot's pose is a
    few numbers): when the drawing process dies (killed, out of memory; a Ctrl-C no
    longer can: it is born ignoring SIGINT) with the pipe full, Python 3.11's pool
    never finishes shutting down (CPython gh-94777, fixed in 3.12): the server hung.
    A pool whose process died is replaced at the next task; the snapshots it had
    rendered are lost with it.
    """

    def __init__(self):
        self._pool: ProcessPoolExecutor | None = None
        self._pending: list[tuple[Path, Path, Future]] = []  # (data file, record, drawing)
        self._held: dict[Path, tuple[Scenario, str, WorldPose]] = {}  # a run's last snapshot

    def start(self) -> None:
        """Start the drawing process now, when a server starts, so that loading
        matplotlib (about as long as drawing) overlaps the first run instead of
        following it.  Once; later calls do nothing."""
        if self._pool is None:
            # a Ctrl-C must not end it while it imports, nor stop this process halfway
            # through starting it (the child then read a cut start: EOFError, a traceback)
            with deferred(), children_ignore_ctrl_c():
                self._pool = ProcessPoolExecutor(
                    1, mp_context=multiprocessing.get_context("spawn"),
                    initializer=_start_drawing, initargs=(os.getpid(),))
                self._pool.submit(int)  # a pool starts its process on the first task

    def snapshot(self, out_dir: Path, scenario: Scenario, key: str, pose: WorldPose) -> None:
        """A snapshot of the run recorded in `out_dir` at one of its moments (`key`,
        figure.png's caption), to be rendered from the world's `pose`: held until the run
        goes on (render_held) or its pictures are queued (draw); returns at once."""
        self.render_held(out_dir)
        self._held[out_dir] = (scenario, key, pose)

    def render_held(self, out_dir: Path) -> None:
        """The run recorded in `out_dir` goes on: the snapshot held for it is queued for
        rendering now.  Returns at once."""
        held = self._held.pop(out_dir, None)
        if held is not None:
            self._submit(_render_in_this_process, str(out_dir), *held)

    def draw(self, out_dir: Path, scenario: Scenario, obstacles: list[tuple[Box, bool]],
             track: list, events: list[dict], status: str) -> None:
        """Queue one run's pictures (see draw_record), with the snapshots queued for it
        before; returns at once."""
        descriptor, data_path = tempfile.mkstemp(prefix="qbo-pictures-", suffix=".pickle")
        with os.fdopen(descriptor, "wb") as data:
            pickle.dump((out_dir, scenario, obstacles, track, events, str(status)),
                        data, protocol=pickle.HIGHEST_PROTOCOL)
        held = self._held.pop(out_dir, None)
        drawing = self._submit(_draw_in_this_process, data_path, str(out_dir), scenario,
                               None if held is None else held[1:])
        self._pending.append((Path(data_path), out_dir, drawing))

    def forget(self, out_dir: Path) -> None:
        """The run recorded in `out_dir` ended without its pictures (a full disk, an
        error): the snapshots queued for it, and the copy of its world, are let go."""
        self._held.pop(out_dir, None)
        self._submit(_forget_in_this_process, str(out_dir))

    def _submit(self, task, *args) -> Future:
        self.start()
        try:
            return self._pool.submit(task, *args)
        except BrokenProcessPool:  # its process died (killed, out of memory): a new one,
            self._pool.shutdown(wait=True)  # and the snapshots it had rendered are lost
            self._pool = None
            self.start()
            return self._pool.submit(task, *args)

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
            self._held.clear()
