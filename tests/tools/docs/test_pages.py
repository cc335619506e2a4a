"""The documentation: the README short, the site built strictly, the generated pages
what their sources generate (tools/docs/pages.py)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from tests.support.paths import REPO
from tools.docs import figures as docs_figures
from tools.docs import pages as docs_pages
from tools.docs.blocks import BLOCK_PAGES, page_path


def test_the_readme_is_at_most_250_lines():
    lines = (REPO / "README.md").read_text().splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines"


def test_every_generated_page_is_what_its_sources_generate():
    for name, generate in docs_pages.PAGES.items():
        committed = (REPO / "docs" / name).read_text()
        assert committed == generate(), f"docs/{name}: run python -m tools.docs"


def test_a_table_says_the_command_that_reproduces_it_programs_included():
    summary = json.loads((REPO / "docs" / "eval-beliefs" / "summary.json").read_text())
    assert docs_pages.eval_command(summary) == (
        "qbo eval --suite all --n 100 --seed 1 --method beliefs planner-replan "
        "--program prolog/examples/last_seen.pl --noise 1")


def test_the_site_builds_strictly(tmp_path):
    """mkdocs --strict: a broken link, a missing snippet (the tutorials include the files
    the tests run) or a page left out of the navigation fails the build."""
    built = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--quiet",
                            "--site-dir", str(tmp_path / "site")], cwd=REPO,
                           env={**os.environ, "NO_MKDOCS_2_WARNING": "1"},
                           capture_output=True, text=True, timeout=300)
    assert built.returncode == 0, built.stderr[-5000:]
    assert (tmp_path / "site" / "tutorials" / "own-program" / "index.html").exists()
    tutorial = (tmp_path / "site" / "tutorials" / "own-program" / "index.html").read_text()
    assert "qbo_episode" in tutorial, "the tutorial includes prolog/examples/last_seen.pl"


def test_every_cli_option_is_in_the_reference():
    from server.cli import build_parser

    page = (REPO / "docs" / "reference" / "cli.md").read_text()
    for action in build_parser()._subparsers._group_actions[0].choices["run"]._actions:
        for flag in action.option_strings:
            assert f"`{flag}" in page or f", {flag}" in page, flag


def test_no_figure_is_typed_into_a_hand_written_page():
    """A measured figure in prose comes from a committed file; what
    tools/docs/figures.py finds in README.md and docs/ is a bound or a listed parameter."""
    checked = {path.resolve() for path in
               docs_figures.hand_written_pages(docs_pages.WHOLE_PAGES).values()}
    assert {REPO / page_path(page) for page in BLOCK_PAGES} <= checked  # README.md among them
    assert docs_figures.check(docs_pages.WHOLE_PAGES) == []


def test_a_typed_figure_is_found_and_a_bound_or_a_parameter_is_not():
    text = ("two workers gave 1.13-1.22× one worker, now 1.8×; beliefs reached 97 % in\n"
            "10 decisions and 71.7 s wall; the goal is ≥ 90 %; `3 %` in code; errors (3 %)")
    assert docs_figures.typed_figures("concepts/body.md", text) == [
        "1.13-1.22×", "1.8×", "97 %", "10 decisions", "71.7 s wall"]
    assert docs_figures.typed_figures("any.md", "13 %") == ["13 %"]
    assert docs_figures.typed_figures("any.md", "it ended at decision 10 in 9 of 10 runs") == [
        "decision 10", "9 of 10"]
