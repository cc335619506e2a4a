"""An interrupted evaluation goes on where it stopped: killed outright at random moments
and started again with the same command, it ends with the rows of one that never
stopped, no finished run done twice; another plan in the same folder is refused."""

import contextlib
import csv
import json
import os
import random
import signal
import subprocess
import sys
import time

import pytest

from server.evaluation.harness import plan_jobs
from server.evaluation.record import JOURNAL, EvalRecord
from sim.errors import UsageError
from tests.support.records import made_once

PLAN = ["eval", "--suite", "all", "--n", "2", "--method", "paper-python", "bug2",
        "--jobs", "2"]  # 8 runs of a few seconds each
# its seed-1 half: 4 runs, whose rows are the seed-1 rows of PLAN's (a world is its
# suite's and seed's, whatever else the plan holds)
PLAN_SEED_1 = ["eval", "--suite", "all", "--n", "1", "--method", "paper-python", "bug2",
               "--jobs", "2"]


def _eval(out, *extra) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "server.cli", *PLAN, "--out", str(out),
                           *extra], capture_output=True, text=True, timeout=300)


@pytest.fixture
def whole(shared_folder):
    """PLAN's evaluation that never stopped: made once in the session, for both tests
    that compare an interrupted one with it (16 s of CPU)."""
    folder = shared_folder / "resume-whole"
    said = []

    def make() -> int:
        said.append(_eval(folder))
        return said[0].returncode

    code = made_once(folder, make)
    assert code == 0, said[0].stderr[-2000:] if said else f"made by another worker: {folder}"
    return folder


def _rows(out) -> list[dict]:
    return [{key: value for key, value in row.items() if "wall" not in key}
            for row in csv.DictReader((out / "results.csv").open())]


@pytest.mark.slow
def test_killed_three_times_it_ends_as_one_that_never_stopped(tmp_path, whole):
    out = tmp_path / "killed"
    # seconds after the start: the whole plan takes about 8 (start-up, then runs ending)
    moments = random.Random(41).sample([2.0, 3.0, 4.0, 5.0, 6.0], 3)
    said = []
    for moment in moments:
        started = subprocess.Popen([sys.executable, "-m", "server.cli", *PLAN, "--out",
                                    str(out)], stdout=subprocess.DEVNULL,
                                   stderr=subprocess.PIPE, text=True, start_new_session=True)
        time.sleep(moment)
        with contextlib.suppress(ProcessLookupError):  # it may have ended by itself
            os.killpg(started.pid, signal.SIGKILL)  # the whole group, outright
        said.append(started.communicate()[1])
    before = len((out / JOURNAL).read_text().splitlines())
    done = _eval(out)
    assert done.returncode == 0, done.stderr[-2000:]
    assert _rows(out) == _rows(whole), (moments, said, done.stderr[-2000:])
    keys = [json.loads(line)["key"] for line in (out / JOURNAL).open()]
    assert sorted(keys) == sorted(set(keys)) and len(keys) == 8, keys  # none done twice
    assert not before or f"{before} of 8 runs were done in {out} already" in done.stderr, \
        done.stderr


def test_another_plan_in_a_used_folder_is_refused_and_fresh_starts_afresh(tmp_path):
    first = plan_jobs(["static"], 2, 1, ["bug2"], [1.0])
    EvalRecord(tmp_path, first).close()
    other = plan_jobs(["static"], 3, 1, ["bug2"], [1.0])
    with pytest.raises(UsageError, match=r"holds another evaluation .*1 runs it does not plan"):
        EvalRecord(tmp_path, other)
    record = EvalRecord(tmp_path, other, fresh=True)
    assert record.done == {}
    record.close()


def test_a_torn_journal_line_is_dropped_and_its_run_done_again(tmp_path):
    jobs = plan_jobs(["static"], 2, 1, ["bug2"], [1.0])
    record = EvalRecord(tmp_path, jobs)
    record.finished({"key": jobs[0].key, "row": {"seed": 1}, "path": None})
    record.close()
    with (tmp_path / JOURNAL).open("a") as journal:
        journal.write('{"key": "' + jobs[1].key + '", "row": {"se')  # a disk that filled
    again = EvalRecord(tmp_path, jobs)
    assert list(again.done) == [jobs[0].key]
    again.close()


@pytest.mark.dask
@pytest.mark.slow
@pytest.mark.xdist_group("dask")
def test_a_dask_worker_killed_mid_run_costs_nothing(tmp_path, whole):
    """The Dask engine runs a task whose worker died once more, elsewhere: the rows are
    those of an evaluation that lost no worker (PLAN's seed-1 half: after the first run
    ends, each worker holds one of the three left when one is killed)."""
    import psutil

    out = tmp_path / "dask"
    started = subprocess.Popen([sys.executable, "-m", "server.cli", *PLAN_SEED_1, "--executor",
                                "dask", "--out", str(out)], stdout=subprocess.DEVNULL,
                               stderr=subprocess.PIPE, text=True)
    try:
        give_up = time.monotonic() + 120
        while not (out / JOURNAL).exists() or not (out / JOURNAL).read_text():
            assert time.monotonic() < give_up and started.poll() is None, "no run ended"
            time.sleep(0.05)
        workers = [child for child in psutil.Process(started.pid).children()
                   if "spawn_main" in " ".join(child.cmdline())]
        assert workers, "no Dask worker process"
        workers[0].kill()
        _, said = started.communicate(timeout=300)
    finally:
        if started.poll() is None:
            started.kill()
            started.wait()
    assert started.returncode == 0, said[-2000:]
    assert _rows(out) == [row for row in _rows(whole) if row["seed"] == "1"], said[-2000:]
