"""`--part experiment` and `--part mcap`: `qbo run experiment1` from command to exit, and
what its MCAP file costs.
"""

from __future__ import annotations

from pathlib import Path

from server.actions.summary import read_summary
from server.bench.rows import Row
from server.bench.runs import run_scenario


def bench_experiment() -> list[Row]:
    """`qbo run experiment1` from the command to exit: wall time, real-time factor, split."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        wall, _ = run_scenario("experiment1", tmp)
        summary = read_summary(Path(tmp))
    rtf = summary.robot_time_s / wall
    rows = [Row("experiment", "make run-experiment1, command to exit", wall, "s wall", "<= 15",
                None, wall <= 15),
            Row("experiment", "real-time factor, command to exit", rtf, "x real time", ">= 20",
                None, rtf >= 20),
            Row("experiment", "start-up and pictures (outside the episode)",
                wall - summary.wall_time_s, "s wall")]
    rows += [Row("experiment", f"  in the episode: {name.replace('_', ' ')}", seconds, "s wall",
                 "", seconds / summary.wall_time_s)
             for name, seconds in summary.wall_time_split_s.items()]
    return rows


def bench_mcap(pairs: int = 6) -> list[Row]:
    """What run.mcap costs `make run-experiment1`: runs with and without it,
    alternated (and which goes first, too) so that both see the same machine; the best
    of each compared (this machine's run-to-run spread, +-15 %, is larger than the cost),
    in wall time (the goal) and CPU time; the recorder's own share; the file's size."""
    import statistics
    import tempfile

    kinds = {"without": ("--no-mcap",), "with": ()}
    wall: dict[str, list[float]] = {kind: [] for kind in kinds}
    cpu: dict[str, list[float]] = {kind: [] for kind in kinds}
    recording: list[float] = []  # the recorder's own share of each episode's wall time
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(pairs):
            for kind in list(kinds) if i % 2 == 0 else reversed(kinds):
                out = f"{tmp}/{kind}{i}"
                seconds, cpu_seconds = run_scenario("experiment1", out, *kinds[kind])
                wall[kind].append(seconds)
                cpu[kind].append(cpu_seconds)
                if kind == "with":
                    summary = read_summary(Path(out))
                    recording.append(summary.wall_time_split_s["recording"]
                                     / summary.wall_time_s)
        size_mb = (Path(tmp) / "with0" / "run.mcap").stat().st_size / 1e6
    without, with_mcap = (min(wall[k]) for k in kinds)
    cpu_without, cpu_with = (min(cpu[k]) for k in kinds)
    ratio = with_mcap / without
    return [Row("mcap", f"run-experiment1 without the file, best of {pairs}", without,
                "s wall"),
            Row("mcap", f"run-experiment1 with run.mcap, best of {pairs}", with_mcap,
                "s wall", "<= 1.10 x without", ratio, ratio <= 1.10),
            Row("mcap", "  CPU time with / without, best of each", cpu_with, "s CPU", "",
                cpu_with / cpu_without),
            Row("mcap", "  the recorder's own time in the episode",
                statistics.median(recording) * 100, "% episode"),
            Row("mcap", "experiment 1's run.mcap", size_mb, "MB", "<= 2", None,
                size_mb <= 2)]
