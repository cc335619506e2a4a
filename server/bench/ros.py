"""`--part ros`, `ros-viewer`, `ros-loaded`, `ros-attached`: the experiments over ROS 1 (a
master, the simulated Q.bo node, the server), lockstep and free-running, watched, loaded
and attached.
"""

from __future__ import annotations

import json
import os
import subprocess
import time
from pathlib import Path

from server.actions.summary import read_summary
from server.bench.rows import Row
from server.bench.runs import command_lines, event_kinds, run_scenario


def bench_ros(seeds: tuple[int, ...] = (1, 2, 3, 4, 5)) -> list[Row]:
    """Experiments 1 and 2 over ROS (a master, the simulated Q.bo node, the server,
    decide.pl) against the same runs with --robot sim, alternated, seeds 1-5: reached, the
    event sequence, decisions and robot time per run; over experiment 1's runs, the
    medians of the real-time factor (in the episode, and command to exit) and its ratio to
    --robot sim, the cmd_vel -> odom latency (robot time) against one odom period, the
    late control ticks, and when a real robot's sensed criterion would have ended it.
    The same runs in lockstep (`--lockstep`): how many made --robot sim's decisions
    (operator by operator) and events, and their real-time factor in the episode."""
    import statistics
    import tempfile

    kinds = {"sim": ("--no-mcap",), "ros": ("--no-mcap", "--robot", "ros"),
             "lockstep": ("--no-mcap", "--robot", "ros", "--lockstep")}
    runs: dict[tuple[str, int, str], tuple[dict, float]] = {}
    operators: dict[tuple[str, int, str], list[str]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        for experiment in ("experiment1", "experiment2"):
            for i, seed in enumerate(seeds):
                for kind in list(kinds) if i % 2 == 0 else reversed(kinds):
                    out = f"{tmp}/{experiment}-{seed}-{kind}"
                    wall, _ = run_scenario(experiment, out, "--seed", str(seed),
                                            *kinds[kind], check=False)
                    summary = read_summary(Path(out))
                    runs[experiment, seed, kind] = (summary, wall)
                    operators[experiment, seed, kind] = [
                        json.loads(line)["operator"]
                        for line in (Path(out) / "trace.jsonl").read_text().splitlines()]
        bag_mb = (Path(tmp) / f"experiment1-{seeds[0]}-ros" / "run.bag").stat().st_size / 1e6

    def rtf(kind: str, whole: bool, experiments=("experiment1",)) -> float:
        return statistics.median(
            summary.robot_time_s / (wall if whole else summary.wall_time_s)
            for (experiment, _, k), (summary, wall) in runs.items()
            if experiment in experiments and k == kind)

    timings = [summary.ros_timing for (_, _, kind), (summary, _) in runs.items()
               if kind == "ros"]
    p95 = statistics.median(t["cmd_vel_to_odom_s"]["p95"] for t in timings)
    period = timings[0]["odom_period_s"]
    late = statistics.median(t["late_ticks"] / t["ticks"] for t in timings)
    rows = [Row("ros", "experiment 1 --robot sim, real-time factor in the episode (median)",
                rtf("sim", False), "x real time"),
            Row("ros", "experiment 1 --robot ros, real-time factor in the episode",
                rtf("ros", False), "x real time", ">= 15", rtf("ros", False) / rtf("sim", False),
                rtf("ros", False) >= 15),  # issue 25's goal
            Row("ros", "experiment 1 --robot sim, real-time factor command to exit",
                rtf("sim", True), "x real time"),
            Row("ros", "experiment 1 --robot ros, command to exit (master, node included)",
                rtf("ros", True), "x real time", "", rtf("ros", True) / rtf("sim", True)),
            Row("ros", "cmd_vel -> odom latency p95 (robot time), median over runs", p95, "s",
                f"<= {period:.4f} (one odom period)", p95 / period, p95 <= period),
            Row("ros", "  late control ticks (a period or more), median", late * 100, "% ticks"),
            Row("ros", "experiment 1's run.bag", bag_mb, "MB")]
    same = 0
    for (experiment, seed, kind), (summary, _) in sorted(runs.items()):
        if kind != "ros":
            continue
        sim = runs[experiment, seed, "sim"][0]
        alike = event_kinds(summary) == event_kinds(sim)
        same += alike
        reached = [e["decision"] for e in summary.events if e["kind"] == "reached"]
        sensed = (summary.sensed_reached or {}).get("decision")
        rows.append(Row(
            "ros", f"{experiment} seed {seed}: {summary.status} in {summary.decisions} "
                   f"decisions (sim {sim.status} in {sim.decisions}); events "
                   f"{'as' if alike else 'NOT as'} sim; sensed end at decision {sensed} "
                   f"(truth {reached[0] if reached else None}); robot time ros / sim",
            summary.robot_time_s / sim.robot_time_s, "x", "reached", None,
            summary.reached))
    rows.append(Row("ros", "runs over ROS with the event sequence of --robot sim", same,
                    f"of {len(seeds) * 2}", "all", None, same == len(seeds) * 2))
    both = ("experiment1", "experiment2")
    exact = sum(operators[key] == operators[key[0], key[1], "sim"]
                and event_kinds(runs[key][0]) == event_kinds(runs[key[0], key[1], "sim"][0])
                for key in runs if key[2] == "lockstep")
    rows += [Row("ros", "lockstep runs with the decisions and events of --robot sim", exact,
                 f"of {len(seeds) * 2}", "all", None, exact == len(seeds) * 2),
             Row("ros", "lockstep, real-time factor in the episode (median, experiments 1-2)",
                 rtf("lockstep", False, both), "x real time",
                 ">= 10 and >= 0.7 of --robot sim",
                 rtf("lockstep", False, both) / rtf("sim", False, both),
                 rtf("lockstep", False, both) >= 10
                 and rtf("lockstep", False, both) >= 0.7 * rtf("sim", False, both))]
    return rows


def bench_ros_viewer(pairs: int = 3) -> list[Row]:
    """Experiment 1 over ROS, free-running (no --real-time-factor), with and without an
    outside subscriber to the camera (`rostopic hz /stereo/left/image_raw` on the run's
    master, as rviz or image_view would be), alternated: the median real-time factor in
    the episode of each, their ratio, and the frames per wall second the viewer got."""
    import statistics
    import tempfile

    factors: dict[bool, list[float]] = {False: [], True: []}
    viewer_fps: list[float] = []
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(pairs):
            for watched in (False, True) if i % 2 == 0 else (True, False):
                out = Path(tmp) / f"{i}-{watched}"
                if watched:
                    fps = _run_watched(out)
                else:
                    run_scenario("experiment1", str(out), "--no-mcap", "--robot", "ros")
                    fps = None
                summary = read_summary(out)
                factors[watched].append(summary.robot_time_s / summary.wall_time_s)
                if fps is not None:
                    viewer_fps.append(fps)
    free, watched = (statistics.median(factors[k]) for k in (False, True))
    return [Row("ros-viewer", "experiment 1 --robot ros free-running, real-time factor in "
                "the episode (median)", free, "x real time", ">= 15", None, free >= 15),
            Row("ros-viewer", "  the same with `rostopic hz` on the camera", watched,
                "x real time", ">= 0.8 of free", watched / free, watched / free >= 0.8),
            Row("ros-viewer", "  frames the viewer got (median of its last average)",
                statistics.median(viewer_fps) if viewer_fps else 0.0, "per wall s")]


def bench_ros_loaded(runs: int = 2, burners: int = 2) -> list[Row]:
    """Experiment 1 over ROS, free-running, with `burners` CPU-burning processes beside
    it (started and stopped by their pids): how many of the /odom messages the node's
    ticks published the server heard, so wrote to the bag (the node counts them), and
    whether it still reached."""
    import sys
    import tempfile

    burning = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
               for _ in range(burners)]
    try:
        with tempfile.TemporaryDirectory() as tmp:
            summaries = []
            for i in range(runs):
                out = Path(tmp) / str(i)
                run_scenario("experiment1", str(out), "--no-mcap", "--robot", "ros",
                              check=False)
                summaries.append(read_summary(out))
    finally:
        for process in burning:
            process.kill()
            process.wait()
    odom = [summary.ros_timing["odom"] for summary in summaries]
    published = sum(o["published"] or 0 for o in odom)
    heard = sum(o["heard"] for o in odom)
    reached = sum(summary.reached for summary in summaries)
    return [Row("ros-loaded", f"experiment 1 --robot ros beside {burners} CPU burners: /odom "
                "heard (in the bag) of those the node published", heard, f"of {published}",
                "all", None, heard == published),
            Row("ros-loaded", "  runs reached", reached, f"of {runs}", "", None)]


def bench_ros_attached(seeds: tuple[int, ...] = (1, 2, 3, 4, 5),
                       scenarios: tuple[str, ...] = ("open_space", "experiment1",
                                                     "experiment2")) -> list[Row]:
    """What a real Q.bo gets: for each scenario and seed, a master of its own and `qbo
    sim-node` on it with the real driver's profile (silent sonars without an echo), its
    time running at 1x as a robot's, then `qbo run --robot ros --no-ros-sim` attached to
    it (no ground truth: the episode ends by what the robot senses; experiment 2's
    obstacle is asked of the room's operator, which the node is).  Each run's status and
    decisions against `--robot sim`'s on the same world."""
    import sys
    import tempfile

    from server.ros.client.session import Process, free_port, master_answers

    rows, reached = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in scenarios:
            for seed in seeds:
                out = Path(tmp) / f"{scenario}-{seed}"
                run_scenario(scenario, str(out) + "-sim", "--no-mcap", "--seed", str(seed),
                              check=False)
                sim = read_summary(Path(str(out) + "-sim"))
                port = free_port()
                env = {**os.environ, "ROS_MASTER_URI": f"http://127.0.0.1:{port}/",
                       "ROS_IP": "127.0.0.1", "ROS_HOME": str(Path(tmp) / "ros-home")}
                started: list[Process] = []  # stopped by their pids, newest first
                try:
                    started.append(Process(
                        "rosmaster", [sys.executable, "-m", "server.ros.client.master", "--parent",
                                      str(os.getpid()), "--port", str(port)], env,
                        stdout=subprocess.DEVNULL))
                    give_up = time.monotonic() + 30
                    while not master_answers(env["ROS_MASTER_URI"], 0.5):
                        if time.monotonic() > give_up:
                            raise RuntimeError("the bench's ROS master did not come up")
                        time.sleep(0.1)
                    node = Process(
                        "qbo_sim", [sys.executable, "-m", "server.cli", "sim-node", scenario,
                                    "--seed", str(seed), "--parent", str(os.getpid())], env,
                        stdout=subprocess.PIPE, text=True)
                    started.append(node)
                    node.popen.stdout.readline()  # "qbo_sim: ready"
                    subprocess.run([sys.executable, "-m", "server.cli", "run", scenario,
                                    "--seed", str(seed), "--robot", "ros", "--no-ros-sim",
                                    "--no-mcap", "--out", str(out)], env=env,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                                   timeout=900)
                finally:
                    for process in reversed(started):
                        process.stop()
                summary = read_summary(out)
                reached += summary.reached
                rows.append(Row(
                    "ros-attached", f"{scenario} seed {seed}: {summary.status} in "
                    f"{summary.decisions} decisions by what it sensed (sim: "
                    f"{sim.status} in {sim.decisions}), robot time attached / sim",
                    summary.robot_time_s / sim.robot_time_s, "x", "reached", None,
                    summary.reached))
    total = len(seeds) * len(scenarios)
    return [*rows, Row("ros-attached", "attached runs that reached (silent sonars, 1x)",
                       reached, f"of {total}", "all", None, reached == total)]


def _run_watched(out: Path) -> float | None:
    """`qbo run experiment1 --robot ros` with `rostopic hz` on its camera from the moment
    its master answers; the viewer's last reported rate (frames per wall second)."""
    import re
    import sys

    from server.ros.client.session import Process, master_answers

    run = Process("qbo run", [sys.executable, "-m", "server.cli", "run", "experiment1", "--out",
                              str(out), "--no-mcap", "--robot", "ros"], dict(os.environ),
                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    viewer, said = None, out.with_name(out.name + "-rostopic.txt")
    try:
        while viewer is None and run.alive():
            ports = [line[line.index("--port") + 1] for line in command_lines(run.pid)
                     if "server.ros.client.master" in line]
            uri = f"http://127.0.0.1:{ports[0]}/" if ports else None
            if uri and master_answers(uri, 0.5):
                env = {**os.environ, "ROS_MASTER_URI": uri, "ROS_IP": "127.0.0.1",
                       "ROS_HOME": str(out.parent / "ros-home")}
                with said.open("w") as sink:
                    viewer = Process("rostopic hz", ["rostopic", "hz", "--wall-time",
                                                     "/stereo/left/image_raw"], env,
                                     stdout=sink, stderr=subprocess.STDOUT)
            time.sleep(0.05)
        run.popen.wait()
    finally:  # by their pids: SIGTERM, then SIGKILL if one does not end
        for process in (viewer, run):
            if process is not None:
                process.stop()
    rates = re.findall(r"average rate: ([0-9.]+)", said.read_text()) if said.exists() else []
    return float(rates[-1]) if rates else None
