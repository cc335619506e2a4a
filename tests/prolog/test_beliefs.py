"""beliefs.pl on the hard cases the random suites rarely make (data/scenarios/): each is
reached, and its log shows the belief that made the difference where decide.pl's rule
(the initial direction whenever the target is out of sight) runs out of decisions."""

import pytest

from server.evaluation.methods import run_method
from sim.scenario_file import load_scenario

pytestmark = pytest.mark.slow  # whole episodes, read back

HARD_CASES = {
    # scenario: the line of beliefs.pl's log that decide.pl has no counterpart for
    "hidden_after_one_look": "lost sight, in the direction it was last seen",
    "passed_beside": "not looking: the believed target is behind, turn toward it first",
    # its way round the first box, planned round the box, passes where the eye is not fooled
    "red_distractor": "obstacles met before are in the way",
    "trap": "obstacles met before are in the way",
}


@pytest.mark.parametrize("name", HARD_CASES)
def test_beliefs_reaches_the_hard_case(tmp_path, recognizer, name):
    run = run_method("beliefs", load_scenario(name), recognizer, tmp_path)
    log = (tmp_path / "log.txt").read_text()
    assert run.summary.status == "reached", log[-3000:]
    assert HARD_CASES[name] in log, log[-3000:]
