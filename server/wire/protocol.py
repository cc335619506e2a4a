"""The wire protocol of docs/reference/protocol.md as pure functions.

The server reads operator lines from the decision program (prolog/decide.pl) and
answers with sensor blocks and looking replies.  Parsing is a strict grammar, never
`eval`: anything that is not exactly an operator raises `BadLine` with a reason that
the server logs and writes to the transcript.  What the lines mean (Operator,
SensorBlock, Sighting) is the actions' vocabulary (server/actions/executor.py).
"""

from __future__ import annotations

import math
import re

from server.actions.executor import (
    BARE_OPERATORS,
    DIRECTED_OPERATORS,
    Operator,
    SensorBlock,
    Sighting,
    format_number,
)
from sim.errors import ProtocolError
from sim.geometry import normalize_degrees

MAX_LINE_BYTES = 4096  # docs/reference/protocol.md: "longer than 4096 bytes" is a bad line

# A number as SWI-Prolog writes one: 0.0, -18.9268259345, 5, 1.0e-5, 1.0e+16.
_NUMBER = re.compile(r"[+-]?[0-9]+(?:\.[0-9]+)?(?:[eE][+-]?[0-9]+)?")
_DIRECTED = re.compile(r"(?P<name>[A-Za-z_][A-Za-z0-9_]*)\((?P<arg>[^()]*)\)")
_WORD = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_BLANKS = " \t"
_NOT_PRINTABLE = re.compile(rb"[^\t\x20-\x7e]")


class BadLine(ProtocolError):
    """An operator line that breaks the grammar; `reason` says how."""

    def __init__(self, line: bytes, reason: str):
        super().__init__(f"bad operator line {quote(line)}: {reason}")
        self.line = line
        self.reason = reason


_BARE_LINES = {name.encode(): Operator(name) for name in BARE_OPERATORS}


def escape(line: bytes) -> str:
    """Raw bytes as one line of printable ASCII (Python escapes), for transcripts."""
    return repr(bytes(line))[2:-1]


def quote(line: bytes) -> str:
    """A short quoted rendering of raw bytes, for messages."""
    text = escape(line)
    return f"'{text}'" if len(text) <= 120 else f"'{text[:120]}...' ({len(line)} bytes)"


def parse_operator(line: bytes) -> Operator:
    """Parse one received line (without its `\\n`) into an Operator, or raise BadLine."""
    bare = _BARE_LINES.get(line)
    if bare is not None:  # the common case, half of all lines, on the hot path
        return bare
    if len(line) > MAX_LINE_BYTES:
        raise BadLine(line, f"longer than {MAX_LINE_BYTES} bytes ({len(line)})")
    if line.endswith(b"\r"):
        line = line[:-1]
    odd = _NOT_PRINTABLE.search(line)
    if odd is not None:
        byte, column = odd[0][0], odd.start()
        if byte > 0x7E:
            raise BadLine(line, f"not ASCII: byte 0x{byte:02x} at column {column}")
        raise BadLine(line, f"control character 0x{byte:02x} at column {column}")
    text = line.decode("ascii").strip(_BLANKS)
    if not text:
        raise BadLine(line, "empty line")
    if text in BARE_OPERATORS:
        return Operator(text)
    if text in DIRECTED_OPERATORS:
        raise BadLine(line, f"{text} needs a direction, e.g. {text}(0.0)")
    match = _DIRECTED.fullmatch(text)
    if match is None:
        if _WORD.fullmatch(text):
            raise BadLine(line, f"unknown operator {text!r}")
        raise BadLine(line, "not an operator: expected none, looking_Qbo, "
                            "forward_Qbo(D) or search_Qbo(D)")
    name, arg = match["name"], match["arg"].strip(_BLANKS)
    if name in BARE_OPERATORS:
        raise BadLine(line, f"{name} takes no argument")
    if name not in DIRECTED_OPERATORS:
        raise BadLine(line, f"unknown operator {name!r}")
    return Operator(name, parse_direction(line, arg))


def parse_direction(line: bytes, arg: str) -> float:
    """The direction argument: a finite number as Prolog writes it."""
    if not _NUMBER.fullmatch(arg):
        lowered = arg.lower()
        if "nan" in lowered or "inf" in lowered:
            raise BadLine(line, f"direction {arg!r} is not a finite number")
        raise BadLine(line, f"direction {arg!r} is not a number")
    value = float(arg)  # a decimal string too large for a double gives inf
    if not math.isfinite(value):
        raise BadLine(line, f"direction {arg!r} is not a finite number (overflow)")
    return value


def format_sensor_block(block: SensorBlock) -> bytes:
    """The four lines of a sensor block, as one buffer for one send."""
    lines = (
        format_number(normalize_degrees(block.direction_deg)),
        format_number(block.x_m),
        format_number(block.y_m),
        "1" if block.obstacle else "0",
    )
    return ("\n".join(lines) + "\n").encode("ascii")


def format_look_reply(result: Sighting) -> bytes:
    """The two-line reply to looking_Qbo (`0.0` as the direction when not found)."""
    direction = normalize_degrees(result.direction_deg) if result.found else 0.0
    return f"{'true' if result.found else 'false'}\n{format_number(direction)}\n".encode(
        "ascii")
