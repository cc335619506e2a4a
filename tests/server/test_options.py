"""Every option of every `qbo` subcommand, driven with bad values generated from the
parser itself (server/cli_values.py's kinds say what each refuses), so an option is
covered the day it is added: each is one line on stderr and exit 2, no traceback, and
nothing written."""

import argparse
import json
import subprocess
import sys

from server.cli import build_parser
from tests.support.paths import REPO

GOOD = {"scenario": "experiment1"}  # a required positional's value when another is bad


def _subcommands() -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in build_parser()._actions
                  if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _cases() -> tuple[list[list[str]], list[str]]:
    """(every bad command line, every option that says no bad value)"""
    cases, uncovered = [], []
    for command, parser in _subcommands().items():
        positionals = [a for a in parser._actions if not a.option_strings and a.nargs != 0]
        for action in parser._actions:
            if action.nargs == 0 or isinstance(action, argparse._HelpAction):
                continue  # a flag takes no value that could be bad
            bad = ["nonesuch"] if action.choices else getattr(action.type, "bad", None)
            if not bad:
                uncovered.append(f"qbo {command} {action.option_strings or action.dest}")
                continue
            for value in bad:
                given = [value if p is action else GOOD[p.dest] for p in positionals
                         if p is action or p.nargs is None]
                option = [action.option_strings[0], value] if action.option_strings else []
                cases.append([command, *given, *option])
    return cases, uncovered


def test_every_option_says_what_it_refuses():
    _, uncovered = _cases()
    assert not uncovered, "options with no checked kind of value (server/cli_values.py): " \
        + ", ".join(uncovered)


def test_every_bad_value_is_one_line_and_exit_2():
    cases, _ = _cases()
    assert len(cases) > 80, len(cases)
    done = subprocess.run([sys.executable, "-m", "tests.support.bad_options"], cwd=REPO,
                          input=json.dumps(cases), capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    wrong = []
    for line in done.stdout.splitlines():
        case = json.loads(line)
        said = case["stderr"].strip().splitlines()
        command = "qbo " + case["argv"][0]
        if case["exit"] != 2 or len(said) != 1 or not said[0].startswith(command + ":") \
                or "Traceback" in case["stderr"] or case["left"]:
            wrong.append(f"{' '.join(case['argv'])}: exit {case['exit']}, left "
                         f"{case['left']}, said {case['stderr'].strip()[-600:]!r}")
    assert len(done.stdout.splitlines()) == len(cases)
    assert not wrong, f"{len(wrong)} of {len(cases)}:\n" + "\n".join(wrong)
