"""`qbo bench --part experiment` accounts for a run's wall seconds: the rows' shape and
sums, not their speed (speed goals are the bench's own rows, never a timed test)."""

import pytest

from server.bench.experiment import bench_experiment


@pytest.mark.slow
def test_the_time_outside_the_episode_is_split_into_its_three_phases():
    rows = bench_experiment(runs=1)
    value = {row.what.strip(): row.value for row in rows}
    outside = value["outside the episode: start-up, pictures, exit"]
    phases = [value[name] for name in (
        "start-up: the command to the episode's start",
        "the pictures: the episode's end to the last written",
        "the exits: the last picture to the command's")]
    assert all(phase > 0 for phase in phases), rows
    # one run: the phases are its own, the clocks' and files' times a few ms apart
    assert sum(phases) == pytest.approx(outside, abs=0.05), rows
    command = value["make run-experiment1, command to exit, median of 1"]
    assert command == pytest.approx(value["its episode (summary.json's wall time)"] + outside)
    # the bound adds the camera's and the recording's seconds to the physics alone
    best = next(row for row in rows if row.what.strip().startswith("at best:"))
    ceiling = value["physics alone, the episode's world and steps"]
    assert 0 < best.value < ceiling, rows
    assert best.ratio == pytest.approx(best.value / ceiling), rows
