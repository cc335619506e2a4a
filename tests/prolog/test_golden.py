"""Golden transcripts: a fixed seed's run is deterministic, and decide.pl replays it.

Regenerate with `make golden` (tests/support/regenerate_golden.py) after a deliberate change.

OpenCV chooses its vector kernels by the CPU at run time (AVX-512 on the Intel Xeon that
made the goldens, AVX2 on an AMD EPYC, SSE4.2 on a CPU without AVX), and the recogniser's
HOG features differ between them in their last bits.  The runs are repeated with the
wider kernels switched off (OPENCV_CPU_DISABLE, read by OpenCV when it loads, so in the
action server's own process), so that a CPU without them is shown to give the same
transcripts: those bits must not move the closed loop.
"""

import difflib

import pytest

from server.actions.executor import SensorBlock, Sighting
from server.wire.decision_client import run_pyswip, run_swipl
from server.wire.replay import ReplayExecutor
from tests.support.records import PROGRAMS
from tests.support.regenerate_golden import (
    RUNS,
    deterministic_lines,
    fresh_transcript,
    golden_path,
)
from tests.support.scripted import server_thread


def _golden(scenario, seed, program="decide"):
    return golden_path(scenario, seed, program).read_text().splitlines()


def _assert_same_as_golden(scenario, seed, program, actual, what="this run"):
    expected = _golden(scenario, seed, program)
    diff = "\n".join(difflib.unified_diff(expected, actual, "golden", what, lineterm=""))
    assert actual == expected, f"{what} differs from its golden transcript:\n{diff}"


@pytest.mark.parametrize("scenario, seed, program", RUNS)
@pytest.mark.slow
def test_run_matches_its_golden_transcript(shared_runs, scenario, seed, program):
    actual = deterministic_lines(shared_runs(scenario, program, seed).folder / "transcript.txt")
    _assert_same_as_golden(scenario, seed, program, actual)


# the kernels OpenCV may not use: a CPU without AVX (SSE4.2 at most).  AVX and AVX2 alone
# would leave AVX-512 on where the CPU has it, as the Xeon here does.  (With AVX-512 alone
# off, an AMD EPYC's AVX2 path, the transcripts were the same too: 2026-12-17.)
FEWER_KERNELS = {"no-avx": "AVX,AVX2,AVX512-SKX"}
# decide.pl's two runs: beliefs.pl's see the same worlds through the same eye (all four
# were the same with fewer kernels on 2026-12-17; `make test` pays for two)


@pytest.mark.slow
@pytest.mark.parametrize("kernels", sorted(FEWER_KERNELS))
@pytest.mark.parametrize("scenario, seed, program", [r for r in RUNS if r[2] == "decide"])
def test_run_matches_its_golden_transcript_with_fewer_vector_kernels(
        tmp_path, monkeypatch, scenario, seed, program, kernels):
    monkeypatch.setenv("OPENCV_CPU_DISABLE", FEWER_KERNELS[kernels])
    actual = fresh_transcript(scenario, seed, tmp_path / scenario, program)
    _assert_same_as_golden(scenario, seed, program, actual,
                           f"the run with OPENCV_CPU_DISABLE={FEWER_KERNELS[kernels]}")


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
