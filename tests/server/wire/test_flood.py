"""A flood of other clients while an episode runs (hundreds of connections a second, idle
ones, a megabyte without a newline, garbage, connect-and-vanish): each is answered `busy`
or closed within a second, the server's largest memory is within 20 MB of an undisturbed
one's, and the episode's transcript and summary are the undisturbed run's."""

import itertools
import json
import os
import socket
import subprocess
import sys
import threading
import time

import psutil
import pytest

from server.wire.decision_client import DECIDE_PL
from server.wire.handshake import await_handshake
from tests.support.paths import REPO
from tests.support.regenerate_golden import deterministic_lines, golden_path

ANSWER_WITHIN_S = 1.0
MAX_CLIENTS = 2000  # the flood's bound, whatever the episode's length
RSS_GROWTH_MB = 20


def _served(out) -> tuple[subprocess.Popen, tuple[str, int]]:
    """`qbo serve experiment1` for one run, and where it listens (its handshake)."""
    read_end, write_end = os.pipe()
    server = subprocess.Popen([sys.executable, "-m", "server.cli", "serve", "experiment1",
                               "--port", "0", "--out", str(out), "--runs", "1",
                               "--no-pictures", "--ready-fd", str(write_end)], cwd=REPO,
                              pass_fds=(write_end,), stdout=subprocess.DEVNULL)
    os.close(write_end)
    said = await_handshake(read_end)
    assert said is not None and "address" in said, said
    return server, (said["address"][0], said["address"][1])


def _program(address) -> subprocess.Popen:
    return subprocess.Popen(["swipl", "-q", "-g", f"top('{address[0]}',{address[1]})", "-t",
                             "halt", str(DECIDE_PL)], stdout=subprocess.DEVNULL)


def _one_client(address, kind: str) -> tuple[str, float, bytes]:
    """One flooding client of `kind`: what it got, and how long until it was closed."""
    started = time.monotonic()
    got = b""
    with socket.create_connection(address, timeout=5) as client:
        try:
            if kind == "megabyte":
                client.sendall(b"x" * (1 << 20))
            elif kind == "garbage":
                client.sendall(b"\x00\xff forward_Qbo(1e999)\r\r\n" * 50)
            elif kind == "vanish":
                return kind, 0.0, b""
            while chunk := client.recv(4096):  # idle ones send nothing and wait
                got += chunk
        except (ConnectionResetError, BrokenPipeError):
            pass  # closed on it while it was sending: closed all the same
    return kind, time.monotonic() - started, got


def _flood(address, stop: threading.Event, ends: list) -> None:
    kinds = itertools.cycle(["idle", "idle", "megabyte", "garbage", "vanish", "idle"])
    for _ in range(MAX_CLIENTS):
        if stop.is_set():
            return
        try:
            ends.append(_one_client(address, next(kinds)))
        except ConnectionRefusedError:  # the server stopped listening: the episode ended
            return


class _PeakMemory:
    """The largest RSS a process had (MB), sampled every 20 ms until it ends."""

    def __init__(self, pid: int):
        self.peak_mb = 0.0
        self._process = psutil.Process(pid)
        self._thread = threading.Thread(target=self._sample, daemon=True)
        self._thread.start()

    def _sample(self) -> None:
        try:
            while self._process.is_running():
                self.peak_mb = max(self.peak_mb, self._process.memory_info().rss / 2**20)
                time.sleep(0.02)
        except psutil.Error:
            return  # it ended

    def join(self) -> float:
        self._thread.join(30)
        return self.peak_mb


def _summary_without_wall_times(out) -> dict:
    summary = json.loads((out / "summary.json").read_text())
    return {key: value for key, value in summary.items() if "wall" not in key}


@pytest.mark.slow
def test_a_flood_of_clients_leaves_the_episode_undisturbed(tmp_path):
    calm_server, calm_address = _served(tmp_path / "calm")
    calm_memory = _PeakMemory(calm_server.pid)
    assert _program(calm_address).wait(120) == 0
    assert calm_server.wait(60) == 0
    calm_mb = calm_memory.join()  # what the episode itself takes

    server, address = _served(tmp_path / "flooded")
    memory = _PeakMemory(server.pid)
    program = _program(address)
    transcript = tmp_path / "flooded" / "transcript.txt"
    give_up = time.monotonic() + 60
    while not transcript.exists():  # the program is the client being served
        assert time.monotonic() < give_up and program.poll() is None, "never connected"
        time.sleep(0.01)
    stop, ends = threading.Event(), []
    flood = threading.Thread(target=_flood, args=(address, stop, ends))
    flood.start()
    try:
        assert program.wait(120) == 0
    finally:
        stop.set()
        flood.join(30)
    assert server.wait(60) == 0
    peak_mb = memory.join()
    slow = [(kind, round(took, 3)) for kind, took, _ in ends if took > ANSWER_WITHIN_S]
    unanswered = [(kind, got[:20]) for kind, _, got in ends
                  if kind != "vanish" and got not in (b"busy\n", b"")]
    assert len(ends) >= 100, f"only {len(ends)} clients came while the episode ran"
    assert not slow and not unanswered, (len(ends), slow[:5], unanswered[:5])
    # the server's memory at its largest, beside an undisturbed one's
    assert peak_mb - calm_mb <= RSS_GROWTH_MB, (calm_mb, peak_mb, len(ends))
    assert deterministic_lines(transcript) == \
        golden_path("experiment1", 1).read_text().splitlines()
    assert _summary_without_wall_times(tmp_path / "flooded") == \
        _summary_without_wall_times(tmp_path / "calm")
