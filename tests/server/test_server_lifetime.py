"""qbo serve's lifetime: a client lost in the middle of an action, a killed server, an
interrupted one: the next client is served, nothing is left running, the record is whole."""

import contextlib
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from server.evaluation.workers import process_alive
from server.wire.line_client import LineClient
from tests.support.mcap_files import read_mcap


def _serve(tmp_path, *extra):
    """`qbo serve experiment1` on a free port; returns the process and its address."""
    errors = (tmp_path.parent / f"{tmp_path.name}-serve.err").open("w")  # never a full pipe
    server = subprocess.Popen(
        [sys.executable, "-m", "server.cli", "serve", "experiment1", "--port", "0",
         "--out", str(tmp_path), *extra],
        stdout=subprocess.PIPE, stderr=errors, text=True)
    line = server.stdout.readline()
    assert line.startswith("qbo serve: listening on"), (line, errors.name)
    host, port = line.split()[4].rsplit(":", 1)
    return server, (host, int(port))


@pytest.mark.slow
def test_disconnect_in_the_middle_of_forward_and_the_next_client(tmp_path):
    """A client that leaves during forward_Qbo leaves a complete record, pictures too;
    the next client is served once the episode has ended, and its pictures are drawn in
    the background.  How soon it is served is measured in `qbo bench --part listener`;
    the 30 s bound here is what must never happen, far above a loaded machine's time."""
    server, address = _serve(tmp_path, "--runs", "2")
    try:
        client = LineClient(address)
        client.lines(4)
        client.conn.sendall(b"forward_Qbo(0.0)\n")
        client.close()
        summary = tmp_path / "run1" / "summary.json"  # written when the episode ends
        deadline = time.monotonic() + 60
        while not summary.exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        ended = time.monotonic()
        busy = 0
        while True:  # `busy` only while the first episode closes its world
            client = LineClient(address)
            first = client.lines(1)
            client.close()
            if first != [b"busy\n"] or time.monotonic() - ended > 30.0:
                break
            busy += 1
            time.sleep(0.01)
        assert first == [b"0.0\n"], f"the next client was answered busy {busy} times for " \
                                     f"30 s after the episode ended"
        server.wait(60)
    finally:
        server.kill()
    record = json.loads(summary.read_text())
    assert record["status"] == "client_disconnected", record
    assert record["decisions"] == 1
    transcript = (tmp_path / "run1" / "transcript.txt").read_text().splitlines()
    assert transcript[-1].endswith("end\tclient_disconnected"), transcript[-3:]
    for episode in ("run1", "run2"):  # drawn before the server exited
        assert (tmp_path / episode / "trajectory.png").exists(), episode
        assert (tmp_path / episode / "figure.png").exists(), episode
    assert not list(tmp_path.glob("*/*.tmp")), "a half-written file was left"


def _children(pid: int) -> list[int]:
    with open(f"/proc/{pid}/task/{pid}/children") as listing:
        return [int(child) for child in listing.read().split()]


@pytest.mark.slow
def test_a_killed_server_leaves_no_process_behind(tmp_path):
    """The server's drawing process ends with the server, even on SIGKILL."""
    server, address = _serve(tmp_path)
    children: list[int] = []
    try:
        client = LineClient(address)
        client.lines(4)
        client.close()  # the episode ends: its pictures start the drawing process
        deadline = time.monotonic() + 60
        while not (tmp_path / "run1" / "figure.png").exists() \
                and time.monotonic() < deadline:
            time.sleep(0.05)
        children = _children(server.pid)
        assert children, "the server started no drawing process"
        server.kill()
        server.wait(30)
        deadline = time.monotonic() + 10
        while any(process_alive(c) for c in children) and time.monotonic() < deadline:
            time.sleep(0.1)
        left = [c for c in children if process_alive(c)]
        assert not left, f"processes left after the server was killed: {left}"
    finally:
        server.kill()
        for child in children:  # by pid, should the assertion above have failed
            with contextlib.suppress(ProcessLookupError):
                os.kill(child, signal.SIGKILL)


@pytest.mark.slow
@pytest.mark.parametrize("how", [signal.SIGINT, signal.SIGTERM])
def test_interrupted_server_records_interrupted(tmp_path, how):
    """SIGINT or SIGTERM during an action: summary.json says `interrupted`, the transcript
    runs to its last line."""
    server, address = _serve(tmp_path, "--runs", "1")
    try:
        client = LineClient(address)
        client.lines(4)
        client.conn.sendall(b"search_Qbo(0.0)\n")  # a long action: seconds of robot time
        time.sleep(0.3)
        server.send_signal(how)
        assert server.wait(60) == 128 + how  # as a shell reports the signal
        client.close()
    finally:
        server.kill()
    record = json.loads((tmp_path / "summary.json").read_text())
    assert record["status"] == "interrupted", record
    transcript = (tmp_path / "transcript.txt").read_text().splitlines()
    # the signal lands during the action or, on a fast machine, just after its reply
    assert any(line.endswith("client\tsearch_Qbo(0.0)") for line in transcript), transcript
    assert all(len(line.split("\t")) == 4 for line in transcript), transcript
    assert transcript[-1].endswith("end\tinterrupted"), transcript[-3:]
    assert not list(tmp_path.glob("*.tmp*")), "a half-written file was left"
    assert not list(tmp_path.glob("*.partial")), "run.mcap was not finished"
    _, messages = read_mcap(tmp_path / "run.mcap")  # whole: its summary reads back
    assert messages["/log"][-1][1].message == "end: interrupted"
