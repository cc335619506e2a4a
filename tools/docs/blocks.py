"""Generated blocks inside hand-written documentation pages.

A page's prose is written by hand; its figures are not.  Each block is a pair of HTML
comments that Markdown does not show, and what lies between them is generated from the
committed files the opening comment names:

    <!-- table from docs/eval/summary.json [more summaries] -->   a `qbo eval` table
    <!-- goal table from docs/eval-mission/summary.json -->       a mission's per goal
    <!-- recogniser report from docs/eye/recogniser-report.json --> the eye's held-out test
    <!-- test records -->                                          docs/tests/*.json
    <!-- bench parts -->                                           what each part measures

each closed by `<!-- end of KIND -->` (tables by `<!-- end of table -->`); pages.py fills
the pages in BLOCK_PAGES, and its test fails when one differs from what its files make.
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
DOCS = REPO / "docs"
# the hand-written pages that hold generated blocks
BLOCK_PAGES = ("results/evaluation.md", "results/missions.md", "benchmarks.md",
               "tutorials/gymnasium.md",
               "reference/tests.md", "concepts/eye.md", "../README.md")
TEST_RECORDS = DOCS / "tests"  # `make test`'s runs/test-record.json files, kept (--record)


def _read(name: str) -> dict:
    return json.loads((REPO / name).read_text())


def cell(text: str) -> str:
    """One line of a Markdown table's cell."""
    return " ".join(text.split()).replace("|", "\\|")


# ---------------------------------------------------------------- qbo eval

def eval_command(summary: dict) -> str:
    """The `qbo eval` command that reproduces a summary (the worlds come from the seeds)."""
    plan = summary["plan"]
    seeds, programs = plan["seeds"], plan.get("programs", {})
    policies = plan.get("policies", {})
    methods = [m for m in plan["methods"] if m not in programs and m not in policies]
    return (f"qbo eval --suite {_suite(plan['suites'])} --n {len(seeds)} --seed {seeds[0]}"
            + (f" --method {' '.join(methods)}" if methods else "")
            + (f" --program {' '.join(programs.values())}" if programs else "")
            + (f" --policy {' '.join(policies.values())}" if policies else "")
            + f" --noise {' '.join(f'{n:g}' for n in plan['noises'])}")


def where(record: dict) -> str:
    """When and on what a record was made, as it says.  The summaries made before `qbo
    eval` recorded either carry the date of the commit that added their rows, found in
    git's history and said so (`date_from`), and no machine."""
    machine = record.get("machine")
    if machine is None:
        return (f"{record['date']} ({record['date_from']}); machine not recorded (the file "
                f"predates it)")
    commit = f" at commit {record['commit']}" if "commit" in record else ""
    return (f"{record['date'][:10]}{commit} on {machine['cpu']}, {machine['cores']} cores, "
            f"{machine['memory']}, {machine['os']}, Python {machine['python']}, "
            f"{machine['swipl']}")


def _suite(suites: list[str]) -> str:
    from sim.graded import suite_level

    levels = [str(suite_level(s)) for s in suites if suite_level(s) is not None]
    if levels:
        return "graded --level " + " ".join(levels)
    return "all" if sorted(suites) == ["dynamic", "static"] else " ".join(suites)


def _provenance(name: str, summary: dict) -> str:
    """A committed summary's command, size and where it ran, as a line above its table."""
    return (f"`{eval_command(summary)}`: `{name}`, {summary['runs']} runs in "
            f"{summary['wall_time_s']:,.0f} s wall with {summary['jobs']} "
            f"{summary['engine']} workers; {where(summary)}.")


def eval_table(files: list[str]) -> str:
    """The committed summaries `files` as one `qbo eval` table, their rows merged by
    noise and suite, each file's command and provenance above it."""
    from server.evaluation.harness import format_table

    summaries = [_read(name) for name in files]
    lines = [_provenance(name, summary) for name, summary in zip(files, summaries, strict=True)]
    merged = sorted((row for summary in summaries for row in summary["table"]),
                    key=lambda row: (row["noise"], row["suite"]))
    return "\n\n".join(["\n\n".join(lines), format_table({"table": merged})]) + "\n"


def goal_table(files: list[str]) -> str:
    """A committed mission summary's per-goal table: reached / planned (tried)."""
    from server.evaluation.harness import format_goal_table

    (name,) = files
    return format_goal_table(_read(name)) + "\n"


def graded_table(files: list[str]) -> str:
    """A committed graded evaluation: its command, success by level, by each measure."""
    from server.evaluation.grades import format_graded_table, format_measure_table

    (name,) = files
    summary = _read(name)
    return (f"{_provenance(name, summary)}\n\n{format_graded_table(summary['graded'])}\n\n"
            f"{format_measure_table(summary['graded'])}\n")


def training_record(files: list[str]) -> str:
    """`qbo learn`'s record of the committed model: what it was trained on, how long."""
    (name,) = files
    r = _read(name)
    return (f"`{r['command']}`: {where(r)}; {r['episodes']} episodes on the suites "
            f"{', '.join(r['suites'])} (seeds {r['seeds'][0]}-{r['seeds'][1]}, at most "
            f"{r['episode_steps']} steps each, random actions at rates "
            f"{', '.join(f'{e:g}' for e in r['epsilons'])}), {r['transitions']:,} "
            f"transitions over {r['states_visited']} states; the behaviour reached the "
            f"target in {r['behaviour_reached']} episodes.  Trained in {r['wall_s']:,.0f} s "
            f"wall; the model is {r['model_bytes']:,} bytes.\n")


# ---------------------------------------------------------------- the eye

def recogniser_report(files: list[str]) -> str:
    """`qbo train`'s report: per method, each class on the held-out images, and the
    confusion over every image and every target in view."""
    (name,) = files
    record = _read(name)
    lines = [f"`qbo train --out {name}`: {where(record)}."]
    for report in record["reports"]:
        lines += ["", f"`{report['method']}`, {report['images']} held-out images, trained in "
                      f"{report['train_s']:.0f} s; {report['ms_per_image_one_class']:.2f} ms an "
                      f"image for one class, {report['ms_per_image_all_classes']:.2f} for all; "
                      f"targets called another target's class: "
                      f"{report['confusion_between_targets']:.1%}", "",
                  "| class | images | accuracy | precision | recall | bearing error median / "
                  "p95 | range error median | cases below 1.00 |",
                  "|---|---|---|---|---|---|---|---|"]
        for cls, c in report["classes"].items():
            below = ", ".join(f"{case} {value:.2f}" for case, value in c["by_case"].items()
                              if value < 1.0) or "-"
            lines.append(f"| {cls} | {c['images']} | {c['accuracy']:.3f} | "
                         f"{c['precision']:.3f} | {c['recall']:.3f} | "
                         f"{c['bearing_error_median_deg']:.2f}° / "
                         f"{c['bearing_error_p95_deg']:.2f}° | {c['range_error_median']:.1%} | "
                         f"{below} |")
        called = list(next(iter(report["confusion"].values())))
        lines += ["", "| truth \\ called | " + " | ".join(called) + " |",
                  "|---" * (len(called) + 1) + "|"]
        lines += [f"| {truth} | " + " | ".join(str(row[c]) for c in called) + " |"
                  for truth, row in report["confusion"].items()]
    return "\n".join(lines) + "\n"


# ---------------------------------------------------------------- tests and benchmarks

def test_records(_files: list[str]) -> str:
    """The committed test-session records (tests/support/session_record.py) as one table."""
    lines = ["| record | outcome | wall | CPU (all processes) | CPU / cores | the machine's "
             "pace | commit, date, machine | command |", "|---|---|---|---|---|---|---|---|"]
    for path in sorted(TEST_RECORDS.glob("*.json")):
        record = json.loads(path.read_text())
        machine = record["machine"]
        cores = int(machine["cores"])
        lines.append(
            f"| `docs/tests/{path.name}` | {_outcomes(record)} | {record['wall_s']:.0f} s | "
            f"{record['cpu_s']:,.0f} s | {record['cpu_s'] / cores:.0f} s | {_pace(record)} | "
            f"{record['commit']}, {record['date'][:10]}, {machine['cpu']}, {cores} cores, "
            f"{machine['memory']} | `{cell(record['command'])}` |")
    return "\n".join(lines) + "\n"


def _outcomes(record: dict) -> str:
    """A test record's outcomes that happened, as "299 passed, 1 failed"."""
    return ", ".join(f"{n} {key}" for key, n in record["outcomes"].items() if n)


def _pace(record: dict) -> str:
    """How fast the machine ran the simulation after the session, where it was measured."""
    pace = record.get("pace_steps_per_s")
    return "not measured" if pace is None else f"{pace:,} physics steps/s"


def test_summary(files: list[str]) -> str:
    """One test record (docs/tests/) as a sentence: what `make test` took, where."""
    (name,) = files
    record = _read(name)
    machine = record["machine"]
    return (f"`make test` at commit {record['commit']} on {record['date'][:10]}: "
            f"{_outcomes(record)} in {record['wall_s']:.0f} s of wall time, "
            f"{record['cpu_s']:,.0f} s of CPU time (every process it started) on "
            f"{machine['cpu']}, {machine['cores']} cores, {machine['memory']}, "
            f"which ran the robot alone at {_pace(record)} that day.\n")


def bench_parts(_files: list[str]) -> str:
    """Each `qbo bench` part: its name, then what it measures (its function's docstring)."""
    from server.bench import PARTS

    return "\n".join(f"- **`{name}`** (`{part.__module__}`): "
                     + " ".join((part.__doc__ or "").split())
                     for name, part in PARTS.items()) + "\n"


# ---------------------------------------------------------------- filling a page

# the kind of block -> (how its end is marked, what makes its content from its files)
BLOCKS: dict[str, tuple[str, Callable[[list[str]], str]]] = {
    "table": ("table", eval_table),
    "goal table": ("table", goal_table),
    "graded table": ("table", graded_table),
    "training record": ("training record", training_record),
    "recogniser report": ("recogniser report", recogniser_report),
    "test records": ("test records", test_records),
    "test summary": ("test summary", test_summary),
    "bench parts": ("bench parts", bench_parts),
}
BLOCK = re.compile(r"(?P<start><!-- (?P<kind>" + "|".join(sorted(BLOCKS, key=len, reverse=True))
                   + r")(?: from (?P<files>[^>]+?))? -->\n).*?(?P<end><!-- end of "
                   r"(?P<ends>[a-z ]+) -->)", re.DOTALL)


def page_path(page: str) -> Path:
    """A page's file relative to the repository, for messages (README.md is ../ of docs/)."""
    return (DOCS / page).resolve().relative_to(REPO)


def fill_blocks(page: str) -> str:
    """The hand-written `page` (relative to docs/) with each of its blocks generated."""
    def block(match: re.Match) -> str:
        ends, render = BLOCKS[match.group("kind")]
        if match.group("ends") != ends:
            raise ValueError(f"{page_path(page)}: a {match.group('kind')!r} block closed by "
                             f"'end of {match.group('ends')}', not 'end of {ends}'")
        files = (match.group("files") or "").split()
        return f"{match.group('start')}\n{render(files)}\n{match.group('end')}"

    return BLOCK.sub(block, (DOCS / page).read_text())
