"""`qbo` run on many command lines, each in a child forked from one process that has
loaded the command line (a fresh interpreter each would cost a second a line):
`python -m tests.support.bad_options < cases.json` prints one JSON line per case,
{"argv", "exit", "stderr", "left"}: the exit code, what went to stderr, and what the
command left in its working directory (a fresh one each).  A child still running after
TIMEOUT_S is killed (the line was taken: a command started) and says so."""

from __future__ import annotations

import json
import os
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
    os.set_blocking(read_end, False)
    said, give_up = b"", time.monotonic() + TIMEOUT_S
    while (done := os.waitpid(child, os.WNOHANG))[0] == 0:
        if time.monotonic() > give_up:
            os.kill(child, signal.SIGKILL)
            done = os.waitpid(child, 0)
            said += b"[killed: still running after the timeout]"
            break
        said += _read(read_end)
        time.sleep(0.01)
    said += _read(read_end)
    os.close(read_end)
    left = sorted(os.listdir(cwd))
    return {"argv": argv, "exit": os.waitstatus_to_exitcode(done[1]),
            "stderr": said.decode(errors="replace"), "left": left}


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
