"""`paper-python` against `paper`: the same rules, the same operators, seed for seed."""

import pytest

from server.actions.goal_executor import GoalExecutor
from server.baselines.paper_python import run_in_process
from server.run import RunOptions, run
from server.wire.transcript import read_transcript
from sim.generator import random_scenario
from sim.scenario_file import dump_scenario, load_scenario

pytestmark = pytest.mark.slow  # whole episodes, read back

CASES = [("experiment1", None), ("experiment2", None), ("static", 3), ("dynamic", 4)]


@pytest.mark.parametrize("name, seed", CASES)
def test_python_rules_send_the_prolog_programs_operators(tmp_path, shared_runs, recognizer,
                                                         name, seed):
    """decide.pl's run: `qbo run` of the world (the experiments' are the golden runs)."""
    if seed is None:
        scenario, paper = load_scenario(name), shared_runs(name).folder
    else:
        scenario = random_scenario(seed, name)
        source = tmp_path / f"{scenario.name}.toml"
        source.write_text(dump_scenario(scenario))
        paper = tmp_path / "paper"
        run(str(source), scenario, paper, RunOptions(pictures=False))
    prolog = [text for _, side, text in read_transcript(paper / "transcript.txt")
              if side == "client"]
    executor = GoalExecutor.start(scenario, recognizer, None)
    status, operators = run_in_process(executor, scenario.limits.max_decisions)
    python = [str(op) for op in operators]
    first = next((i for i, pair in enumerate(zip(python, prolog, strict=False))
                  if pair[0] != pair[1]), min(len(python), len(prolog)))
    assert python == prolog, (f"operators differ from #{first}: python {python[first:]}, "
                              f"prolog {prolog[first:]}")
    summary = (paper / "summary.json").read_text()
    assert f'"status": "{status}"' in summary
