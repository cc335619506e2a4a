"""Figures typed into the documentation's prose, found mechanically.

Every measured figure in the README and docs/ comes from a committed file, through a
generated page (tools/docs/pages.py) or a generated block (tools/docs/blocks.py).  A
number in prose with the unit of a measurement (a rate, a ratio, a share, a count of
decisions) is therefore either a bound or goal (after ≥, ≤, ±, "at least", ...), a
parameter of the model or of a test, listed in PARAMETERS with where it is set, or a
figure someone typed: `typed_figures` finds the last kind, and `python -m tools.docs
--check` and the documentation's tests fail on one.
"""

from __future__ import annotations

import re
from pathlib import Path

from tools.docs.blocks import BLOCK, DOCS, REPO

# a number (or a range) with a measurement's unit, a count of a count, a decision's number
FIGURE = re.compile(r"(?<![\w.])\d[\d,]*(?:\.\d+)?(?:[-–]\d[\d,]*(?:\.\d+)?)?\s?"
                    r"(?:×(?!\s?\d)|x real time|%|cycles/s|steps/s|ms/image|ms an image|"
                    r"runs/s|decisions|s wall|CPU-s|passed)"
                    r"|(?<![\w.])\d+ of \d+\b|\bdecision \d+\b")
# what makes a number a bound or a goal rather than a result
BOUND = re.compile(r"(?:[≥≤<>±]|\bat (?:least|most)|\bup to|\bgoal of|\bbudget of)\s*$")
# inline code and code fences hold no typed prose, nor do generated blocks (blocks.BLOCK)
CODE = re.compile(r"```.*?```|`[^`\n]*`", re.S)

# page -> the parameters its prose names, each with the place that sets it
PARAMETERS: dict[str, dict[str, str]] = {
    "concepts/behaviour.md": {
        "a 1 %": "sim/disturbances.py: odometry_radius_sd, the believed wheel radius's error",
        "echo, 3 %": "sim/disturbances.py: sonar_dropout, the share of missed echoes",
    },
    "concepts/body.md": {
        "(3 %": "sim/disturbances.py: wheel_gain_sd and sonar_dropout",
        "a 1 %": "sim/disturbances.py: odometry_radius_sd, the believed wheel radius's error",
    },
    "concepts/eye.md": {
        "(30-80 %": "classifier/dataset.py: HALF_HIDDEN, how much of a half-hidden post shows",
    },
    "reference/prolog.md": {"1 %": "sim/disturbances.py: odometry_radius_sd"},
    "tutorials/missions.md": {"1 %": "sim/disturbances.py: odometry_radius_sd"},
    "reference/tests.md": {
        "and 8 decisions": "tests/server/test_stopping.py: the decisions Ctrl-C comes after",
        "at 2×": "tests/support/ros_runs.py: PACE, the ROS tests' --real-time-factor",
    },
    "results/missions.md": {"(200 decisions": "sim/scenario.py: max_decisions, a goal's default"},
    "tutorials/evaluate.md": {"95 %": "server/evaluation/stats.py: wilson_interval's z"},
    "tutorials/gymnasium.md": {"(200 decisions": "sim/scenario.py: max_decisions, a goal's "
                               "default (server/gym/__init__.py: DECISION_STEPS)"},
    "results/ros.md": {"at 1×": "server/bench/ros.py: bench_ros_attached, a robot's own pace"},
}


def prose(text: str) -> str:
    """A page's text without its code and generated blocks, one space between words
    (a figure may be broken over two lines)."""
    return " ".join(CODE.sub("", BLOCK.sub("", text)).split())


def typed_figures(name: str, text: str) -> list[str]:
    """The figures page `name` (relative to docs/, or README.md) types into its prose
    that are neither bounds nor its listed parameters."""
    allowed = PARAMETERS.get(name, {})
    text = prose(text)
    found = []
    for match in FIGURE.finditer(text):
        before = text[max(0, match.start() - 12):match.start()]
        if BOUND.search(before):
            continue
        if any(len(phrase) >= len(match.group(0))
               and text[match.end() - len(phrase):match.end()] == phrase for phrase in allowed):
            continue
        found.append(match.group(0))
    return found


def hand_written_pages(generated: frozenset[str]) -> dict[str, Path]:
    """README.md and every page of docs/ that is not generated whole."""
    pages = {"README.md": REPO / "README.md"}
    pages |= {str(path.relative_to(DOCS)): path for path in sorted(DOCS.rglob("*.md"))
              if str(path.relative_to(DOCS)) not in generated}
    return pages


def check(generated: frozenset[str]) -> list[str]:
    """One line for each typed figure in the hand-written pages."""
    return [f"{name}: '{figure}' is typed: generate it from a committed file (a block of "
            f"tools/docs/blocks.py) or, if it is a bound or a parameter, say so "
            f"(tools/docs/figures.py, PARAMETERS)"
            for name, path in hand_written_pages(generated).items()
            for figure in typed_figures(name, path.read_text())]
