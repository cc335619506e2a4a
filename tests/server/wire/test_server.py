"""The server side of the protocol, driven by a scripted client over real sockets."""

import socket
import time

from server.actions.executor import EndStatus, Operator, SensorBlock, Sighting
from server.wire.replay import ReplayExecutor
from server.wire.transcript import read_transcript
from tests.support.scripted import server_thread, transcript_text

BLOCKS = [SensorBlock(0.0, 0.0, 0.0, False), SensorBlock(10.0, 0.25, 0.5, True),
          SensorBlock(-20.5, 1.0, -1.0, False), SensorBlock(30.0, 1.5, 0.0, False)]


class Client:
    """A line-by-line client with a timeout, so that a broken server fails the test."""

    def __init__(self, address):
        self.sock = socket.create_connection(address, timeout=10)
        self.file = self.sock.makefile("rb")

    def send(self, line: bytes) -> None:
        self.sock.sendall(line)

    def lines(self, n: int) -> list[bytes]:
        return [self.file.readline() for _ in range(n)]

    def at_eof(self) -> bool:
        return self.file.readline() == b""

    def close(self) -> None:
        self.file.close()
        self.sock.close()


def test_conversation_and_transcript(tmp_path):
    executor = ReplayExecutor(BLOCKS, [Sighting(True, 12.5)])
    with server_thread([executor], tmp_path) as server:
        client = Client(server.address)
        assert client.lines(4) == [b"0.0\n", b"0.0\n", b"0.0\n", b"0\n"]
        client.send(b"none\n")
        assert client.lines(4) == [b"10.0\n", b"0.25\n", b"0.5\n", b"1\n"]
        client.send(b"looking_Qbo\r\n")
        assert client.lines(2) == [b"true\n", b"12.5\n"]
        client.send(b"search_Qbo(12.5)\n")
        assert client.lines(4) == [b"-20.5\n", b"1.0\n", b"-1.0\n", b"0\n"]
        client.send(b"looking_Qbo\n")
        assert client.lines(2) == [b"false\n", b"0.0\n"]
        client.send(b"forward_Qbo(0.0)\n")
        assert client.lines(4) == [b"30.0\n", b"1.5\n", b"0.0\n", b"0\n"]
        client.send(b"none\n")
        assert client.at_eof(), "the server should close where the next block would be"
        client.close()
    assert server.results[0].status == EndStatus.REACHED
    assert executor.operators == [Operator("none"), Operator("looking_Qbo"),
                                  Operator("search_Qbo", 12.5), Operator("looking_Qbo"),
                                  Operator("forward_Qbo", 0.0), Operator("none")]
    entries = [(side, text) for _, side, text in read_transcript(tmp_path / "transcript1.txt")]
    assert entries[:6] == [("server", "0.0"), ("server", "0.0"), ("server", "0.0"),
                           ("server", "0"), ("client", "none"), ("server", "10.0")]
    assert ("client", "looking_Qbo\\r") in entries
    assert entries[-2:] == [("client", "none"), ("end", "reached")]


def test_bad_lines_are_answered_as_none_and_three_end_the_episode(tmp_path):
    executor = ReplayExecutor(BLOCKS * 3, [])
    with server_thread([executor], tmp_path) as server:
        client = Client(server.address)
        client.lines(4)
        client.send(b"jump\n")
        assert client.lines(4) == [b"10.0\n", b"0.25\n", b"0.5\n", b"1\n"]
        client.send(b"none\n")  # a good line resets the count
        client.lines(4)
        for bad in (b"forward_Qbo(nan)\n", b"\xff\xfe\n", b"x" * 5000 + b"\n"):
            client.send(bad)
        assert len(client.lines(8)) == 8  # the first two bad lines get sensor blocks
        assert client.at_eof()
        client.close()
    transcript = transcript_text(server.transcripts[0])
    assert server.results[0].status == EndStatus.PROTOCOL_ERROR, transcript
    assert server.results[0].bad_lines == 4
    assert executor.operators == [Operator("none")] * 4, "a bad line must not move the robot"
    errors = [text for side, text in server.transcripts[0].entries if side == "error"]
    assert errors == [
        "bad line 'jump': unknown operator 'jump'",
        "bad line 'forward_Qbo(nan)': direction 'nan' is not a finite number",
        "bad line '\\xff\\xfe': not ASCII: byte 0xff at column 0",
        f"bad line '{'x' * 64}': longer than 4096 bytes (5000)",
    ], transcript


def test_client_that_disconnects_mid_episode(tmp_path):
    executor = ReplayExecutor(BLOCKS, [])
    with server_thread([executor], tmp_path) as server:
        client = Client(server.address)
        client.lines(4)
        client.send(b"none\n")
        client.lines(4)
        client.send(b"forward_Q")  # half a line, then gone
        client.close()
    assert server.results[0].status == EndStatus.CLIENT_DISCONNECTED
    entries = server.transcripts[0].entries
    assert entries[-2] == ("error", "the client closed the connection, "
                                    "leaving a partial line 'forward_Q'")
    assert (executor.result.status, executor.result.decisions) == (EndStatus.CLIENT_DISCONNECTED, 1)


def test_idle_client_times_out(tmp_path):
    executor = ReplayExecutor(BLOCKS, [])
    with server_thread([executor], tmp_path, idle_timeout_s=0.3) as server:
        client = Client(server.address)
        client.lines(4)
        assert client.at_eof(), "an idle client should be disconnected"
        client.close()
    assert server.results[0].status == EndStatus.CLIENT_DISCONNECTED
    assert server.transcripts[0].entries[-2] == ("error", "the client sent nothing for 0.3 s")


def test_second_client_is_busy_and_first_is_undisturbed(tmp_path):
    executor = ReplayExecutor(BLOCKS, [Sighting(False)])
    with server_thread([executor], tmp_path) as server:
        first = Client(server.address)
        first.lines(4)
        second = Client(server.address)
        assert second.lines(1) == [b"busy\n"]
        assert second.at_eof()
        second.close()
        first.send(b"none\n")
        assert first.lines(4) == [b"10.0\n", b"0.25\n", b"0.5\n", b"1\n"]
        first.close()
    assert server.results[0].status == EndStatus.CLIENT_DISCONNECTED


def test_next_client_is_served_after_one_leaves(tmp_path):
    executors = [ReplayExecutor(BLOCKS, []), ReplayExecutor(BLOCKS, [])]
    with server_thread(executors, tmp_path) as server:
        Client(server.address).close()
        # the first episode may still be closing: retry; how soon it is answered is
        # measured in `qbo bench --part listener`, here only that it is, at all
        deadline = time.monotonic() + 30.0
        while True:
            client = Client(server.address)
            first = client.lines(1)
            if first != [b"busy\n"] or time.monotonic() > deadline:
                break
            client.close()
        assert first == [b"0.0\n"]
        client.close()
    assert [r.status for r in server.results] == [EndStatus.CLIENT_DISCONNECTED] * 2
