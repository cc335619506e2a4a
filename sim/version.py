"""This project's version as installed (pyproject.toml): for `qbo --version` and every
record's metadata.  Here beside the other general helpers (files, lifetime, stopping)
that every package may import."""


def version() -> str:
    # imported here: importlib.metadata takes 28 ms to import, which every command's
    # start paid (qbo run's before it could start its server) for a string few need
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("qbo-prolog")
    except PackageNotFoundError:  # a tree that is not installed
        return "unknown (not installed)"
