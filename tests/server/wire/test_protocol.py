"""The protocol's pure functions: the operator grammar and the reply formats."""

import math
import subprocess

import pytest
from hypothesis import given
from hypothesis import strategies as st

from server.actions.executor import Operator, SensorBlock, Sighting, format_number
from server.wire.protocol import (
    MAX_LINE_BYTES,
    BadLine,
    format_look_reply,
    format_sensor_block,
    normalize_degrees,
    parse_operator,
)


@pytest.mark.parametrize("line, expected", [
    (b"none", Operator("none")),
    (b"looking_Qbo", Operator("looking_Qbo")),
    (b"forward_Qbo(0.0)", Operator("forward_Qbo", 0.0)),
    (b"search_Qbo(-18.9268259345)", Operator("search_Qbo", -18.9268259345)),
    (b"forward_Qbo(5)", Operator("forward_Qbo", 5.0)),
    (b"forward_Qbo(1.0e-5)", Operator("forward_Qbo", 1e-5)),
    (b"forward_Qbo(1.0e+16)", Operator("forward_Qbo", 1e16)),
    (b"forward_Qbo(+7)", Operator("forward_Qbo", 7.0)),
    (b"  search_Qbo(  -3.5 )  ", Operator("search_Qbo", -3.5)),
    (b"none\r", Operator("none")),
    (b"\tlooking_Qbo\t", Operator("looking_Qbo")),
])
def test_good_lines(line, expected):
    assert parse_operator(line) == expected


@pytest.mark.parametrize("line, reason", [
    (b"", "empty line"),
    (b"   ", "empty line"),
    (b"\r", "empty line"),
    (b"x" * (MAX_LINE_BYTES + 1), f"longer than {MAX_LINE_BYTES} bytes (4097)"),
    (b"forward_Qbo(0.0)\xc3\xa9", "not ASCII: byte 0xc3 at column 16"),
    (b"none\x00", "control character 0x00 at column 4"),
    (b"jump", "unknown operator 'jump'"),
    (b"jump(1.0)", "unknown operator 'jump'"),
    (b"forward_Qbo", "forward_Qbo needs a direction, e.g. forward_Qbo(0.0)"),
    (b"none(1)", "none takes no argument"),
    (b"forward_Qbo(nan)", "direction 'nan' is not a finite number"),
    (b"forward_Qbo(inf)", "direction 'inf' is not a finite number"),
    (b"forward_Qbo(1.0Inf)", "direction '1.0Inf' is not a finite number"),
    (b"forward_Qbo(1e400)", "direction '1e400' is not a finite number (overflow)"),
    (b"forward_Qbo(" + b"9" * 400 + b")", "is not a finite number (overflow)"),
    (b"forward_Qbo(north)", "direction 'north' is not a number"),
    (b"forward_Qbo(1.)", "direction '1.' is not a number"),
    (b"forward_Qbo()", "direction '' is not a number"),
    (b"forward_Qbo(1,2)", "direction '1,2' is not a number"),
    (b"forward_Qbo((1)", "not an operator"),
    (b"forward_Qbo(1", "not an operator"),
    (b"forward_Qbo (1)", "not an operator"),
    (b"__import__('os')", "unknown operator '__import__'"),
    (b"os.system(1)", "not an operator"),
])
def test_bad_lines_name_the_reason(line, reason):
    with pytest.raises(BadLine) as caught:
        parse_operator(line)
    assert reason in caught.value.reason, caught.value.reason


def test_sensor_block_format():
    block = SensorBlock(-0.56674860676, 0.421715378761, 0.365578144789, False)
    assert format_sensor_block(block) == b"-0.56674860676\n0.421715378761\n0.365578144789\n0\n"
    assert format_sensor_block(SensorBlock(190.0, 1e-5, -0.0, True)) == \
        b"-170.0\n1.0e-05\n-0.0\n1\n"


def test_look_reply_format():
    assert format_look_reply(Sighting(True, -18.9268259345)) == b"true\n-18.9268259345\n"
    assert format_look_reply(Sighting(False, 33.0)) == b"false\n0.0\n"


def test_non_finite_numbers_are_never_sent():
    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(ValueError, match="non-finite"):
            format_number(bad)


@given(st.floats(allow_nan=False, allow_infinity=False, min_value=-1e6, max_value=1e6))
def test_normalize_degrees_range(angle):
    wrapped = normalize_degrees(angle)
    assert -180.0 < wrapped <= 180.0
    assert math.isclose(math.remainder(wrapped - angle, 360.0), 0.0, abs_tol=1e-6)


@given(st.floats(allow_nan=False, allow_infinity=False))
def test_format_number_round_trips_in_python(value):
    assert float(format_number(value)) == value
    assert parse_operator(f"forward_Qbo({format_number(value)})".encode()).direction_deg \
        == value


def test_prolog_reads_our_numbers_back_exactly():
    values = [0.0, -0.0, 0.1 + 0.2, -18.9268259345, 1e-5, 1e16, 1.5e-300, 123456789.125,
              -179.99999999999997, 5e-324]
    text = " ".join(format_number(v) for v in values)
    goal = (f"forall(member(T, [{', '.join(repr(t) for t in text.split())}]), "
            "(atom_codes(T, C), number_codes(N, C), write(N), nl))")
    out = subprocess.run(["swipl", "-g", goal, "-t", "halt"], capture_output=True, text=True,
                         check=True).stdout.split()
    assert [float(x) for x in out] == values
