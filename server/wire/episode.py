"""One episode: the conversation of docs/reference/protocol.md over one connected socket.

    server: sensor block            (on connect)
    client: operator                (a decision)
    server: look reply | sensor block
    ...
    server closes where the next sensor block would be (reached, budget)

The episode owns the socket, the transcript and the end status; the executor owns
the robot, and the decision budget is a wrapper round the executor
(server/actions/budget.py).  `Episode.run` always returns (or re-raises
KeyboardInterrupt after recording `interrupted`), and `executor.finish` is called
exactly once.
"""

from __future__ import annotations

import contextlib
import logging
import socket
import time

from server.actions.executor import EndStatus, EpisodeResult, Executor, Operator, OperatorName, act
from server.wire.protocol import (
    MAX_LINE_BYTES,
    BadLine,
    escape,
    format_look_reply,
    format_sensor_block,
    parse_operator,
    quote,
)
from server.wire.transcript import Transcript
from sim.errors import ProtocolError, RecordError
from sim.host.stopping import deferred

log = logging.getLogger("qbo.server")

BAD_LINES_IN_A_ROW = 3  # docs/reference/protocol.md: after 3 bad lines in a row, protocol_error


class ClientGone(ProtocolError):
    """The client closed the connection, went idle too long, or reset it."""


class LineReader:
    """Reads `\\n`-terminated lines from a socket, at most MAX_LINE_BYTES each."""

    def __init__(self, conn: socket.socket):
        self._conn = conn
        self._buffer = bytearray()

    def read_line(self) -> bytes:
        """The next line without its `\\n`; BadLine when it is overlong; ClientGone at EOF."""
        overlong = 0
        while True:
            newline = self._buffer.find(b"\n")
            if newline >= 0:
                line = bytes(self._buffer[:newline])
                del self._buffer[: newline + 1]
                total = overlong + len(line)
                if total > MAX_LINE_BYTES:  # keep a prefix only: the record stays small
                    raise BadLine(line[:64], f"longer than {MAX_LINE_BYTES} bytes ({total})")
                return line
            if len(self._buffer) > MAX_LINE_BYTES:
                overlong += len(self._buffer)  # drop what we hold, keep counting
                self._buffer.clear()
            chunk = self._recv()
            if not chunk:
                partial = bytes(self._buffer)
                left = f", leaving a partial line {quote(partial)}" if partial else ""
                raise ClientGone(f"the client closed the connection{left}")
            self._buffer += chunk

    def _recv(self) -> bytes:
        try:
            return self._conn.recv(8192)
        except TimeoutError as exc:
            raise ClientGone(f"the client sent nothing for {self._conn.gettimeout()} s") from exc
        except OSError as exc:
            raise ClientGone(f"the connection failed: {exc}") from exc


class Episode:
    """Runs the protocol between one client and an executor."""

    def __init__(self, executor: Executor, transcript: Transcript, *,
                 idle_timeout_s: float | None = None):
        self.executor = executor
        self.transcript = transcript
        self.idle_timeout_s = idle_timeout_s
        self.decisions = 0  # operators answered with a sensor block, bad lines included
        self.bad_lines = 0
        self.client_wait_s = 0.0

    def run(self, conn: socket.socket) -> EpisodeResult:
        conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
        conn.settimeout(self.idle_timeout_s)
        status, reason = EndStatus.INTERRUPTED, ""
        try:
            status = self._converse(conn, LineReader(conn))
        except ClientGone as gone:
            self.transcript.record("error", str(gone))
            log.info("episode: %s", gone)
            status, reason = EndStatus.CLIENT_DISCONNECTED, str(gone)
        except Exception as exc:
            self.transcript.record("error", f"server error: {exc!r}")
            status, reason = EndStatus.SERVER_ERROR, str(exc) or repr(exc)
            raise
        finally:
            with deferred():  # a stop now is raised once the record is whole
                try:
                    self.transcript.record("end", status)
                    self.transcript.close()
                except RecordError as full:  # the transcript is cut at its last line
                    status, reason = EndStatus.SERVER_ERROR, reason or str(full)
                _close(conn)
                result = EpisodeResult(status, self.decisions, self.bad_lines,
                                       self.client_wait_s, reason)
                self.executor.finish(result)
        return result

    def _converse(self, conn: socket.socket, reader: LineReader) -> EndStatus:
        self._send(conn, format_sensor_block(self.executor.sense()))
        bad_in_a_row = 0
        while True:
            operator = self._receive(reader)
            if operator is None:
                bad_in_a_row += 1
                if bad_in_a_row >= BAD_LINES_IN_A_ROW:
                    return EndStatus.PROTOCOL_ERROR
                operator = Operator(OperatorName.NONE)  # the protocol: answered as `none`
            else:
                bad_in_a_row = 0
            if operator.name == OperatorName.LOOKING:
                self._send(conn, format_look_reply(self.executor.looking_qbo()))
                continue
            block = act(self.executor, operator)
            self.decisions += 1
            ended = self.executor.end_status()
            if ended is not None:
                return ended
            self._send(conn, format_sensor_block(block))

    def _receive(self, reader: LineReader) -> Operator | None:
        """The next operator, or None for a bad line (recorded and logged)."""
        started = time.perf_counter()
        try:
            line = reader.read_line()
        except BadLine as overlong:
            self.transcript.record("client", escape(overlong.line) + "...")
            return self._reject(overlong)
        finally:
            self.client_wait_s += time.perf_counter() - started
        self.transcript.record("client", escape(line))
        try:
            return parse_operator(line)
        except BadLine as bad:
            return self._reject(bad)

    def _reject(self, bad: BadLine) -> None:
        self.bad_lines += 1
        self.transcript.record("error", f"bad line {quote(bad.line)}: {bad.reason}")
        log.error("bad operator line %s: %s", quote(bad.line), bad.reason)

    def _send(self, conn: socket.socket, payload: bytes) -> None:
        try:
            conn.sendall(payload)  # one write per reply: see docs/reference/protocol.md, Transport
        except OSError as exc:
            raise ClientGone(f"the connection failed while sending: {exc}") from exc
        self.transcript.record_sent(payload)


def _close(conn: socket.socket) -> None:
    with contextlib.suppress(OSError):  # already reset by the peer
        conn.shutdown(socket.SHUT_RDWR)
    conn.close()
