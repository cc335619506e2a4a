"""The paper's Fig. 4, replayed: decide.pl must send its operators and print its log."""

import difflib

import pytest

from server.wire.decision_client import run_pyswip, run_swipl
from server.wire.replay import ReplayExecutor
from tests.support.fig4 import fig4_script
from tests.support.scripted import server_thread, transcript_text

CLIENTS = {"swipl": run_swipl, "pyswip": run_pyswip}


@pytest.mark.parametrize("client", sorted(CLIENTS))
def test_fig4_replay(client, tmp_path, capfd):
    script = fig4_script()
    executor = ReplayExecutor(script.blocks, script.looks)
    with server_thread([executor], tmp_path) as server:
        CLIENTS[client](*server.address)
    printed = capfd.readouterr().out.splitlines()
    transcript = transcript_text(server.transcripts[0])

    diff = "\n".join(difflib.unified_diff(script.log, printed, "Fig. 4", "decide.pl",
                                          lineterm=""))
    assert printed == script.log, f"log differs from Fig. 4:\n{diff}\n\ntranscript:\n{transcript}"
    assert [str(op) for op in executor.operators] == [str(op) for op in script.operators], \
        transcript
    assert server.results[0].status == "reached", transcript
    assert (executor.result.status, executor.result.decisions) == ("reached", 14)
