"""Fuzzed operator lines: each one is answered as the protocol says, none breaks the
server (hypothesis, 10,000 lines); a failing assertion prints what the server did."""

import math
import socket

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from server.actions.executor import DIRECTED_OPERATORS, SensorBlock, Sighting
from server.wire.protocol import (
    BARE_OPERATORS,
    MAX_LINE_BYTES,
    BadLine,
    format_look_reply,
    format_sensor_block,
    parse_operator,
)
from server.wire.replay import ReplayExecutor
from tests.support.scripted import server_thread

BLOCK = SensorBlock(12.5, 0.25, -0.5, False)


LOOK = Sighting(True, 33.25)


def moves_since(executor: ReplayExecutor, answered: int) -> int:
    """forward_Qbo and search_Qbo answered after the first `answered` operators: the times
    the robot would have moved (counted from there, not from the start: 10,000 lines)."""
    return sum(1 for operator in executor.operators[answered:]
               if operator.name in DIRECTED_OPERATORS)


@pytest.fixture(scope="module")
def fuzz_server():
    executor = ReplayExecutor([BLOCK], [LOOK], cycle=True)
    served = server_thread([executor], join_timeout_s=10)
    conn = socket.create_connection(served.address, timeout=10)
    reader = conn.makefile("rb")
    assert [reader.readline() for _ in range(4)] == format_sensor_block(BLOCK).splitlines(True)
    yield conn, reader, executor, served.transcripts[0]
    reader.close()
    conn.close()
    served.join()  # raises when the server did not end once the client left
    assert executor.result.status == "client_disconnected"


LINES = st.one_of(
    st.binary(max_size=64),
    st.sampled_from([b"none", b"looking_Qbo", b"forward_Qbo(0.0)", b"search_Qbo(-18.5)",
                     b"forward_Qbo(nan)", b"forward_Qbo(inf)", b"forward_Qbo(1e400)",
                     b"search_Qbo(" + b"9" * 400 + b")", b"forward_Qbo((1)", b"search_Qbo(1",
                     b"", b"\r", b"none\r", b"x" * (MAX_LINE_BYTES + 10), "é".encode(),
                     b"forward_Qbo(1.0e-5)", b"jump(1)", b"halt"]),
    st.builds(lambda name, number: f"{name}({number!r})".encode(),
              st.sampled_from(["forward_Qbo", "search_Qbo", "none", "walk"]),
              st.one_of(st.floats(), st.integers(-10**30, 10**30))),
    st.text(max_size=30).map(lambda t: t.encode("utf-8")),
).map(lambda line: line.replace(b"\n", b""))


# 10,000 lines in 200 examples of 50: Hypothesis's own work is some 3 ms an example
# (60 s for one line an example, 2026-12-17), the server's a fraction of a millisecond
LINES_PER_EXAMPLE = 50


@pytest.mark.slow
@settings(max_examples=10_000 // LINES_PER_EXAMPLE, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow,
                                 HealthCheck.data_too_large])
@given(lines=st.lists(LINES, min_size=LINES_PER_EXAMPLE, max_size=LINES_PER_EXAMPLE))
def test_fuzzed_operator_lines(fuzz_server, lines):
    """10,000 generated lines: the server answers each as docs/reference/protocol.md says, a bad one
    never moves the robot and is logged with the line and the reason."""
    for line in lines:
        _answered_as_the_protocol_says(fuzz_server, line)


def _answered_as_the_protocol_says(fuzz_server, line: bytes) -> None:
    conn, reader, executor, transcript = fuzz_server
    answered, errors_before = len(executor.operators), len(transcript.entries)
    conn.sendall(line + b"\n")
    try:
        operator = parse_operator(line)
    except BadLine as bad:
        operator, reason = None, bad.reason
    if operator is not None and operator.name == "looking_Qbo":
        assert [reader.readline() for _ in range(2)] == \
            format_look_reply(LOOK).splitlines(True)
        return
    reply = [reader.readline() for _ in range(4)]
    assert reply == format_sensor_block(BLOCK).splitlines(True), (line, reply)
    if operator is None:
        assert moves_since(executor, answered) == 0, f"a bad line moved the robot: {line!r}"
        errors = [text for side, text in transcript.entries[errors_before:] if side == "error"]
        assert len(errors) == 1 and reason in errors[0], (line, errors)
        conn.sendall(b"none\n")  # a good line, so that bad ones never come 3 in a row
        assert len([reader.readline() for _ in range(4)]) == 4
    elif operator.name not in BARE_OPERATORS:
        assert moves_since(executor, answered) == 1
        assert math.isfinite(operator.direction_deg)
