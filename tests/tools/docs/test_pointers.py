"""Every pointer in the README, the pages and the help texts is a link that resolves: no
prose pointer ("below", "above", `"Tests" below`, "README: ...", "see README") that a
reader must hunt for, and each page's title is its label in the navigation."""

import argparse
import re

from server.cli import build_parser
from tests.support.paths import REPO

# prose that points somewhere without saying where: write a link to the heading instead
POINTERS = re.compile(r'"[^"\n]{3,}"\s+(below|above)\b|\((below|above)\b|\b(below|above)\)'
                      r'|README: |\bsee README\b|\bsee "', re.IGNORECASE)


def _pages():
    return [REPO / "README.md", *sorted((REPO / "docs").rglob("*.md"))]


def _help_texts() -> list[str]:
    texts, parsers = [], [build_parser()]
    while parsers:
        parser = parsers.pop()
        texts.append(parser.description or "")
        for action in parser._actions:
            texts.append(action.help or "")
            if isinstance(action, argparse._SubParsersAction):
                parsers += list(action.choices.values())
    return texts


def test_no_prose_pointer_without_a_link():
    found = [f"{page.relative_to(REPO)}:{number}: {match.group(0)!r} in {line.strip()[:90]!r}"
             for page in _pages()
             for number, line in enumerate(page.read_text().splitlines(), 1)
             for match in POINTERS.finditer(line)]
    found += [f"a help text: {text!r}" for text in _help_texts()
              if POINTERS.search(text) or "README" in text]
    assert not found, "pointers a reader must hunt for (link the heading instead):\n" \
        + "\n".join(found)


def test_every_page_s_title_is_its_navigation_label():
    nav = re.findall(r'^\s*- "?(.+?)"?: ([\w/.-]+\.md)\s*$', (REPO / "mkdocs.yml").read_text(),
                     re.MULTILINE)
    wrong = []
    for label, page in nav:
        title = next(line[2:].strip() for line in (REPO / "docs" / page).open()
                     if line.startswith("# "))
        if title != label.replace('\\"', '"'):
            wrong.append(f"{page}: title {title!r}, in the navigation {label!r}")
    assert nav and not wrong, "\n".join(wrong)
