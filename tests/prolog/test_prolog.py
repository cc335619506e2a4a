"""decide.pl: its plunit tests, and its behaviour at the edges as an executable."""

import re
import socket
import subprocess
import threading
import time

import pytest

from server.actions.executor import SensorBlock, Sighting
from server.wire.decision_client import (
    BELIEFS_PL,
    DECIDE_PL,
    EXIT_KINDS,
    QBO_WIRE_PL,
    DecisionProgramError,
    run_pyswip,
    run_swipl,
    top_goal,
)
from server.wire.replay import ReplayExecutor
from tests.support.scripted import free_port, raw_server, server_thread

NOT_A_NUMBER = 'sensor block line 1 (Current_Direction) is not a finite number: "north"'


@pytest.mark.parametrize("program, at_least", [(DECIDE_PL, 28), (BELIEFS_PL, 80)])
def test_plunit_suite(program, at_least):
    """The program's plunit file, with those of the modules it loads (qbo_wire.plt;
    for beliefs.pl also belief_state, perception, rays, drift and ways)."""
    done = subprocess.run(["swipl", "-g", "load_test_files([]), run_tests", "-t", "halt",
                           str(program)], capture_output=True, text=True, timeout=60)
    report = done.stdout + done.stderr
    assert done.returncode == 0, report
    passed = re.search(r"All (\d+) tests passed", report)
    assert passed and int(passed[1]) >= at_least, report


def test_the_exit_kinds_python_reads_are_qbo_wire_s():
    """run_swipl reads a failed program's kind from its exit status: the table it reads
    it by is qbo_wire.pl's exit_status/2, the one qbo_main/1 halts by."""
    done = subprocess.run(["swipl", "-q", "-g",
                           "forall(qbo_wire:exit_status(K, S), format('~w ~w~n', [S, K]))",
                           "-t", "halt", str(QBO_WIRE_PL)],
                          capture_output=True, text=True, timeout=60)
    prolog = {int(status): kind for status, kind in
              (line.split() for line in done.stdout.splitlines())}
    assert prolog == EXIT_KINDS, (prolog, done.stderr)


def _swipl(address, timeout=30):
    return subprocess.run(["swipl", "-g", top_goal(*address), "-t", "halt", str(DECIDE_PL)],
                          capture_output=True, text=True, timeout=timeout)


def _send_not_a_number(conn):
    conn.sendall(b"north\n0.0\n0.0\n0\n")
    conn.recv(100)


def test_server_closing_ends_the_goal_with_exit_0():
    executor = ReplayExecutor([SensorBlock(0.0, 0.0, 0.0, False)], [])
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


@pytest.mark.slow
def test_connection_refused_retries_then_fails():
    started = time.monotonic()
    done = _swipl(free_port())
    waited = time.monotonic() - started
    assert done.returncode != 0
    assert "cannot connect to the action server" in done.stderr, done.stderr
    assert "Connection refused" in done.stderr, done.stderr
    # it retries for about 5 s; the upper bound is what must never happen (retrying on
    # and on), far above what a loaded machine adds to swipl's start
    assert 3.5 < waited < 60, f"retried for {waited:.1f} s, expected about 5 s"


def _hold_the_server(address, seconds):
    """A first client that stays connected for `seconds`, then leaves."""
    client = socket.create_connection(address, timeout=30)
    reader = client.makefile("rb")
    [reader.readline() for _ in range(4)]
    time.sleep(seconds)
    reader.close()
    client.close()


def test_busy_server_is_retried_until_free():
    """While another client holds the server, decide.pl is answered `busy`; it retries as
    for a refused connection and plays its episode once the first client has left."""
    first = ReplayExecutor([SensorBlock(0.0, 0.0, 0.0, False)])
    second = ReplayExecutor([SensorBlock(0.0, 0.0, 0.0, False)])
    with server_thread([first, second]) as server:
        holder = threading.Thread(target=_hold_the_server, args=(server.address, 1.5))
        holder.start()
        time.sleep(0.3)  # the holder is connected: decide.pl meets `busy`
        done = _swipl(server.address)
        holder.join()
    assert done.returncode == 0, done.stderr
    assert [str(op) for op in second.operators] == ["none"], done.stdout
    assert [r.status for r in server.results] == ["client_disconnected", "reached"]


@pytest.mark.slow
def test_busy_for_every_try_is_a_clear_error():
    with server_thread([ReplayExecutor([SensorBlock(0.0, 0.0, 0.0, False)])]) as server:
        holder = threading.Thread(target=_hold_the_server, args=(server.address, 8.0))
        holder.start()
        time.sleep(0.3)
        done = _swipl(server.address)
        holder.join()
    assert done.returncode != 0
    assert "the action server is busy with another client (10 tries, 0.5 s apart)" \
        in done.stderr, done.stderr


def test_pyswip_runs_twice_in_one_process(capfd):
    for _ in range(2):  # first/0 and initial_state/3 are reset by top/2
        executor = ReplayExecutor([SensorBlock(0.0, 0.0, 0.0, False),
                                     SensorBlock(5.0, 0.1, 0.0, True),
                                     SensorBlock(6.0, 0.2, 0.0, True)],
                                    [Sighting(True, 7.5)])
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
