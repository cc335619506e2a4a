"""How `qbo run` ends, seen as a terminal sees it: its last line is its outcome (nothing
that a process left behind prints after it), every process it started is gone, none was
left a zombie while it ran, and the record is whole, also when the decision program
crashes.  (Signals and kills: tests/server/test_stopping.py.)"""

import json
import subprocess
import sys
import threading
import time

import psutil
import pytest

from tests.support.paths import REPO

CRASHING = """:- use_module('{wire}').
top(Host, Port) :- qbo_episode(Host, Port, once_then_crash).
once_then_crash(In, Out) :- qbo_read_block(In, _), qbo_send(Out, 'forward_Qbo(0.0)'),
    qbo_read_block(In, _), halt(3).
"""


class _Tree:
    """Every process below `root` while it runs, and any seen a zombie under a living
    parent (a child its parent did not wait for)."""

    def __init__(self, root: subprocess.Popen):
        self.seen: dict[int, str] = {}
        self.zombies: set[str] = set()
        self._root = psutil.Process(root.pid)
        self._thread = threading.Thread(target=self._watch, args=(root,), daemon=True)
        self._thread.start()

    def _watch(self, root: subprocess.Popen) -> None:
        while root.poll() is None:
            try:
                tree = self._root.children(recursive=True)
            except psutil.Error:
                return
            for process in tree:
                try:
                    if process.status() == psutil.STATUS_ZOMBIE:
                        # a moment between a child's exit and its parent's wait is no leak
                        time.sleep(0.5)
                        if process.status() == psutil.STATUS_ZOMBIE \
                                and psutil.pid_exists(process.ppid()):
                            self.zombies.add(self.seen.get(process.pid, str(process.pid)))
                    else:
                        self.seen[process.pid] = " ".join(process.cmdline())[:120]
                except psutil.Error:
                    continue
            time.sleep(0.05)

    def left(self) -> dict[int, str]:
        self._thread.join(10)
        give_up = time.monotonic() + 10
        while time.monotonic() < give_up:
            alive = {pid: command for pid, command in self.seen.items()
                     if psutil.pid_exists(pid)
                     and psutil.Process(pid).status() != psutil.STATUS_ZOMBIE}
            if not alive:
                return {}
            time.sleep(0.1)
        return alive


def _run(tmp_path, *args) -> tuple[subprocess.CompletedProcess, _Tree]:
    process = subprocess.Popen([sys.executable, "-m", "server.cli", "run", "experiment1",
                                "--out", str(tmp_path / "run"), *args], cwd=REPO,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    tree = _Tree(process)
    said, _ = process.communicate(timeout=300)  # to EOF: whoever still holds the pipe
    return subprocess.CompletedProcess(process.args, process.returncode, said), tree


@pytest.mark.slow
def test_a_run_ends_on_its_outcome_with_nothing_left(tmp_path):
    done, tree = _run(tmp_path)
    last = done.stdout.strip().splitlines()[-1]
    assert done.returncode == 0, done.stdout[-3000:]
    assert last.startswith("qbo run: experiment1 seed 1: reached"), done.stdout[-1000:]
    assert not tree.zombies, tree.zombies
    assert not tree.left(), tree.seen
    assert {path.name for path in (tmp_path / "run").iterdir()} >= {
        "summary.json", "transcript.txt", "trace.jsonl", "run.mcap", "trajectory.png",
        "figure.png", "log.txt"}


@pytest.mark.slow
def test_a_crashing_decision_program_leaves_a_whole_record(tmp_path):
    program = tmp_path / "crashing.pl"
    program.write_text(CRASHING.replace("{wire}", str(REPO / "prolog" / "qbo_wire")))
    done, tree = _run(tmp_path, "--program", str(program), "--no-pictures")
    lines = done.stdout.strip().splitlines()
    assert done.returncode == 1, done.stdout[-3000:]
    assert lines[-1].startswith("qbo run: experiment1 seed 1: client_disconnected"), lines[-3:]
    assert "Traceback" not in done.stdout, done.stdout[-3000:]
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    assert summary["status"] == "client_disconnected" and summary["decisions"] == 1, summary
    left = sorted(path.name for path in (tmp_path / "run").iterdir())
    assert "run.mcap" in left and not [n for n in left if n.endswith((".partial", ".tmp"))], left
    assert not tree.zombies, tree.zombies
    assert not tree.left(), tree.seen


@pytest.mark.slow
def test_a_run_started_without_its_standard_streams_keeps_a_whole_record(tmp_path):
    """`qbo run ... >&- 2>&- <&-`: Python leaves sys.stdout None, and the first file
    opened would take fd 1 (a record, into which PyBullet's C warnings and the children
    would then print).  It runs as if its output went to /dev/null."""
    import os

    def closed() -> None:
        for fd in (0, 1, 2):
            os.close(fd)

    out = tmp_path / "run"
    done = subprocess.run([sys.executable, "-m", "server.cli", "run", "experiment1",
                           "--no-pictures", "--no-mcap", "--out", str(out)], cwd=REPO,
                          preexec_fn=closed, timeout=300)
    assert done.returncode == 0, sorted(p.name for p in out.iterdir()) if out.exists() else out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["status"] == "reached", summary
    transcript = (out / "transcript.txt").read_text().splitlines()
    assert transcript and all(line.count("\t") >= 2 for line in transcript), transcript[:5]
    for line in (out / "trace.jsonl").read_text().splitlines():
        json.loads(line)  # every line a record's, none a print's
