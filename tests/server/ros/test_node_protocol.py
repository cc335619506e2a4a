"""The ROS-free pieces of server/ros, without a master: the node's command line, the
lockstep messages and their codec, and reading a robot's odometry and sonars."""

import argparse
import json
import math

import pytest

from server.ros.client.readings import latency_summary, rebased, sonar_range
from server.ros.node_protocol import (
    LockstepMessageError,
    LockstepReply,
    LockstepRequest,
    NodeOptions,
    decode_reply,
    decode_request,
    encode,
)
from sim.errors import ProtocolError, UsageError
from sim.robot import SONAR_MAX_M
from sim.truth import Collision, Contact


@pytest.mark.parametrize("took_sonar", [False, True])
def test_a_request_goes_through_the_codec_unchanged(took_sonar):
    request = LockstepRequest(7, "tick", (0.1 + 0.2, -1 / 3), (12.5, -0.1), True, took_sonar)
    assert decode_request(encode(request)) == request


def test_a_reply_keeps_every_bit_of_its_floats():
    reply = LockstepReply(3, 1.0 / 3, (math.pi, -math.e, 1e-17), (66.0, -37.8),
                          (0.30000000000000004, 2.0, 179.99999999999997), 0.1 + 0.7,
                          [Collision(0.05, "box_1")], [Contact(0.05, "shell", "box_1")],
                          (2.1, 0.9), None, sonar_ahead=(0.1 + 0.2, 2.1))
    back = decode_reply(encode(reply))
    assert back == reply
    assert isinstance(back.collisions[0], Collision) and back.contacts[0].part == "shell"


@pytest.mark.parametrize("text, said", [
    ("not json", "not JSON"),
    ('{"do": "tick"}', "it needs seq, do, velocity"),
    ('{"seq": 1, "do": "fly", "velocity": [0, 0]}', "no such lockstep request: 'fly'"),
    ('{"seq": 1, "do": "tick", "velocity": [0]}', "not a lockstep request"),
])
def test_a_bad_request_is_named(text, said):
    with pytest.raises(LockstepMessageError, match=said) as raised:
        decode_request(text)
    assert isinstance(raised.value, ProtocolError)


def test_a_refused_request_keeps_its_number_for_the_reply():
    with pytest.raises(LockstepMessageError) as raised:
        decode_request('{"seq": 9, "do": "fly", "velocity": [0, 0]}')
    assert raised.value.seq == 9
    refusal = decode_reply(encode(LockstepReply(9, error=str(raised.value))))
    assert refusal.seq == 9 and "fly" in refusal.error


def test_a_reply_missing_a_field_is_named():
    with pytest.raises(LockstepMessageError, match="not a lockstep reply"):
        decode_reply(json.dumps({"seq": 1, "time_s": 0.0}))


def _parsed(argv: list[str]) -> NodeOptions:
    parser = argparse.ArgumentParser()
    NodeOptions.add_arguments(parser)
    return NodeOptions.from_args(parser.parse_args(argv))


@pytest.mark.parametrize("options", [
    NodeOptions(),
    NodeOptions(scenario="experiment2", seed=4, start_time_s=12.5, real_time_factor=None,
                paused=True, parent=1234),
    NodeOptions(lockstep=True, interface_file=None, real_time_factor=2.0),
])
def test_the_node_s_options_go_to_argv_and_back(options):
    assert _parsed(options.argv()) == options


def test_a_negative_real_time_factor_is_a_usage_error():
    with pytest.raises(UsageError, match="--real-time-factor must be 0 or more"):
        _parsed(["--real-time-factor", "-1"])


def test_odometry_is_rebased_on_where_the_mission_began():
    origin = (1.0, 2.0, math.pi / 2)  # facing +y at (1, 2)
    odo = rebased((1.0, 3.0, math.pi / 2 + math.radians(10)), origin)  # 1 m straight on
    assert (round(odo.x_m, 9), round(odo.y_m, 9), round(odo.heading_deg, 9)) == (1.0, 0.0, 10.0)


def test_a_silent_sonar_reads_no_echo():
    assert sonar_range(None, 5.0, 0.5) == SONAR_MAX_M  # never spoke
    assert sonar_range((0.8, 4.6), 5.0, 0.5) == 0.8  # spoke 0.4 s ago
    assert sonar_range((0.8, 4.4), 5.0, 0.5) == SONAR_MAX_M  # silent for 0.6 s: no echo


def test_latencies_are_summarised():
    assert latency_summary([]) == {"n": 0, "p50": None, "p95": None, "max": None}
    said = latency_summary([0.03, 0.01, 0.02, 0.05])
    assert said == {"n": 4, "p50": 0.03, "p95": 0.05, "max": 0.05}


def test_a_lockstep_line_connection_reads_lines_waits_and_sees_the_end():
    """node_protocol.Lines, both ends on loopback: the node's loop reads what select said
    is there at timeout 0 (nothing there is nothing read, not an error that would drop its
    controller), the controller waits for its reply with a timeout, and a closed end is
    EOFError."""
    import socket

    from server.ros.node_protocol import Lines

    with socket.create_server(("127.0.0.1", 0)) as listening:
        controller = Lines(socket.create_connection(listening.getsockname()))
        node = Lines(listening.accept()[0])
    try:
        node.read_some(0.0)
        assert node.buffered() is None
        assert controller.receive(0.05) is None  # no reply yet: None after the timeout
        controller.send('{"seq": 1}')
        assert node.receive(5.0) == '{"seq": 1}'
        node.send("a")
        node.send("b")
        assert (controller.receive(5.0), controller.receive(5.0)) == ("a", "b")
        controller.close()
        with pytest.raises(EOFError):
            node.receive(5.0)
    finally:
        node.close()
