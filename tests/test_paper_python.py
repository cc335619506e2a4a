"""`paper-python` against `paper`: the same rules, the same operators, seed for seed."""

import pytest

from classifier.recognizer import load_or_train
from server.actions.sim_executor import SimExecutor
from server.baselines.paper_python import run_in_process
from server.run import run
from server.wire.transcript import read_transcript
from sim.generator import random_scenario
from sim.scenario import dump_scenario, load_scenario

CASES = [("experiment1", None), ("experiment2", None), ("static", 3), ("dynamic", 4)]


@pytest.mark.parametrize("name, seed", CASES)
def test_python_rules_send_the_prolog_programs_operators(tmp_path, name, seed):
    if seed is None:
        scenario, source = load_scenario(name), name
    else:
        scenario = random_scenario(seed, name)
        source = tmp_path / f"{scenario.name}.toml"
        source.write_text(dump_scenario(scenario))
    run(str(source), scenario, tmp_path / "paper")
    prolog = [text for _, side, text in read_transcript(tmp_path / "paper" / "transcript.txt")
              if side == "client"]
    executor = SimExecutor(scenario, load_or_train("svm"), None)
    status, operators = run_in_process(executor, scenario.limits.max_decisions)
    python = [str(op) for op in operators]
    first = next((i for i, pair in enumerate(zip(python, prolog, strict=False))
                  if pair[0] != pair[1]), min(len(python), len(prolog)))
    assert python == prolog, (f"operators differ from #{first}: python {python[first:]}, "
                              f"prolog {prolog[first:]}")
    summary = (tmp_path / "paper" / "summary.json").read_text()
    assert f'"status": "{status}"' in summary
