"""The documentation's generated parts: `python -m tools.docs` (`--check`: write nothing).

pages.py writes the pages that are generated whole (the CLI, scenario and Prolog
references, the evaluation and benchmark tables) and fills the generated blocks of the
hand-written pages (blocks.py); overview.py makes "Results at a glance".  Every figure
comes from a committed file; tests/tools/docs/ fail when a page differs from what its
files generate.
"""
