"""The command line explains itself: a help line on every option and argument of every
command, `qbo --version`, `qbo scenarios`."""

from __future__ import annotations

import argparse
import subprocess
import sys

from server.cli import build_parser
from sim.scenario_file import SCENARIO_DIR
from tests.support.paths import REPO

QBO = [sys.executable, "-m", "server.cli"]


def _commands(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    actions = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return dict(actions[0].choices)


def test_every_option_and_argument_of_every_command_has_a_help_line():
    missing = [f"qbo {name} {action.option_strings[0] if action.option_strings else action.dest}"
               for name, command in _commands(build_parser()).items()
               for action in command._actions
               if not isinstance(action, argparse._HelpAction)
               and (not action.help or action.help == argparse.SUPPRESS)]
    assert not missing, missing


def test_every_command_has_a_help_line():
    parser = build_parser()
    subparsers = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    helped = {choice.dest for choice in subparsers._choices_actions if choice.help}
    assert helped == set(_commands(parser)), set(_commands(parser)) - helped


def test_the_version_read_from_the_tree_is_the_installed_one():
    """sim/version.py reads the tree's pyproject.toml (quicker than importlib.metadata);
    `make setup` installs the tree, so the two agree (a stale install would not)."""
    from importlib.metadata import version as installed

    from sim.version import version

    assert version() == installed("qbo-prolog")


def test_version_and_the_list_of_scenarios():
    version = subprocess.run([*QBO, "--version"], cwd=REPO, capture_output=True, text=True,
                             timeout=60)
    assert version.returncode == 0 and version.stdout.startswith("qbo 0."), version
    listed = subprocess.run([*QBO, "scenarios"], cwd=REPO, capture_output=True, text=True,
                            timeout=60)
    assert listed.returncode == 0, listed.stderr
    names = [line.split()[0] for line in listed.stdout.splitlines()]
    assert names == sorted(p.stem for p in SCENARIO_DIR.glob("*.toml")), listed.stdout
    assert all(len(line.split(maxsplit=1)) == 2 for line in listed.stdout.splitlines())


def test_a_level_without_the_graded_suite_and_a_policy_on_missions_are_refused(tmp_path):
    for argv, said in (
            (["--suite", "static", "--level", "2"], "--level selects graded worlds"),
            (["--suite", "mission", "--policy", "data/models/learned.npz"], "mission suite"),
            (["--policy", "tests/support/policies.py"], "expected a model FILE.npz")):
        done = subprocess.run([*QBO, "eval", *argv, "--out", str(tmp_path / "eval")],
                              cwd=REPO, capture_output=True, text=True, timeout=60)
        err = done.stderr.strip()
        assert done.returncode == 2 and said in err and len(err.splitlines()) == 1, done
    assert not (tmp_path / "eval").exists()  # refused before anything was written
