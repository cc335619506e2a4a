"""One root for every error the project raises on purpose, and its kinds.

As Gymnasium's `error.Error`: `QboError` is the root, each subclass a kind, and each kind
says what the user does next, and so the command line's exit code (server/cli.py maps them
in one place, as `qbo COMMAND: message`).  The modules' own errors (RobotLost, BadLine,
...) derive from one of these kinds.
"""

from __future__ import annotations


class QboError(Exception):
    """Something the project knows how to name went wrong."""

    exit_code = 1  # the command line's exit for it


class UsageError(QboError, ValueError):
    """A bad option, value or input file: fix the command."""

    exit_code = 2


class ScenarioError(UsageError):
    """A scenario that cannot be used: its file, a field, or its name."""


class SetupError(QboError):
    """The machine lacks what the command needs (ROS, a master, a free port): set it up."""

    exit_code = 2


class RobotError(QboError):
    """The robot failed during a run: a topic went silent, its process died."""


class RecordError(QboError):
    """The record cannot be written (a full disk, a folder gone): the message names the
    file.  The run ends at once, its record cut at its last whole line or chunk."""


class ProtocolError(QboError, ValueError):
    """A line that breaks the protocol, or a peer that left it."""


class DecisionProgramError(QboError):
    """The decision program could not be run or failed while it ran."""
