"""What every test module shares: the session's trained eye, its temporary folder, and
the test tiers.

`make test` runs the suite on three pytest-xdist workers (`--dist loadgroup`); tests
that share a resource carry `pytest.mark.xdist_group(name)` and so run on one worker,
one after another.  `make check` runs the quick tier: everything not marked `slow`, `ros`
or `dask` (the markers are declared in pyproject.toml).
"""

from __future__ import annotations

import sys
import tempfile
from collections.abc import Iterator
from pathlib import Path

import pytest

from classifier.recognizer import Recognizer, load_or_train
from tests.support.records import shared_run
from tests.support.session_record import SESSION_RECORD, SessionRecord

# the property test of tests/server/actions/test_actions_end.py: its worlds come in shards this size
WORLDS_PER_SHARD = 25


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--worlds", type=int, default=100, metavar="N",
                     help="how many random worlds the actions' property test draws "
                          f"(in shards of {WORLDS_PER_SHARD}, each with its own fixed seed)")
    parser.addoption("--record", default=None, metavar="FILE",
                     help="write the session's outcome, wall and CPU time, commit and "
                          "machine to FILE as JSON (make test: runs/test-record.json); "
                          "write it --record=FILE (the Makefile says why)")


def pytest_generate_tests(metafunc: pytest.Metafunc) -> None:
    """`world_shard`: (seed, worlds) pairs that add up to --worlds."""
    if "world_shard" in metafunc.fixturenames:
        worlds = metafunc.config.getoption("worlds")
        if worlds < 1:
            raise pytest.UsageError(f"--worlds {worlds}: must be at least 1")
        shards = [(shard, min(WORLDS_PER_SHARD, worlds - start))
                  for shard, start in enumerate(range(0, worlds, WORLDS_PER_SHARD))]
        metafunc.parametrize("world_shard", shards,
                             ids=[f"shard{shard}-{count}worlds" for shard, count in shards])


def pytest_sessionstart(session: pytest.Session) -> None:
    """The eye, before any worker starts: in the controller (or the only process without
    xdist).  It is committed (data/models/svm.npz), so this loads it; where it was
    deleted, it is trained here once, and the workers load what this saved instead of
    each training it for a quarter of a minute."""
    if not hasattr(session.config, "workerinput"):
        session.config.stash[SESSION_RECORD] = SessionRecord(session.config)
        load_or_train("svm")


@pytest.hookimpl(wrapper=True)
def pytest_collection(session: pytest.Session) -> Iterator[None]:
    """The test modules, rewritten for pytest's asserts, are cached beside them even
    where PYTHONDONTWRITEBYTECODE is set (it is on these machines, and the Makefile
    byte-compiles everything else): each xdist worker otherwise rewrites and compiles
    every test module again, 1.0 of the 3.6 s a collection took (2026-12-22)."""
    writes = sys.dont_write_bytecode
    sys.dont_write_bytecode = False  # pytest looks at it as it imports each test module
    try:
        return (yield)
    finally:
        sys.dont_write_bytecode = writes


def pytest_terminal_summary(terminalreporter, config: pytest.Config) -> None:
    """The outcome counts, as the terminal's last line gives them (xdist's workers'
    reports arrive here in the controller)."""
    if (record := config.stash.get(SESSION_RECORD, None)) is not None:
        record.outcomes = {key: len(terminalreporter.stats.get(key, []))
                           for key in ("passed", "failed", "error", "skipped")}


def pytest_unconfigure(config: pytest.Config) -> None:
    """With --record: the file, written once the workers (and what they started) have
    ended, so that their CPU time is counted."""
    if (record := config.stash.get(SESSION_RECORD, None)) is not None:
        record.write()


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Tests that share a module-scoped fixture (a whole run read back by several tests)
    go to one xdist worker together: else each worker would make it again.  And the
    long tests (slow, ros, dask) run before the quick ones."""
    for item in items:
        definitions = getattr(item, "_fixtureinfo", None)
        if definitions is None:
            continue
        for name in definitions.names_closure:
            for fixture in definitions.name2fixturedefs.get(name, ()):
                if fixture.scope == "module" and not item.get_closest_marker("xdist_group"):
                    item.add_marker(pytest.mark.xdist_group(f"{item.module.__name__}.{name}"))
    # The long tests first.  xdist's loadgroup scheduler hands out the groups first
    # (the largest first) and then the single tests in collection order, two queued on
    # each worker; the property test's shards, collected late and 15-40 s each, came
    # last and queued behind one another on one worker, which ran on alone for 34 s
    # while the other two were done (a per-test timeline of `make test`).  Run first,
    # the long ones leave the quick ones to even out the end.
    items.sort(key=lambda item: not any(item.get_closest_marker(mark)
                                        for mark in ("slow", "ros", "dask")))


@pytest.fixture(scope="session", autouse=True)
def temporary_files_in_the_session(tmp_path_factory) -> Iterator[None]:
    """Every temporary file of the session and of the processes its tests start (TMPDIR)
    in the session's own folder, which pytest deletes three sessions later: a process
    a test kills outright (SIGKILL) cannot remove its own, and left them in /tmp."""
    with pytest.MonkeyPatch.context() as patch:  # both undone at the session's end
        patch.setenv("TMPDIR", str(tmp_path_factory.mktemp("tmp", numbered=False)))
        patch.setattr(tempfile, "tempdir", None)  # gettempdir() reads TMPDIR again
        yield


@pytest.fixture(scope="session")
def shared_folder(tmp_path_factory, worker_id) -> Path:
    """The folder this session's workers share (tests/support/records.py)."""
    base = tmp_path_factory.getbasetemp()
    return base if worker_id == "master" else base.parent  # this session's, either way


@pytest.fixture(scope="session")
def shared_runs(shared_folder):
    """`shared_runs(scenario, program="decide", seed=1)`: that run's Record, made once in
    this session whichever worker asks first (tests/support/records.py)."""
    return lambda scenario, program="decide", seed=1: shared_run(shared_folder, scenario,
                                                                 seed, program)


@pytest.fixture(scope="session")
def recognizer() -> Recognizer:
    """The trained `svm` recogniser, loaded once per worker."""
    return load_or_train("svm")
