"""This project's version (pyproject.toml): for `qbo --version` and every record's metadata.
Here beside the other general helpers (files, lifetime, stopping) that every package may
import."""

import tomllib
from pathlib import Path

NAME = "qbo-prolog"
# the source tree's, when this module runs from one (an editable install: `make setup`)
PYPROJECT = Path(__file__).resolve().parents[1] / "pyproject.toml"


def version() -> str:
    """The source tree's version, else the installed package's.  The tree's is read from
    its pyproject.toml: importlib.metadata took 28 ms to import, paid on the way to a
    run's first decision (the server's record metadata)."""
    try:
        project = tomllib.loads(PYPROJECT.read_text(encoding="utf-8")).get("project", {})
    except (OSError, tomllib.TOMLDecodeError):
        project = {}
    if project.get("name") == NAME and "version" in project:
        return project["version"]
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed(NAME)
    except PackageNotFoundError:  # neither a source tree nor installed
        return "unknown (not installed)"
