"""Golden transcripts: a fixed seed's run is deterministic, and decide.pl replays it.

Regenerate with `make golden` (tests/regenerate_golden.py) after a deliberate change.
"""

import difflib

import pytest

from server.actions.executor import SensorBlock, Sighting
from server.wire.decision_client import run_pyswip, run_swipl
from server.wire.replay import ReplayExecutor
from tests.regenerate_golden import PROGRAMS, RUNS, fresh_transcript, golden_path
from tests.scripted import server_thread


def _golden(scenario, seed, program="decide"):
    return golden_path(scenario, seed, program).read_text().splitlines()


@pytest.mark.parametrize("scenario, seed, program", RUNS)
def test_run_matches_its_golden_transcript(tmp_path, scenario, seed, program):
    expected = _golden(scenario, seed, program)
    actual = fresh_transcript(scenario, seed, tmp_path / scenario, program)
    diff = "\n".join(difflib.unified_diff(expected, actual, "golden", "this run", lineterm=""))
    assert actual == expected, f"the run differs from its golden transcript:\n{diff}"


def script_from(entries):
    """The sensor blocks and look replies a golden transcript's server sent."""
    blocks, looks, operators = [], [], []
    server_lines, after_looking = [], False
    for entry in entries:
        _, side, text = entry.split("\t", 2)
        if side == "server":
            server_lines.append(text)
            if after_looking and len(server_lines) == 2:
                looks.append(Sighting(server_lines[0] == "true", float(server_lines[1])))
                server_lines = []
            elif not after_looking and len(server_lines) == 4:
                d, x, y, obstacle = server_lines
                blocks.append(SensorBlock(float(d), float(x), float(y), obstacle == "1"))
                server_lines = []
        elif side == "client":
            operators.append(text)
            after_looking = text == "looking_Qbo"
    return blocks, looks, operators


@pytest.mark.parametrize("scenario, seed, program", RUNS)
@pytest.mark.parametrize("client", ["swipl", "pyswip"])
def test_the_program_replays_its_golden_transcript(scenario, seed, program, client, capfd):
    """The program, given the server lines of its golden run, sends its operators again,
    as the swipl executable and through pyswip."""
    blocks, looks, operators = script_from(_golden(scenario, seed, program))
    executor = ReplayExecutor(blocks, looks)
    run_client = run_swipl if client == "swipl" else run_pyswip
    with server_thread([executor]) as server:
        run_client(*server.address, program=PROGRAMS[program])
    log = capfd.readouterr().out
    assert [str(op) for op in executor.operators] == operators, log
