"""Golden transcripts: a fixed seed's run is deterministic, and decide.pl replays it.

Regenerate with `make golden` (tests/regenerate_golden.py) after a deliberate change.
"""

import difflib

import pytest

from server.actions.executor import SensorBlock, Sighting
from server.wire.decision_client import run_swipl
from server.wire.replay import ReplayExecutor
from tests.regenerate_golden import RUNS, fresh_transcript, golden_path
from tests.scripted import server_thread


def _golden(scenario, seed):
    return golden_path(scenario, seed).read_text().splitlines()


@pytest.mark.parametrize("scenario, seed", RUNS)
def test_run_matches_its_golden_transcript(tmp_path, scenario, seed):
    expected = _golden(scenario, seed)
    actual = fresh_transcript(scenario, seed, tmp_path / scenario)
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


@pytest.mark.parametrize("scenario, seed", RUNS)
def test_decide_pl_replays_a_golden_transcript(scenario, seed, capfd):
    blocks, looks, operators = script_from(_golden(scenario, seed))
    executor = ReplayExecutor(blocks, looks)
    with server_thread([executor]) as server:
        run_swipl(*server.address)
    capfd.readouterr()
    assert [str(op) for op in executor.operators] == operators
