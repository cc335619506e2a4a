"""`pytest --record=FILE` (tests/support/session_record.py): a session's record, read back."""

from __future__ import annotations

import json
import subprocess
import sys

from tests.support.paths import REPO


def _pytest(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           *args], cwd=REPO, capture_output=True, text=True, timeout=300)


def test_a_session_s_record_says_what_it_did_where_and_how_long(tmp_path):
    path = tmp_path / "record.json"
    done = _pytest("tests/tools/docs/test_pages.py::test_the_readme_is_at_most_250_lines",
                   f"--record={path}")
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    record = json.loads(path.read_text())
    assert record["outcomes"]["passed"] == 1, record
    assert record["command"].startswith("pytest -q"), record
    assert record["wall_s"] > 0 and record["cpu_s"] > 0, record
    assert record["pace_steps_per_s"] > 0, record
    assert {"cpu", "cores", "memory", "os", "python", "swipl"} <= set(record["machine"]), record
    # as the Makefile runs it (no test path, the record there from the session before):
    # `--record FILE` would send pytest looking for conftests beside FILE; what it
    # collects is beside the point, so it leaves out the folders that import the most
    again = _pytest("--collect-only", "--worlds=1", f"--record={path}",
                    *(f"--ignore=tests/{folder}" for folder in ("server", "sim", "classifier")))
    assert again.returncode == 0, again.stdout[-2000:] + again.stderr[-2000:]
    rewritten = json.loads(path.read_text())
    assert "--collect-only" in rewritten["command"], rewritten  # the second session's own
    assert rewritten["date"] >= record["date"], rewritten
