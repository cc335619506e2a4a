"""The kinds of value the command line takes, each checked as it is parsed, and the parser
that says a bad one in one line.

Every option that takes a value has one of these as its `type` (or `choices`): a bad value
is then argparse's error, which `OneLineParser` prints as `qbo COMMAND: what was wrong`
with exit 2, before anything starts or is written.  Each kind carries `bad`, values it
refuses: tests/server/test_options.py drives every option of every subcommand with them,
so an option is covered the day it is added.  ROS-free, and cheap to import.
"""

from __future__ import annotations

import argparse
import ipaddress
import math
import os
import re
import sys
from pathlib import Path

from sim.scenario_file import SCENARIO_DIR


class OneLineParser(argparse.ArgumentParser):
    """argparse's parser, but a usage error is one line on stderr (and exit 2)."""

    def error(self, message: str) -> None:
        self.exit(2, f"{self.prog}: {message} ({self.prog} --help says more)\n")


def _kind(bad: tuple[str, ...]):
    """Give a converter the bad values it refuses (for the options' test) and a name
    argparse uses in its message."""
    def mark(convert):
        convert.bad = bad
        return convert
    return mark


def _number(text: str, kind, what: str):
    try:
        value = kind(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None
    if isinstance(value, float) and not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not {what}")
    return value


def _within(kind, what: str, bad: tuple[str, ...], *, low=None, high=None, above=None):
    """A converter to `kind` (int or float, finite) of `what`: at least `low`, at most
    `high`, more than `above`, where given."""
    @_kind(bad)
    def convert(text: str):
        value = _number(text, kind, what)
        if (low is not None and value < low) or (high is not None and value > high) \
                or (above is not None and value <= above):
            raise argparse.ArgumentTypeError(f"{text} is not {what}")
        return value
    return convert


port = _within(int, "a port (0 to 65535)", ("-1", "65536", "http"), low=0, high=65535)
count = _within(int, "a whole number of at least 1", ("0", "-3", "two"), low=1)
seed = _within(int, "a seed (a whole number, 0 or more)", ("-1", "1.5"), low=0)
positive = _within(float, "a finite number above 0", ("0", "-2", "nan", "inf", "fast"),
                   above=0)
non_negative = _within(float, "a finite number, 0 or more", ("-1", "nan", "inf", "none"),
                       low=0)
pid = _within(int, "a process id", ("0", "-5", "me"), low=1)


@_kind(("-1", "999", "x"))
def open_fd(text: str) -> int:
    """A file descriptor this process inherited open."""
    value = _number(text, int, "a file descriptor")
    try:
        os.fstat(value)
    except OSError:
        raise argparse.ArgumentTypeError(f"{value} is not an open file descriptor") from None
    return value


@_kind(("", "two words", "a/b"))
def host(text: str) -> str:
    """An IP address or a host name."""
    try:
        ipaddress.ip_address(text)
        return text
    except ValueError:
        pass
    if not re.fullmatch(r"[A-Za-z0-9]([A-Za-z0-9.-]{0,251}[A-Za-z0-9])?", text):
        raise argparse.ArgumentTypeError(f"{text!r} is not an IP address or a host name")
    return text


@_kind(("nonsense", "tcp://nohost", "tcp://h:99999"))
def scheduler(text: str) -> str:
    """A Dask scheduler's address, tcp://HOST:PORT."""
    found = re.fullmatch(r"tcp://([^:/]+):(\d+)", text)
    if not found or not 0 < int(found[2]) <= 65535:
        raise argparse.ArgumentTypeError(f"{text!r} is not a scheduler's tcp://HOST:PORT")
    return text


@_kind(("nonesuch", "."))
def scenario(text: str) -> str:
    """A scenario's name under data/scenarios/, or a TOML file (parsed when it is used)."""
    path = Path(text)
    if (SCENARIO_DIR / f"{text}.toml").is_file() or (path.suffix == ".toml" and path.is_file()):
        return text
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a directory, not a scenario")
    raise argparse.ArgumentTypeError(f"no scenario {text!r}: neither a name under "
                                     f"data/scenarios/ (qbo scenarios lists them) nor a TOML file")


def existing_file(suffix: str, what: str = "", kind: str = ""):
    """A readable file ending in `suffix`: `what` it is (a decision program), and `kind`
    of file ("a Prolog .pl file"), for the messages."""
    what, kind = what or f"{suffix} file", kind or f"a {suffix} file"

    @_kind((".", f"missing{suffix}", "README.md"))
    def convert(text: str) -> Path:
        path = Path(text)
        if path.is_dir():
            raise argparse.ArgumentTypeError(f"{text} is a directory, not {kind}")
        if path.suffix != suffix:
            raise argparse.ArgumentTypeError(f"a {what} is {kind}, not {text!r}")
        if not os.access(path, os.R_OK):
            raise argparse.ArgumentTypeError(f"no {what} at {text!r}")
        return path
    convert.__name__ = f"{suffix[1:]}_file"
    return convert


@_kind(("/dev/null", "/proc/version/under"))
def out_dir(text: str) -> Path:
    """A folder for a record: one that is there, or one that can be made."""
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a file, not a folder for the record")
    parent = next((p for p in [path, *path.parents] if p.exists()), Path("."))
    if not parent.is_dir() or not os.access(parent, os.W_OK | os.X_OK):
        raise argparse.ArgumentTypeError(f"{text} cannot be made: {parent} is not a "
                                         "writable folder")
    return path


@_kind((".", "/proc/version/under.json"))
def out_file(text: str) -> Path:
    """A file to write: not a folder, in a folder that is or can be made."""
    path = Path(text)
    if path.is_dir():
        raise argparse.ArgumentTypeError(f"{text} is a folder, not a file to write")
    out_dir(str(path.parent) if str(path.parent) else ".")
    return path


@_kind(("nonesuch",))
def name(text: str) -> str:
    """A name the command checks against what it knows (a method, a benchmark part)."""
    return text


def display_needed(flag: str) -> None:
    """`--gui` opens a window: without a display there is none to open."""
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY") \
            and not os.environ.get("WAYLAND_DISPLAY"):
        from sim.errors import UsageError

        raise UsageError(f"{flag}: no display to open a window on (DISPLAY is not set)")
