"""decide.pl: its plunit tests, and its behaviour at the edges as an executable."""

import re
import subprocess
import time

import pytest

from server.decision_client import (
    DECIDE_PL,
    DecisionProgramError,
    run_pyswip,
    run_swipl,
    top_goal,
)
from server.protocol import LookResult, SensorBlock
from tests.scripted import ScriptedExecutor, free_port, raw_server, server_thread

NOT_A_NUMBER = 'sensor block line 1 (Current_Direction) is not a finite number: "north"'


def test_plunit_suite():
    done = subprocess.run(["swipl", "-g", "load_test_files([]), run_tests", "-t", "halt",
                           str(DECIDE_PL)], capture_output=True, text=True, timeout=60)
    report = done.stdout + done.stderr
    assert done.returncode == 0, report
    passed = re.search(r"All (\d+) tests passed", report)
    assert passed and int(passed[1]) >= 20, report


def _swipl(address, timeout=30):
    return subprocess.run(["swipl", "-g", top_goal(*address), "-t", "halt", str(DECIDE_PL)],
                          capture_output=True, text=True, timeout=timeout)


def _send_not_a_number(conn):
    conn.sendall(b"north\n0.0\n0.0\n0\n")
    conn.recv(100)


def test_server_closing_ends_the_goal_with_exit_0():
    executor = ScriptedExecutor([SensorBlock(0.0, 0.0, 0.0, False)], [])
    with server_thread([executor]) as server:
        done = _swipl(server.address)
    assert done.returncode == 0, done.stderr
    assert done.stderr == ""
    assert done.stdout.splitlines()[-1] == "none", done.stdout


def test_sensor_line_not_a_number_is_a_one_line_error():
    with raw_server(_send_not_a_number) as address:
        done = _swipl(address)
    assert done.returncode != 0
    assert NOT_A_NUMBER in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr


def test_connection_refused_retries_then_fails():
    started = time.monotonic()
    done = _swipl(free_port())
    waited = time.monotonic() - started
    assert done.returncode != 0
    assert "cannot connect to the action server" in done.stderr, done.stderr
    assert "Connection refused" in done.stderr, done.stderr
    assert 3.5 < waited < 15, f"retried for {waited:.1f} s, expected about 5 s"


def test_pyswip_runs_twice_in_one_process(capfd):
    for _ in range(2):  # first/0 and initial_state/3 are reset by top/2
        executor = ScriptedExecutor([SensorBlock(0.0, 0.0, 0.0, False),
                                     SensorBlock(5.0, 0.1, 0.0, True),
                                     SensorBlock(6.0, 0.2, 0.0, True)],
                                    [LookResult(True, 7.5)])
        with server_thread([executor]) as server:
            run_pyswip(*server.address)
        assert [str(op) for op in executor.operators] == \
            ["none", "looking_Qbo", "search_Qbo(7.5)", "looking_Qbo", "search_Qbo(0.0)"]
    assert capfd.readouterr().out.count("Current_Direction 0.0") == 2


def test_pyswip_turns_a_prolog_error_into_an_exception():
    with raw_server(_send_not_a_number) as address, \
            pytest.raises(DecisionProgramError) as caught:
        run_pyswip(*address)
    assert str(caught.value) == NOT_A_NUMBER


def test_swipl_wrapper_raises_with_the_program_message():
    with raw_server(_send_not_a_number) as address, \
            pytest.raises(DecisionProgramError) as caught:
        run_swipl(*address)
    assert NOT_A_NUMBER in str(caught.value)


def _look_answer_maybe(conn):
    reader = conn.makefile("rb")
    conn.sendall(b"0.0\n0.0\n0.0\n0\n")
    reader.readline()  # none
    conn.sendall(b"0.0\n0.0\n0.0\n0\n")
    reader.readline()  # looking_Qbo
    conn.sendall(b"maybe\n0.0\n")
    reader.readline()
    reader.close()


def _block_cut_short(conn):
    conn.sendall(b"0.0\n0.0\n")


@pytest.mark.parametrize("script, message", [
    (_look_answer_maybe, 'looking_Qbo answer is neither true nor false: "maybe"'),
    (_block_cut_short, "sensor block cut short: the server closed the connection before "
                       "line 3 (Current_Ycoodination)"),
])
@pytest.mark.parametrize("client", ["swipl", "pyswip"])
def test_bad_server_input_is_a_one_line_error_naming_what_arrived(client, script, message):
    with raw_server(script) as address, pytest.raises(DecisionProgramError) as caught:
        (run_swipl if client == "swipl" else run_pyswip)(*address)
    assert message in str(caught.value)
    assert len(str(caught.value).strip().splitlines()) == 1, str(caught.value)
