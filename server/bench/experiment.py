"""`--part experiment` and `--part mcap`: `qbo run experiment1` from command to exit
against its episode and the episode against its physics alone, and what its MCAP file
costs.
"""

from __future__ import annotations

import time
from pathlib import Path

from server.actions.summary import read_summary
from server.bench.rows import Row
from server.bench.runs import run_scenario


def bench_experiment(runs: int = 5) -> list[Row]:
    """`qbo run experiment1` from the command to exit, `runs` times (medians; each ratio
    the median of the runs' own): its wall time against its episode's own
    (summary.json), the time outside the episode split (start-up, pictures, exits), the
    episode's real-time factor against that of stepping its world alone for as many
    steps (the physics' own ceiling, measured after each run) and against the best it
    could do with its camera and recording besides, the episode's wall time split."""
    import statistics
    import tempfile

    from server.bench.body import stepping_rates
    from sim.scenario_file import load_scenario
    from sim.world import PHYSICS_STEP_S

    scenario = load_scenario("experiment1")
    commands, summaries, alone, phases = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(runs):
            started = time.time()
            wall, _ = run_scenario("experiment1", f"{tmp}/{i}")
            commands.append(wall)
            summaries.append(read_summary(Path(tmp) / str(i)))
            phases.append(_outside_the_episode(Path(tmp) / str(i), summaries[-1], started,
                                               time.time()))
            steps = round(summaries[-1].robot_time_s / PHYSICS_STEP_S)
            alone.append(stepping_rates(scenario, steps)[0])
    median = statistics.median
    episodes = [s.wall_time_s for s in summaries]
    episode, command = median(episodes), median(commands)
    robot_s = summaries[0].robot_time_s  # the same run every time (deterministic)
    steps = round(robot_s / PHYSICS_STEP_S)
    split = {name: median(s.wall_time_split_s[name] for s in summaries)
             for name in summaries[0].wall_time_split_s}
    ticks = split["physics"] + split["bookkeeping"]
    ceiling_rtf = median(alone) * PHYSICS_STEP_S
    rtf = robot_s / episode
    # each ratio is the median of the runs' own, each run against its own episode and the
    # ceiling measured right after it (the machine's speed moves between runs): the
    # wall seconds the physics alone took for the episode's steps, against the episode's
    alone_s = [steps / a for a in alone]
    command_ratio = median(c / e for c, e in zip(commands, episodes, strict=True))
    rtf_ratio = median(a / e for e, a in zip(episodes, alone_s, strict=True))
    ticks_ratio = median((s.wall_time_split_s["physics"] + s.wall_time_split_s["bookkeeping"])
                         / a for s, a in zip(summaries, alone_s, strict=True))
    # the best the episode could do with nothing but the physics, the eye's images and
    # run.mcap (which no change that keeps the transcripts can make cheaper here)
    bests_s = [a + s.wall_time_split_s["camera"] + s.wall_time_split_s["recording"]
               for s, a in zip(summaries, alone_s, strict=True)]
    bound_ratio = median(a / b for a, b in zip(alone_s, bests_s, strict=True))
    rows = [Row("experiment", f"make run-experiment1, command to exit, median of {runs}",
                command, "s wall", "<= 1.3 x the episode", command_ratio,
                command_ratio <= 1.3),
            Row("experiment", "  its episode (summary.json's wall time)", episode, "s wall"),
            Row("experiment", "  outside the episode: start-up, pictures, exit",
                median(c - e for c, e in zip(commands, episodes, strict=True)), "s wall"),
            *(Row("experiment", f"    {name}", median(run[name] for run in phases), "s wall")
              for name in phases[0]),
            Row("experiment", "physics alone, the episode's world and steps", ceiling_rtf,
                "x real time"),
            Row("experiment", "the episode's real-time factor", rtf, "x real time",
                ">= 40 and >= 0.8 of physics alone", rtf_ratio,
                rtf >= 40 and rtf_ratio >= 0.8),
            Row("experiment", "  at best: physics alone, the episode's camera and recording",
                median(robot_s / b for b in bests_s), "x real time", "", bound_ratio),
            Row("experiment", "the episode's ticks against physics alone", ticks, "s wall",
                "<= 1.05 x physics alone", ticks_ratio, ticks_ratio <= 1.05)]
    rows += [Row("experiment", f"  in the episode: {name.replace('_', ' ')}", seconds, "s wall",
                 "", seconds / episode)
             for name, seconds in split.items()]
    return rows


def _outside_the_episode(record: Path, summary, started: float, ended: float) \
        -> dict[str, float]:
    """A run's wall seconds outside its episode, from the clock times of the command's
    start and exit and of its record's files: summary.json is written as the episode
    ends (its wall time before that), the pictures after it."""
    episode_end = (record / "summary.json").stat().st_mtime
    pictures = max((record / name).stat().st_mtime
                   for name in ("trajectory.png", "figure.png"))
    return {"start-up: the command to the episode's start":
            episode_end - summary.wall_time_s - started,
            "the pictures: the episode's end to the last written": pictures - episode_end,
            "the exits: the last picture to the command's": ended - pictures}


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
