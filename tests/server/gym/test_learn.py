"""`qbo learn` fits the same table from the same command, and the committed model is a
policy `qbo eval --policy` runs and records as a program's run, MCAP included."""

from __future__ import annotations

import json

import numpy as np
import pytest

from server.cli import main
from server.gym.learned import LearnedPolicy
from tests.support.mcap_files import read_mcap
from tests.support.paths import REPO

COMMITTED = REPO / "data/models/learned.npz"


@pytest.mark.slow
def test_the_same_learn_command_fits_the_same_table(tmp_path):
    tables = []
    for folder in ("a", "b"):
        out = tmp_path / folder / "learned.npz"
        # an episode on each worker (the third, a graded world of 90 steps, took 11 s)
        assert main(["learn", "--episodes", "2", "--jobs", "2", "--out", str(out)]) == 0
        record = json.loads((tmp_path / folder / "learned-training.json").read_text())
        assert record["episodes"] == 2 and record["seeds"] == [100_000, 100_001], record
        with np.load(tmp_path / folder / "learned-transitions.npz") as data:
            assert len(data["transitions"]) == record["transitions"] > 0
        tables.append(LearnedPolicy.load(out).q)
    assert np.array_equal(*tables)


def test_the_committed_model_is_small_and_says_how_it_was_made():
    record = json.loads((REPO / "data/models/learned-training.json").read_text())
    assert COMMITTED.stat().st_size == record["model_bytes"] <= 1_000_000, record
    assert record["seeds"][0] >= 100_000 and record["wall_s"] <= 30 * 60, record
    LearnedPolicy.load(COMMITTED)  # the table's shape is the policy's


@pytest.mark.slow
def test_the_committed_model_evaluates_with_its_wire_lines_in_the_mcap(tmp_path):
    out = tmp_path / "eval"
    assert main(["eval", "--suite", "static", "--n", "1", "--seed", "1", "--policy",
                 str(COMMITTED), "--mcap", "--out", str(out)]) == 0
    run = out / "runs" / "static-1-learned-noise1"
    operators = (run / "operators.txt").read_text().split()
    _, messages = read_mcap(run / "run.mcap")
    sent = [m.message.split(": ", 1)[1] for _, m in messages["/log"]
            if m.message.startswith("client: ")]
    assert sent == operators and operators, (sent, operators)
