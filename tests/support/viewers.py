"""A Foxglove WebSocket viewer for the tests: what a Foxglove or Lichtblick client does
when it connects to `qbo serve --live` (subprotocol foxglove.sdk.v1)."""

from __future__ import annotations

import base64
import contextlib
import json
import struct
import subprocess
import sys
import threading
import time

from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect


class LiveClient:
    """A Foxglove WebSocket client (subprotocol foxglove.sdk.v1) for the tests."""

    def __init__(self, port: int):
        # no keepalive pings: a test that reads late must not be cut off for it (on a
        # busy machine the pong waited behind unread messages: "keepalive ping failed")
        self._connection = connect(f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"],
                                   open_timeout=10, ping_interval=None)
        self.channels: dict[str, dict] = {}
        self.times: list[int] = []  # the server's time broadcasts, nanoseconds
        self._decoders = DecoderFactory()

    def __enter__(self) -> LiveClient:
        self.socket = self._connection.__enter__()
        return self

    def __exit__(self, *exc_info) -> None:
        self._connection.__exit__(*exc_info)

    def await_channels(self, topics, timeout_s: float = 10.0) -> None:
        deadline = time.monotonic() + timeout_s
        while not set(topics) <= set(self.channels):
            message = self.socket.recv(timeout=max(0.01, deadline - time.monotonic()))
            if isinstance(message, str):
                parsed = json.loads(message)
                if parsed["op"] == "advertise":
                    self.channels.update({c["topic"]: c for c in parsed["channels"]})

    def subscribe(self, topics) -> None:
        self.socket.send(json.dumps({"op": "subscribe", "subscriptions": [
            {"id": i, "channelId": self.channels[topic]["id"]}
            for i, topic in enumerate(topics)]}))
        self._subscribed = list(topics)

    def unsubscribe(self) -> None:
        self.socket.send(json.dumps({"op": "unsubscribe",
                                     "subscriptionIds": list(range(len(self._subscribed)))}))

    def receive(self, count: int, timeout_s: float = 20.0) -> list[tuple[str, int, object]]:
        """The next `count` messages as (topic, log time, decoded)."""
        got: list[tuple[str, int, object]] = []
        deadline = time.monotonic() + timeout_s
        while len(got) < count:
            got += self._data(self.socket.recv(timeout=max(0.01, deadline - time.monotonic())))
        return got

    def collect(self, idle_s: float = 5.0,
                until: threading.Event | None = None) -> list[tuple[str, int, object]]:
        """Every message until none has come for `idle_s` (once `until` is set, when
        given) or the server closed."""
        got: list[tuple[str, int, object]] = []
        with contextlib.suppress(ConnectionClosed):
            while True:
                try:
                    got += self._data(self.socket.recv(timeout=idle_s))
                except TimeoutError:
                    if until is None or until.is_set():
                        break
        return got

    def _data(self, message) -> list[tuple[str, int, object]]:
        """A message data frame decoded, by its channel's schema (protobuf) or as JSON;
        a time frame is kept in `times` (nanoseconds); anything else: nothing."""
        if not isinstance(message, bytes):
            return []
        if message[0] == 2:  # opcode 2: the server's time (capability `time`)
            self.times.append(struct.unpack_from("<Q", message, 1)[0])
            return []
        if message[0] != 1:  # opcode 1: message data
            return []
        subscription, log_time = struct.unpack_from("<IQ", message, 1)
        topic = self._subscribed[subscription]
        channel = self.channels[topic]
        if channel["encoding"] == "json":
            return [(topic, log_time, json.loads(message[13:]))]
        schema = Schema(id=channel["id"], name=channel["schemaName"], encoding="protobuf",
                        data=base64.b64decode(channel["schema"]))
        return [(topic, log_time, self._decoders.decoder_for("protobuf", schema)(message[13:]))]


def serve_live(scenario: str, out, *extra: str, speed: float = 20.0, runs: int = 1,
               **popen):
    """`qbo serve SCENARIO --runs N --live` on free ports (without pictures: the live
    tests read the view and run.mcap), its stdout read up to the two addresses:
    (process, (host, port) of the action server, live view's port)."""
    from server.serve import LISTENING, LIVE

    server = subprocess.Popen(
        [sys.executable, "-m", "server.cli", "serve", scenario, "--port", "0",
         "--runs", str(runs), "--live", "--live-port", "0", "--live-speed",
         f"{speed:g}", "--out", str(out), "--no-pictures", *extra], stdout=subprocess.PIPE,
        text=True, **popen)
    lines = {}
    while len(lines) < 2:
        line = server.stdout.readline()
        if not line:
            raise AssertionError(f"qbo serve exited first ({server.wait()})")
        for key in (LISTENING, LIVE):
            if line.startswith(key):
                lines[key] = line[len(key):].split()[0].removeprefix("ws://")
    host, port = lines[LISTENING].rsplit(":", 1)
    return server, (host, int(port)), int(lines[LIVE].rsplit(":", 1)[1])
