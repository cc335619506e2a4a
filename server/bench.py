"""`qbo bench`: every benchmark of the project, printed as one table and saved as JSON.

Each part returns rows of (what, value, unit, goal, ratio to a ceiling measured in the
same run).  Numbers come from this run on this machine, never from a constant.
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path

from server.actions.executor import SensorBlock, Sighting
from server.machine import describe_machine
from server.wire.decision_client import REPO, run_pyswip, run_swipl
from server.wire.replay import ReplayExecutor
from server.wire.serving import EpisodeThread
from sim.files import write_atomically
from sim.quiet import silenced

PINGPONG_PL = REPO / "prolog" / "pingpong.pl"


@dataclass
class Row:
    part: str
    what: str
    value: float
    unit: str
    goal: str = ""
    ratio: float | None = None  # value / ceiling measured in the same run
    met: bool | None = None


# Fig. 4's first block, and a look that alternates so that both branches of
# decide_action/6 run
BENCH_BLOCK = SensorBlock(-0.56674860676, 0.421715378761, 0.365578144789, False)
BENCH_LOOKS = (Sighting(False), Sighting(True, -18.9268259345))


def _decision_cycles_per_s(run_client: Callable[[str, int], None], cycles: int) -> float:
    """`cycles` decisions of decide.pl against a replay whose actions take no time."""
    executor = ReplayExecutor([BENCH_BLOCK], BENCH_LOOKS, cycle=True)
    with EpisodeThread([executor], max_decisions=cycles, join_timeout_s=60) as served, \
            silenced(1):
        run_client(*served.address)  # decide.pl logs six lines a cycle (swipl inherits)
    return cycles / (executor.finished_s - executor.first_sensed_s)


def _pingpong_round_trips_per_s(round_trips: int) -> float:
    """A bare line-for-line echo between swipl and Python: the ceiling."""
    with socket.socket() as listening:
        listening.bind(("127.0.0.1", 0))
        listening.listen(1)
        host, port = listening.getsockname()
        child = subprocess.Popen(["swipl", "-q", "-g", f"pingpong('{host}', {port})",
                                  "-t", "halt", str(PINGPONG_PL)])
        conn, _ = listening.accept()
        with conn:
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            reader = conn.makefile("rb")
            started = time.perf_counter()
            for _ in range(round_trips):
                conn.sendall(b"ping\n")
                reader.readline()
            elapsed = time.perf_counter() - started
            reader.close()
        child.wait(30)
    return round_trips / elapsed


def bench_protocol(cycles: int = 20000) -> list[Row]:
    """Decision cycles per second (block, looking_Qbo, reply, operator) vs ping-pong."""
    ceiling = _pingpong_round_trips_per_s(2 * cycles) / 2  # a cycle is two round trips
    rows = [Row("protocol", "ping-pong ceiling (2 round trips)", ceiling, "cycles/s")]
    for name, client in (("swipl", run_swipl), ("pyswip", run_pyswip)):
        rate = _decision_cycles_per_s(client, cycles)
        rows.append(Row("protocol", f"decide.pl via {name}", rate, "cycles/s",
                        ">= 10000 and >= 0.5 of ceiling", rate / ceiling,
                        rate >= 10000 and rate / ceiling >= 0.5))
    return rows


def _physics_steps_per_s(scenario, seconds: float) -> float:
    from sim.disturbances import Disturbances
    from sim.qbo import SimQbo
    from sim.world import World

    world = World(scenario)
    robot = SimQbo(world, scenario.robot, Disturbances(scenario.seed, scenario.noise_scale))
    robot.set_base_velocity(0.2, 0.3)
    ticks = round(seconds / robot.control_period_s)
    started = time.perf_counter()
    for _ in range(ticks):
        robot.tick()  # physics steps plus odometry, contact and path bookkeeping
    elapsed = time.perf_counter() - started
    world.close()
    return ticks * robot.steps_per_tick / elapsed


def bench_body() -> list[Row]:
    """Physics steps/s and real-time factor in experiment 1's world; camera ms per image."""
    from dataclasses import replace

    from sim.disturbances import Disturbances
    from sim.qbo import SimQbo
    from sim.scenario import load_scenario
    from sim.world import PHYSICS_STEP_S, World

    scenario = load_scenario("experiment1")
    empty = replace(scenario, obstacles=(), distractors=())
    rate = _physics_steps_per_s(scenario, 60.0)
    ceiling = _physics_steps_per_s(empty, 60.0)
    rtf = rate * PHYSICS_STEP_S
    rows = [Row("body", "physics, robot alone on the floor", ceiling, "steps/s"),
            Row("body", "physics, experiment 1 world", rate, "steps/s", "", rate / ceiling),
            Row("body", "real-time factor, experiment 1", rtf, "x real time", ">= 30",
                None, rtf >= 30)]
    world = World(scenario)
    robot = SimQbo(world, scenario.robot, Disturbances(scenario.seed, scenario.noise_scale))
    view, projection = robot.eye_matrices()
    for width, height, goal in ((160, 120, 5.0), (320, 240, None)):
        started = time.perf_counter()
        for _ in range(50):
            world.render(view, projection, width, height)
        ms = (time.perf_counter() - started) / 50 * 1000
        rows.append(Row("body", f"camera image {width}x{height}", ms, "ms/image",
                        f"<= {goal}" if goal else "", None, ms <= goal if goal else None))
    world.close()
    return rows


def bench_eye() -> list[Row]:
    """Recogniser ms per 320x240 image, for one class and for all, next to one bare HOG
    pass over the whole gray image (what a sliding-window eye does at least once)."""
    import cv2

    from classifier.dataset import load_image, load_manifest
    from classifier.recognizer import load_or_train

    samples = load_manifest("test")[::3]
    images = [load_image(s) for s in samples]
    whole = cv2.HOGDescriptor((320, 240), (8, 8), (4, 4), (4, 4), 9)
    started = time.perf_counter()
    for image in images:
        whole.compute(cv2.cvtColor(image, cv2.COLOR_RGB2GRAY))
    ceiling = (time.perf_counter() - started) / len(images) * 1000
    rows = [Row("eye", "HOG blocks of one gray 320x240 (reference)", ceiling, "ms/image")]
    for method in ("svm", "opencv-svm"):
        recognizer = load_or_train(method)
        started = time.perf_counter()
        for sample, image in zip(samples, images, strict=True):
            recognizer.detect(image, sample.cls)
        one = (time.perf_counter() - started) / len(images) * 1000
        started = time.perf_counter()
        for image in images:
            recognizer.detect_all(image)
        every = (time.perf_counter() - started) / len(images) * 1000
        rows += [Row("eye", f"recogniser {method}, one class", one, "ms/image", "<= 2",
                     one / ceiling, one <= 2),
                 Row("eye", f"recogniser {method}, all {len(recognizer.classes) - 1} classes",
                     every, "ms/image", "<= 3", every / ceiling, every <= 3)]
    return rows


def bench_experiment() -> list[Row]:
    """`qbo run experiment1` from the command to exit: wall time, real-time factor, split."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        wall, _ = _run_scenario("experiment1", tmp)
        summary = json.loads((Path(tmp) / "summary.json").read_text())
    rtf = summary["sim_time_s"] / wall
    rows = [Row("experiment", "make run-experiment1, command to exit", wall, "s wall", "<= 15",
                None, wall <= 15),
            Row("experiment", "real-time factor, command to exit", rtf, "x real time", ">= 20",
                None, rtf >= 20),
            Row("experiment", "start-up and pictures (outside the episode)",
                wall - summary["wall_time_s"], "s wall")]
    rows += [Row("experiment", f"  in the episode: {name.replace('_', ' ')}", seconds, "s wall",
                 "", seconds / summary["wall_time_s"])
             for name, seconds in summary["wall_time_split_s"].items()]
    return rows


def _run_scenario(scenario: str, out: str, *options: str, check: bool = True) \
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


def bench_mcap(pairs: int = 6) -> list[Row]:
    """What episode.mcap costs `make run-experiment1`: runs with and without it,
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
                seconds, cpu_seconds = _run_scenario("experiment1", out, *kinds[kind])
                wall[kind].append(seconds)
                cpu[kind].append(cpu_seconds)
                if kind == "with":
                    summary = json.loads((Path(out) / "summary.json").read_text())
                    recording.append(summary["wall_time_split_s"]["recording"]
                                     / summary["wall_time_s"])
        size_mb = (Path(tmp) / "with0" / "episode.mcap").stat().st_size / 1e6
    without, with_mcap = (min(wall[k]) for k in kinds)
    cpu_without, cpu_with = (min(cpu[k]) for k in kinds)
    ratio = with_mcap / without
    return [Row("mcap", f"run-experiment1 without the file, best of {pairs}", without,
                "s wall"),
            Row("mcap", f"run-experiment1 with episode.mcap, best of {pairs}", with_mcap,
                "s wall", "<= 1.10 x without", ratio, ratio <= 1.10),
            Row("mcap", "  CPU time with / without, best of each", cpu_with, "s CPU", "",
                cpu_with / cpu_without),
            Row("mcap", "  the recorder's own time in the episode",
                statistics.median(recording) * 100, "% episode"),
            Row("mcap", "experiment 1's episode.mcap", size_mb, "MB", "<= 2", None,
                size_mb <= 2)]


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
                    wall, _ = _run_scenario(experiment, out, "--seed", str(seed),
                                            *kinds[kind], check=False)
                    summary = json.loads((Path(out) / "summary.json").read_text())
                    runs[experiment, seed, kind] = (summary, wall)
                    operators[experiment, seed, kind] = [
                        json.loads(line)["operator"]
                        for line in (Path(out) / "trace.jsonl").read_text().splitlines()]
        bag_mb = (Path(tmp) / f"experiment1-{seeds[0]}-ros" / "episode.bag").stat().st_size / 1e6

    def rtf(kind: str, whole: bool, experiments=("experiment1",)) -> float:
        return statistics.median(
            summary["sim_time_s"] / (wall if whole else summary["wall_time_s"])
            for (experiment, _, k), (summary, wall) in runs.items()
            if experiment in experiments and k == kind)

    timings = [summary["ros_timing"] for (_, _, kind), (summary, _) in runs.items()
               if kind == "ros"]
    p95 = statistics.median(t["cmd_vel_to_odom_s"]["p95"] for t in timings)
    period = timings[0]["odom_period_s"]
    late = statistics.median(t["late_ticks"] / t["ticks"] for t in timings)
    rows = [Row("ros", "experiment 1 --robot sim, real-time factor in the episode (median)",
                rtf("sim", False), "x real time"),
            Row("ros", "experiment 1 --robot ros, real-time factor in the episode",
                rtf("ros", False), "x real time", ">= 10", rtf("ros", False) / rtf("sim", False),
                rtf("ros", False) >= 10),
            Row("ros", "experiment 1 --robot sim, real-time factor command to exit",
                rtf("sim", True), "x real time"),
            Row("ros", "experiment 1 --robot ros, command to exit (master, node included)",
                rtf("ros", True), "x real time", "", rtf("ros", True) / rtf("sim", True)),
            Row("ros", "cmd_vel -> odom latency p95 (robot time), median over runs", p95, "s",
                f"<= {period:.4f} (one odom period)", p95 / period, p95 <= period),
            Row("ros", "  late control ticks (a period or more), median", late * 100, "% ticks"),
            Row("ros", "experiment 1's episode.bag", bag_mb, "MB")]
    same = 0
    for (experiment, seed, kind), (summary, _) in sorted(runs.items()):
        if kind != "ros":
            continue
        sim = runs[experiment, seed, "sim"][0]
        alike = _kinds(summary) == _kinds(sim)
        same += alike
        reached = [e["decision"] for e in summary["events"] if e["kind"] == "reached"]
        sensed = (summary["sensed_reached"] or {}).get("decision")
        rows.append(Row(
            "ros", f"{experiment} seed {seed}: {summary['status']} in {summary['decisions']} "
                   f"decisions (sim {sim['status']} in {sim['decisions']}); events "
                   f"{'as' if alike else 'NOT as'} sim; sensed end at decision {sensed} "
                   f"(truth {reached[0] if reached else None}); robot time ros / sim",
            summary["sim_time_s"] / sim["sim_time_s"], "x", "reached", None,
            summary["reached"]))
    rows.append(Row("ros", "runs over ROS with the event sequence of --robot sim", same,
                    f"of {len(seeds) * 2}", "all", None, same == len(seeds) * 2))
    both = ("experiment1", "experiment2")
    exact = sum(operators[key] == operators[key[0], key[1], "sim"]
                and _kinds(runs[key][0]) == _kinds(runs[key[0], key[1], "sim"][0])
                for key in runs if key[2] == "lockstep")
    rows += [Row("ros", "lockstep runs with the decisions and events of --robot sim", exact,
                 f"of {len(seeds) * 2}", "all", None, exact == len(seeds) * 2),
             Row("ros", "lockstep, real-time factor in the episode (median, experiments 1-2)",
                 rtf("lockstep", False, both), "x real time", ">= 10",
                 rtf("lockstep", False, both) / rtf("sim", False, both),
                 rtf("lockstep", False, both) >= 10)]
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
                    _run_scenario("experiment1", str(out), "--no-mcap", "--robot", "ros")
                    fps = None
                summary = json.loads((out / "summary.json").read_text())
                factors[watched].append(summary["sim_time_s"] / summary["wall_time_s"])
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
                _run_scenario("experiment1", str(out), "--no-mcap", "--robot", "ros",
                              check=False)
                summaries.append(json.loads((out / "summary.json").read_text()))
    finally:
        for process in burning:
            process.kill()
            process.wait()
    odom = [summary["ros_timing"]["odom"] for summary in summaries]
    published = sum(o["published"] or 0 for o in odom)
    heard = sum(o["heard"] for o in odom)
    reached = sum(summary["reached"] for summary in summaries)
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
    it (no ground truth: the episode ends by what the robot senses).  Each run's status
    and decisions against `--robot sim`'s on the same world."""
    import sys
    import tempfile

    from server.ros.session import Process, free_port, master_answers

    rows, reached = [], 0
    with tempfile.TemporaryDirectory() as tmp:
        for scenario in scenarios:
            for seed in seeds:
                out = Path(tmp) / f"{scenario}-{seed}"
                _run_scenario(scenario, str(out) + "-sim", "--no-mcap", "--seed", str(seed),
                              check=False)
                sim = json.loads((Path(str(out) + "-sim") / "summary.json").read_text())
                port = free_port()
                env = {**os.environ, "ROS_MASTER_URI": f"http://127.0.0.1:{port}/",
                       "ROS_IP": "127.0.0.1", "ROS_HOME": str(Path(tmp) / "ros-home")}
                started: list[Process] = []  # stopped by their pids, newest first
                try:
                    started.append(Process(
                        "rosmaster", [sys.executable, "-m", "server.ros.master", "--parent",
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
                summary = json.loads((out / "summary.json").read_text())
                reached += summary["reached"]
                rows.append(Row(
                    "ros-attached", f"{scenario} seed {seed}: {summary['status']} in "
                    f"{summary['decisions']} decisions by what it sensed (sim: "
                    f"{sim['status']} in {sim['decisions']}), robot time attached / sim",
                    summary["sim_time_s"] / sim["sim_time_s"], "x", "reached", None,
                    summary["reached"]))
    total = len(seeds) * len(scenarios)
    return [*rows, Row("ros-attached", "attached runs that reached (silent sonars, 1x)",
                       reached, f"of {total}", "all", None, reached == total)]


def _run_watched(out: Path) -> float | None:
    """`qbo run experiment1 --robot ros` with `rostopic hz` on its camera from the moment
    its master answers; the viewer's last reported rate (frames per wall second)."""
    import re
    import sys

    from server.ros.session import Process, master_answers

    run = Process("qbo run", [sys.executable, "-m", "server.cli", "run", "experiment1", "--out",
                              str(out), "--no-mcap", "--robot", "ros"], dict(os.environ),
                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    viewer, said = None, out.with_name(out.name + "-rostopic.txt")
    try:
        while viewer is None and run.alive():
            ports = [line[line.index("--port") + 1] for line in _command_lines(run.pid)
                     if "server.ros.master" in line]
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


def _command_lines(pid: int) -> list[list[str]]:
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


def _kinds(summary: dict) -> list[str]:
    return [event["kind"] for event in summary["events"]]


class LineClient:
    """A bare protocol client for measurements and tests: the socket and its line
    reader, closed together (the reader keeps the connection open after the socket
    alone is closed, and the server would never see the client leave)."""

    def __init__(self, address: tuple[str, int]):
        self.conn = socket.create_connection(address, timeout=30)
        self.reader = self.conn.makefile("rb")

    def lines(self, n: int) -> list[bytes]:
        return [self.reader.readline() for _ in range(n)]

    def close(self) -> None:
        self.reader.close()
        self.conn.close()


def _first_block_after(address: tuple[str, int], ended: float) -> float:
    """Seconds from `ended` until a new client gets a sensor block (`busy` is retried)."""
    while True:
        client = LineClient(address)
        first = client.reader.readline()
        client.close()
        if first != b"busy\n":
            return time.perf_counter() - ended


def bench_listener(rounds: int = 4) -> list[Row]:
    """How long the next client waits after an episode ends, for the three ways a
    client leaves: a quick exit, a protocol error, a disconnect in the middle of an
    action (`qbo serve experiment1 --out`, pictures drawn)."""
    import sys
    import tempfile

    waits: dict[str, list[float]] = {"quick exit": [], "protocol error": [],
                                     "disconnect mid-action": []}
    with tempfile.TemporaryDirectory() as tmp:
        server = subprocess.Popen(
            [sys.executable, "-m", "server.cli", "serve", "experiment1", "--port", "0",
             "--out", tmp], stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        try:
            host, port = server.stdout.readline().split()[4].rsplit(":", 1)
            address = (host, int(port))
            _first_block_after(address, time.perf_counter())  # the first world is built
            for _ in range(rounds):
                for kind, leaving in waits.items():
                    client = LineClient(address)
                    while client.reader.readline() == b"busy\n":  # the last probe's episode
                        client.close()
                        client = LineClient(address)
                    client.lines(3)
                    if kind == "protocol error":  # three bad lines: the server closes
                        client.conn.sendall(b"bad\nbad\nbad\n")
                        client.reader.read()
                    elif kind == "disconnect mid-action":
                        client.conn.sendall(b"forward_Qbo(0.0)\n")
                        time.sleep(0.05)
                    client.close()
                    leaving.append(_first_block_after(address, time.perf_counter()))
        finally:
            server.terminate()
            server.wait(60)
    rows = []
    for kind, seconds in waits.items():
        worst = max(seconds)
        rows.append(Row("listener", f"next client's first block, {kind} (worst of {rounds})",
                        worst, "s wall", "<= 0.2", None, worst <= 0.2))
    return rows


def _evaluate_or_stop(jobs_list, out: Path, engine: str = "local") -> dict:
    """An evaluation with 2 workers; Ctrl-C stops the benchmark, not just this evaluation
    (evaluate() turns it into an interrupted record and returns)."""
    from server.evaluation.harness import evaluate

    summary = evaluate(jobs_list, out, jobs=2, pictures=False, progress=None, engine=engine)
    if summary["interrupted"]:
        raise KeyboardInterrupt
    return summary


def bench_evaluation(n: int = 5) -> list[Row]:
    """A short `qbo eval`: paper and paper-python on n worlds per suite, 2 workers."""
    import tempfile

    from server.evaluation.harness import plan_jobs

    jobs_list = plan_jobs(["static", "dynamic"], n, 1, ["paper", "paper-python"], [1.0])
    with tempfile.TemporaryDirectory() as tmp:
        started = time.perf_counter()
        summary = _evaluate_or_stop(jobs_list, Path(tmp))
        wall = time.perf_counter() - started
    rows = []
    for group in summary["table"]:
        if group["method"] == "paper":
            rate = group["success_rate"]
            rows.append(Row("eval", f"paper reaches the target, {group['suite']} (n={n})",
                            100 * rate, "%", ">= 90", None, rate >= 0.9))
    walls = {g["method"]: g["median_wall_s"] for g in summary["table"]
             if g["suite"] == "static"}
    # 4n episodes ran two at a time; a paper episode costs about what a paper-python one does
    per_hundred = 100 * wall / len(jobs_list)
    rows += [
        Row("eval", f"{len(jobs_list)} episodes, 2 workers", wall, "s wall"),
        Row("eval", "projected: 100 episodes of a suite, 2 workers", per_hundred, "s wall",
            "<= 600", None, per_hundred <= 600),
        Row("eval", "paper episode, median (static)", walls["paper"], "s wall", "",
            walls["paper"] / walls["paper-python"]),
        Row("eval", "paper-python episode, median (static)", walls["paper-python"], "s wall"),
        Row("eval", "operators equal, paper vs paper-python",
            summary["paper_vs_paper_python"]["equal"], "worlds",
            f"= {summary['paper_vs_paper_python']['compared']}", None,
            not summary["paper_vs_paper_python"]["different"]),
    ]
    return rows


def _noop(task: int) -> int:
    """A task that does nothing: what is left of its time is the engine's."""
    return task


SCALING_EPISODES = 12  # paper-python, static and dynamic seeds 1-6


def bench_scaling() -> list[Row]:
    """Episodes per second with 1 and 2 workers, per engine, in the steady state (from
    each worker's first episode end to the last end: the engine's start-up and the
    workers' imports are paid once a run, and shown apart); each engine's own cost per
    task (a task that does nothing), as a share of a median episode."""
    import tempfile

    from server.evaluation.cluster import ENGINES, run_tasks
    from server.evaluation.harness import plan_jobs, run_job

    jobs_list = plan_jobs(["static", "dynamic"], SCALING_EPISODES // 2, 1, ["paper-python"],
                          [1.0])
    rows, episode_walls = [], []
    for engine in ENGINES:
        rates = {}
        for workers in (1, 2):
            ends: list[float] = []

            def on_end(_task, end, ends=ends) -> None:
                ends.append(time.perf_counter())
                if end.ok:
                    episode_walls.append(end.value["row"]["wall_time_s"])

            with tempfile.TemporaryDirectory() as tmp:
                started = time.perf_counter()
                run_tasks(engine, [(job, tmp) for job in jobs_list], run_job, jobs=workers,
                          timeout_s=300, on_end=on_end)
            rates[workers] = (len(ends) - workers) / (ends[-1] - ends[workers - 1])
            rows.append(Row("scaling", f"{engine}: {workers} worker(s), steady state",
                            rates[workers], "episodes/s"))
            rows.append(Row("scaling", f"{engine}: {workers} worker(s), start to first end",
                            ends[0] - started, "s wall"))
        speedup = rates[2] / rates[1]
        rows.append(Row("scaling", f"{engine}: 2 workers over 1", speedup, "x", ">= 1.8",
                        None, speedup >= 1.8))
    episode_s = sorted(episode_walls)[len(episode_walls) // 2]
    tasks = 200
    for engine in ENGINES:
        run_tasks(engine, [0], _noop, jobs=1, timeout_s=60, on_end=lambda *_: None)  # warm
        started = time.perf_counter()
        run_tasks(engine, range(tasks), _noop, jobs=1, timeout_s=60, on_end=lambda *_: None)
        per_task = (time.perf_counter() - started) / tasks
        share = 100 * per_task / episode_s
        rows.append(Row("scaling", f"{engine}: {1000 * per_task:.1f} ms a task ({tasks} no-op "
                                   "tasks, start-up incl.)", share, "% of episode", "<= 2",
                        None, share <= 2))
    rows.append(Row("scaling", "paper-python episode, median", episode_s, "s wall"))
    return rows


def bench_suite(n: int = 100) -> list[Row]:
    """A whole `paper` suite (n static worlds) with 2 workers, on each engine in turn."""
    import tempfile

    from server.evaluation.cluster import ENGINES
    from server.evaluation.harness import plan_jobs

    jobs_list = plan_jobs(["static"], n, 1, ["paper"], [1.0])
    rows = []
    for engine in ENGINES:
        with tempfile.TemporaryDirectory() as tmp:
            started = time.perf_counter()
            summary = _evaluate_or_stop(jobs_list, Path(tmp), engine=engine)
            wall = time.perf_counter() - started
        reached = summary["table"][0]["reached"]
        rows.append(Row("suite", f"{engine}: {n} paper episodes, 2 workers ({reached} reached)",
                        wall, "s wall", "<= 300", None, wall <= 300))
    return rows


PARTS: dict[str, Callable[[], list[Row]]] = {
    "protocol": bench_protocol,
    "listener": bench_listener,
    "body": bench_body,
    "eye": bench_eye,
    "experiment": bench_experiment,
    "mcap": bench_mcap,
    "ros": bench_ros,
    "ros-viewer": bench_ros_viewer,
    "ros-loaded": bench_ros_loaded,
    "ros-attached": bench_ros_attached,
    "eval": bench_evaluation,
    "scaling": bench_scaling,
    "suite": bench_suite,
}


def format_table(rows: list[Row]) -> str:
    lines = [f"{'part':<10} {'what':<40} {'value':>12} {'unit':<12} {'ratio':>6}  goal",
             "-" * 100]
    for row in rows:
        ratio = "" if row.ratio is None else f"{row.ratio:.2f}"
        verdict = "" if row.met is None else ("  met" if row.met else "  MISSED")
        lines.append(f"{row.part:<10} {row.what:<40} {row.value:>12.4g} {row.unit:<12} "
                     f"{ratio:>6}  {row.goal}{verdict}")
    return "\n".join(lines)


def run_benchmarks(out: Path, parts: list[str] | None = None) -> int:
    """Run the named parts (all by default), print the table, write `out` as JSON."""
    machine = describe_machine()
    print("machine: " + ", ".join(f"{k} {v}" for k, v in machine.items()), flush=True)
    rows: list[Row] = []
    for name in parts or list(PARTS):
        part_rows = PARTS[name]()
        print(format_table(part_rows).split("\n", 2)[-1], flush=True)
        rows += part_rows
    print()
    print(format_table(rows))
    command = "qbo bench" + (f" --part {' '.join(parts)}" if parts else "")
    record = {"command": command, "date": datetime.now(UTC).isoformat(timespec="seconds"),
              "machine": machine, "rows": [asdict(row) for row in rows]}
    write_atomically(out, json.dumps(record, indent=2) + "\n")
    print(f"\nwritten: {out}")
    return 0
