"""A description of the machine a benchmark or an evaluation ran on, and of the code it
ran, kept beside its numbers."""

from __future__ import annotations

import os
import platform
import subprocess
from pathlib import Path

SOURCE = Path(__file__).resolve().parents[2]  # the checkout this module is part of


def describe_machine() -> dict[str, str]:
    """CPU model, cores, memory, OS, Python and SWI-Prolog versions, as strings."""
    return {
        "cpu": _cpu_model(),
        "cores": str(os.cpu_count()),
        "memory": _memory(),
        "os": f"{platform.system()} {platform.release()}",
        "python": platform.python_version(),
        "swipl": _swipl_version(),
    }


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="ascii", errors="replace") as info:
            for line in info:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine()


def _memory() -> str:
    try:
        pages, size = os.sysconf("SC_PHYS_PAGES"), os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError):
        return "unknown"
    return f"{pages * size / 2**30:.0f} GiB"


def _swipl_version() -> str:
    try:
        done = subprocess.run(["swipl", "--version"], capture_output=True, text=True,
                              timeout=10, check=False)
    except OSError:
        return "not found"
    return done.stdout.strip() or "unknown"


def source_commit() -> str:
    """The checkout's commit as `git describe` names it, with "-dirty" for uncommitted
    changes; "unknown" outside a git checkout (an unpacked release)."""
    try:
        done = subprocess.run(["git", "describe", "--always", "--dirty", "--abbrev=7"],
                              cwd=SOURCE, capture_output=True, text=True, timeout=10,
                              check=False)
    except (OSError, subprocess.TimeoutExpired):  # no git here, or a hung file system
        return "unknown"
    return done.stdout.strip() or "unknown"
