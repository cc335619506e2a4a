"""server/wire/prestart.py: a child forked at a program's start runs the command line it
is sent, its own process from then on; one that is sent none ends with its parent."""

import os
import subprocess
import sys
import textwrap
import threading
import time

import psutil
import pytest

from server.wire.prestart import Prestarted
from tests.support.paths import REPO

# a program of its own (the child is forked from it, never from pytest's process, whose
# threads a fork would copy locks of): `parent.py MODE` says its child's pid on stderr;
# the child, once it has begun its command, says that command line and its parent
PROGRAM = textwrap.dedent("""
    import os, signal, subprocess, sys, time
    from server.wire.prestart import Prestarted

    def prepare():
        time.sleep(0.3)  # what it loads

    def program():
        print(" ".join(sys.argv[1:]), os.getppid(), flush=True)
        time.sleep(float(sys.argv[2]))
        sys.exit(7)

    if __name__ == "__main__":
        mode = sys.argv[1]
        child = Prestarted.fork(prepare, program)
        print(child.pid, file=sys.stderr, flush=True)
        if mode == "none":  # the parent ends with no command for it (a usage error)
            sys.exit(2)
        child.start(["serve", "0.5"])
        if mode == "killed loading":  # outright, the command line sent, not begun
            os.kill(os.getpid(), signal.SIGKILL)
        began = child.stdout.readline().strip()
        if mode == "killed":  # outright, once the child has begun its command
            os.kill(os.getpid(), signal.SIGKILL)
        try:  # it sleeps 0.5 s in its command
            child.wait(0.05)
        except subprocess.TimeoutExpired:
            print("still running", end=" ")
        print(began, child.wait(30), child.poll(), flush=True)
""")


def _parent(tmp_path, mode: str) -> tuple[subprocess.CompletedProcess, int]:
    program = tmp_path / "parent.py"
    program.write_text(PROGRAM)
    done = subprocess.run([sys.executable, str(program), mode], capture_output=True,
                          text=True, timeout=60, env={**os.environ, "PYTHONPATH": str(REPO)})
    return done, int(done.stderr.split()[0])


def _ended_within(pid: int, seconds: float) -> bool:
    give_up = time.monotonic() + seconds
    while time.monotonic() < give_up:
        try:
            if psutil.Process(pid).status() == psutil.STATUS_ZOMBIE:
                return True
        except psutil.NoSuchProcess:
            return True
        time.sleep(0.02)
    return False


def test_the_child_runs_the_command_line_it_is_sent_and_its_exit_is_waited_for(tmp_path):
    done, child = _parent(tmp_path, "started")
    assert done.returncode == 0, done.stderr
    said = done.stdout.split()
    assert said[:4] == ["still", "running", "serve", "0.5"] and said[5:] == ["7", "7"], said
    parent = said[4]
    assert not psutil.pid_exists(child), "the child was not reaped"
    assert parent.isdigit() and int(parent) != child, done.stdout


def test_a_child_that_has_not_begun_its_command_ends_with_its_parent(tmp_path):
    """Its parent ends while it still loads (0.3 s), sent no command line (a usage error)
    or killed outright: it is killed then, not left to load and run."""
    for mode, code in (("none", 2), ("killed loading", -9)):
        done, child = _parent(tmp_path, mode)
        assert done.returncode == code, (mode, done.stderr)
        assert _ended_within(child, 0.2), f"{mode}: child {child} outlived its parent"


def test_a_child_that_began_its_command_outlives_a_parent_killed_outright(tmp_path):
    """As a spawned server: a `qbo run` killed outright leaves it to finish its record."""
    done, child = _parent(tmp_path, "killed")
    assert done.returncode == -9, done.stderr
    assert psutil.pid_exists(child), "the child died with its parent"
    assert _ended_within(child, 10), f"child {child} did not end"


def test_a_process_with_threads_is_refused():
    """As pytest's own (xdist's workers have threads): a fork would copy their locks."""
    stop = threading.Event()
    waiting = threading.Thread(target=stop.wait)
    waiting.start()
    try:
        with pytest.raises(RuntimeError, match=r"before any thread starts, and \d+ run already"):
            Prestarted.fork(lambda: None, lambda: None)
    finally:
        stop.set()
        waiting.join()
