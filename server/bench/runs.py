"""Running `qbo` as a user does, for the parts that time whole commands: a scenario's run,
the command lines of what it started, the events it recorded.
"""

from __future__ import annotations

import subprocess
import time

from server.actions.summary import Summary


def run_scenario(scenario: str, out: str, *options: str, check: bool = True) \
        -> tuple[float, float]:
    """`qbo run SCENARIO --out OUT OPTIONS`, command to exit: (wall seconds, CPU seconds
    of it and its children, user and system).  `check`: a run that does not reach its
    goal (exit 1) raises; off where such a run is a result to report."""
    import resource
    import sys

    def cpu() -> float:
        usage = resource.getrusage(resource.RUSAGE_CHILDREN)
        return usage.ru_utime + usage.ru_stime

    started, cpu_before = time.perf_counter(), cpu()
    subprocess.run([sys.executable, "-m", "server.cli", "run", scenario, "--out", out,
                    *options], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=check)
    return time.perf_counter() - started, cpu() - cpu_before


def command_lines(pid: int) -> list[list[str]]:
    """The command lines of a process's descendants (those that end meanwhile left out)."""
    import psutil

    lines = []
    try:
        children = psutil.Process(pid).children(recursive=True)
    except psutil.NoSuchProcess:
        return []
    for child in children:
        try:
            lines.append(child.cmdline())
        except psutil.NoSuchProcess:
            continue
    return lines


def event_kinds(summary: Summary) -> list[str]:
    """The kinds of a run's events, in order."""
    return [event["kind"] for event in summary.events]
