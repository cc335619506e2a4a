"""This project's version as installed (pyproject.toml): for `qbo --version` and every
record's metadata.  Here beside the other general helpers (files, lifetime, stopping)
that every package may import."""

from importlib.metadata import PackageNotFoundError
from importlib.metadata import version as _installed


def version() -> str:
    try:
        return _installed("qbo-prolog")
    except PackageNotFoundError:  # a tree that is not installed
        return "unknown (not installed)"
