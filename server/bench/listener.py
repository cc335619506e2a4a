"""`--part listener`: how long the next client waits after an episode ends, however the
last one left.
"""

from __future__ import annotations

import subprocess
import time

from server.bench.rows import Row
from server.wire.line_client import LineClient


def _first_block_after(address: tuple[str, int], ended: float) -> float:
    """Seconds from `ended` until a new client gets a sensor block (`busy` is retried)."""
    while True:
        client = LineClient(address)
        first = client.reader.readline()
        client.close()
        if first != b"busy\n":
            return time.perf_counter() - ended


def bench_listener(rounds: int = 4) -> list[Row]:
    """How long the next client waits after an episode ends, for the three ways a
    client leaves: a quick exit, a protocol error, a disconnect in the middle of an
    action (`qbo serve experiment1 --out`, pictures drawn)."""
    import sys
    import tempfile

    waits: dict[str, list[float]] = {"quick exit": [], "protocol error": [],
                                     "disconnect mid-action": []}
    with tempfile.TemporaryDirectory() as tmp:
        server = subprocess.Popen(
            [sys.executable, "-m", "server.cli", "serve", "experiment1", "--port", "0",
             "--out", tmp], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        try:
            host, port = server.stdout.readline().split()[4].rsplit(":", 1)
            address = (host, int(port))
            _first_block_after(address, time.perf_counter())  # the first world is built
            for _ in range(rounds):
                for kind, leaving in waits.items():
                    client = LineClient(address)
                    while client.reader.readline() == b"busy\n":  # the last probe's episode
                        client.close()
                        client = LineClient(address)
                    client.lines(3)
                    if kind == "protocol error":  # three bad lines: the server closes
                        client.conn.sendall(b"bad\nbad\nbad\n")
                        client.reader.read()
                    elif kind == "disconnect mid-action":
                        client.conn.sendall(b"forward_Qbo(0.0)\n")
                        time.sleep(0.05)
                    client.close()
                    leaving.append(_first_block_after(address, time.perf_counter()))
        finally:
            server.terminate()
            server.wait(60)
    rows = []
    for kind, seconds in waits.items():
        worst = max(seconds)
        rows.append(Row("listener", f"next client's first block, {kind} (worst of {rounds})",
                        worst, "s wall", "<= 0.2", None, worst <= 0.2))
    return rows
