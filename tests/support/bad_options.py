"""`qbo` run on many command lines, each in a child forked from one process that has
loaded the command line (a fresh interpreter each would cost a second a line):
`python -m tests.support.bad_options < cases.json` prints one JSON line per case,
{"argv", "exit", "stderr", "left"}: the exit code, what went to stderr, and what the
command left in its working directory (a fresh one each).  A child still running after
TIMEOUT_S is killed (the line was taken: a command started) and says so."""

from __future__ import annotations

import json
import os
import select
import shutil
import signal
import sys
import tempfile
import time
import traceback

TIMEOUT_S = 30.0


def run_case(argv: list[str]) -> dict:
    from server.cli import main

    cwd = tempfile.mkdtemp(prefix="qbo-bad-option-")
    read_end, write_end = os.pipe()
    child = os.fork()
    if child == 0:  # the command, with stderr to the pipe and stdout nowhere
        os.chdir(cwd)
        os.dup2(write_end, 2)
        os.dup2(os.open(os.devnull, os.O_WRONLY), 1)
        try:
            code = main(argv)
        except SystemExit as exit_:
            code = exit_.code if isinstance(exit_.code, int) else 1
        except BaseException:
            traceback.print_exc()
            code = 99
        sys.stderr.flush()
        os._exit(code)
    os.close(write_end)
    said = _collect(child, read_end)
    os.close(read_end)
    done = os.waitpid(child, 0)
    left = sorted(os.listdir(cwd))
    shutil.rmtree(cwd, ignore_errors=True)
    return {"argv": argv, "exit": os.waitstatus_to_exitcode(done[1]),
            "stderr": said.decode(errors="replace"), "left": left}


def _collect(child: int, read_end: int) -> bytes:
    """What the child wrote to stderr until it exited, woken by either (not a polling
    sleep: 128 cases slept 10 ms each so), or, once TIMEOUT_S has passed, killed."""
    exited = os.pidfd_open(child)
    said, watched, give_up = b"", [read_end, exited], time.monotonic() + TIMEOUT_S
    try:
        while (left := give_up - time.monotonic()) > 0:
            ready, _, _ = select.select(watched, [], [], left)
            if exited in ready:
                os.set_blocking(read_end, False)
                return said + _read(read_end)
            if not (chunk := os.read(read_end, 1 << 16)):
                watched = [exited]  # stderr closed: only the exit is left to wait for
            said += chunk
        os.kill(child, signal.SIGKILL)
        return said + b"[killed: still running after the timeout]"
    finally:
        os.close(exited)


def _read(fd: int) -> bytes:
    try:
        return os.read(fd, 1 << 16)
    except BlockingIOError:
        return b""


def main() -> None:
    for argv in json.load(sys.stdin):
        print(json.dumps(run_case(argv)), flush=True)


if __name__ == "__main__":
    main()
