"""Missions (docs/reference/protocol.md, Missions): several goals in one world, one connection each.

The loader's mission keys and their rejections; a whole mission by beliefs.pl with its
record (a row per goal, one transcript per goal, odometry continuous from goal to
goal, `home` answered false without a look, run.mcap across the goals); decide.pl
unchanged on the same mission; a goal that ends unreached ends the mission and the
next connection finds a fresh world; the mission suite of `qbo eval`.
"""

import json
import socket
import subprocess
import sys
import time

import pytest

from server.evaluation.goals import goal_success
from server.evaluation.harness import EvalOptions, evaluate, plan_jobs
from sim.generator import random_scenario
from sim.scenario import ScenarioError
from sim.scenario_file import dump_scenario, load_scenario, parse_scenario
from tests.support.mcap_files import read_mcap
from tests.support.paths import REPO

MISSION = """
name = "m"
goals = ["red", "blue", "home"]
[robot]
x = 0.0
y = 0.0
[[targets]]
name = "red"
x = 2.0
y = 0.0
[[targets]]
name = "blue"
x = 2.0
y = -2.0
"""


def test_a_mission_file_loads_and_dumps_back():
    scenario = parse_scenario(MISSION, "m.toml")
    assert scenario.goals == ("red", "blue", "home")
    assert scenario.is_mission
    assert scenario.goal_position("blue") == (2.0, -2.0)
    assert scenario.goal_position("home") == (0.0, 0.0)
    assert parse_scenario(dump_scenario(scenario)) == scenario
    single = load_scenario("experiment1")
    assert single.goals == ("red",) and not single.is_mission


@pytest.mark.parametrize("old, new, key, reason", [
    ('goals = ["red", "blue", "home"]', 'goals = ["red", "green"]', "goals[1]",
     "unknown goal 'green' (known: red, blue, home)"),
    ('goals = ["red", "blue", "home"]', 'goals = ["home", "red"]', "goals[0]",
     "home cannot be its first goal"),
    ('goals = ["red", "blue", "home"]', 'goals = ["red", "red"]', "goals[1]",
     "twice in a row"),
    ('goals = ["red", "blue", "home"]', "goals = []", "goals", "non-empty list"),
    ('name = "blue"', 'name = "red"', "targets[1].name", "duplicate target name 'red'"),
    ('name = "blue"', 'name = "purple"', "targets[1].name",
     "must be one of red, blue, green, not 'purple'"),
    ("y = -2.0", "y = 0.1", "targets[1]", "overlaps targets[0]"),
    ("[robot]", "[target]\nx = 1.0\ny = 1.0\n[robot]", "targets", "not both"),
])
def test_bad_mission_files_name_file_key_and_reason(old, new, key, reason):
    assert old in MISSION
    with pytest.raises(ScenarioError) as caught:
        parse_scenario(MISSION.replace(old, new, 1), "bad.toml")
    assert (caught.value.source, caught.value.key) == ("bad.toml", key), str(caught.value)
    assert reason in caught.value.reason, str(caught.value)


def _run(tmp_path, *args) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "server.cli", "run", *args, "--out",
                           str(tmp_path)], capture_output=True, text=True, timeout=600)


def _run_without_pictures(tmp_path, *args) -> subprocess.CompletedProcess:
    """Where a test reads the transcripts and summary only (the beliefs run's pictures
    are checked above)."""
    return _run(tmp_path, *args, "--no-pictures")


@pytest.fixture(scope="module")
def beliefs_mission(tmp_path_factory):
    out = tmp_path_factory.mktemp("mission1")
    done = _run(out, "mission1", "--program", "prolog/beliefs.pl")
    return out, done


@pytest.mark.slow
def test_beliefs_completes_mission1_with_a_row_per_goal(beliefs_mission):
    out, done = beliefs_mission
    summary = json.loads((out / "summary.json").read_text())
    assert done.returncode == 0, done.stdout[-3000:] + done.stderr[-2000:]
    assert summary["mission"] and summary["status"] == "reached", summary["per_goal"]
    assert [row["goal"] for row in summary["per_goal"]] == ["red", "blue", "home"]
    assert all(row["reached"] for row in summary["per_goal"])
    assert summary["decisions"] == sum(row["decisions"] for row in summary["per_goal"])
    for name in ("transcript-1-red.txt", "transcript-2-blue.txt", "transcript-3-home.txt",
                 "trace.jsonl", "trajectory.png", "figure.png", "run.mcap", "log.txt"):
        assert (out / name).is_file(), name
    kinds = [(e["goal"], e["kind"]) for e in summary["events"]]
    assert ("blue", "goal_started") in kinds and ("home", "reached") in kinds, kinds
    assert "goals red reached, blue reached, home reached" in done.stdout


def _blocks(path) -> list[tuple[float, float, float]]:
    """Every sensor block the server sent in a transcript: (heading, x, y)."""
    sent = [line.split("\t")[3] for line in path.read_text().splitlines()
            if line.split("\t")[2] == "server"]
    blocks, i = [], 0
    while i + 3 < len(sent):
        try:
            heading, x, y = (float(v) for v in sent[i:i + 3])
        except ValueError:  # a looking_Qbo answer: true/false and a direction
            i += 2
            continue
        if sent[i + 3] in ("0", "1"):
            blocks.append((heading, x, y))
            i += 4
        else:
            i += 2
    return blocks


@pytest.mark.slow
def test_odometry_runs_on_from_goal_to_goal(beliefs_mission):
    """A later goal's first sensor block is where the robot stood when the goal before it
    ended (the trace's last odometry of that goal): not zeroed."""
    out, _ = beliefs_mission
    trace = [json.loads(line) for line in (out / "trace.jsonl").read_text().splitlines()]
    for before, name in (("red", "transcript-2-blue.txt"), ("blue", "transcript-3-home.txt")):
        last = [r for r in trace if r["goal"] == before][-1]["odometry"]
        first = _blocks(out / name)[0]
        assert first == pytest.approx((last["heading_deg"], last["x_m"], last["y_m"]),
                                      abs=1e-9), (before, first, last)
        assert abs(first[1]) + abs(first[2]) > 0.5


@pytest.mark.slow
def test_home_is_not_looked_at(beliefs_mission):
    """beliefs.pl does not ask; and the decision log says it heads home by odometry."""
    out, _ = beliefs_mission
    home = (out / "transcript-3-home.txt").read_text()
    assert "looking_Qbo" not in home
    log = (out / "log.txt").read_text()
    assert "belief: odometry drift" in log and "toward home" in log


@pytest.mark.slow
def test_the_mission_file_holds_every_goal(beliefs_mission):
    out, _ = beliefs_mission
    summary = json.loads((out / "summary.json").read_text())
    _, messages = read_mcap(out / "run.mcap")
    trace = [json.loads(line) for line in (out / "trace.jsonl").read_text().splitlines()]
    assert [record for _, record in messages["/decision"]] == trace
    assert [r["goal"] for r in trace][-1] == "home"
    decided = [log.message for _, log in messages["/log"] if log.name == "decision"]
    assert any(message.startswith("decision 1 (blue):") for message in decided), decided
    assert messages["/tf"][-1][0] == round(summary["sim_time_s"] * 1e9)


@pytest.mark.slow
def test_decide_pl_runs_a_mission_unchanged_and_home_is_answered_false(tmp_path):
    """The paper's program, top/2 once per goal: it reaches the targets; toward home every
    look is answered `false`, `0.0` (there is no visual home) and it has nothing else to
    go by: whatever happens is recorded, a row per goal.  mission1 with 30 decisions a goal
    (its own 150 are there for beliefs.pl): red and blue take about 10 each, and what the
    program does toward home does not change with the budget, only how long it wanders."""
    mission = (REPO / "data" / "scenarios" / "mission1.toml").read_text()
    short = tmp_path / "mission1.toml"
    short.write_text(mission.replace("max_decisions = 150", "max_decisions = 30"))
    done = _run_without_pictures(tmp_path, str(short))
    summary = json.loads((tmp_path / "summary.json").read_text())
    rows = summary["per_goal"]
    assert [r["goal"] for r in rows][:2] == ["red", "blue"], done.stdout[-2000:]
    assert rows[0]["reached"] and rows[1]["reached"], rows
    home = (tmp_path / "transcript-3-home.txt").read_text().splitlines()
    answers = [home[i + 1:i + 3] for i, line in enumerate(home) if line.endswith("\tlooking_Qbo")]
    assert answers, "decide.pl looks every turn"
    assert all([a.split("\t")[3] for a in pair] == ["false", "0.0"] for pair in answers)
    assert done.returncode == (0 if summary["reached"] else 1)


def _say(sock_file, line: str) -> None:
    sock_file.write(line + "\n")
    sock_file.flush()


def _block(sock_file) -> list[str]:
    return [sock_file.readline().strip() for _ in range(4)]


def _connect(host: str, port: int):
    """A connection and its first sensor block; `busy` (the server still finishing the
    episode before) is retried, as prolog/qbo_wire.pl does."""
    for _ in range(50):
        sock = socket.create_connection((host, port), timeout=30)
        file = sock.makefile("rw")
        first = file.readline().strip()
        if first != "busy":
            return sock, file, [first] + [file.readline().strip() for _ in range(3)]
        file.close()
        sock.close()
        time.sleep(0.2)
    raise AssertionError(f"the server at {host}:{port} stayed busy")


@pytest.mark.slow
def test_a_goal_not_reached_ends_the_mission_and_the_next_connection_starts_afresh(tmp_path):
    scenario = parse_scenario(MISSION + "\n[limits]\nmax_decisions = 2\n", "short.toml")
    path = tmp_path / "short.toml"
    path.write_text(dump_scenario(scenario))
    server = subprocess.Popen([sys.executable, "-m", "server.cli", "serve", str(path),
                               "--port", "0", "--runs", "2", "--out", str(tmp_path / "rec"),
                               "--no-mcap", "--no-pictures"], stdout=subprocess.PIPE,
                              text=True)
    try:
        line = server.stdout.readline()
        host, port = line.split()[4].rsplit(":", 1)
        for mission in (1, 2):
            sock, file, first = _connect(host, int(port))
            assert first[:3] == ["0.0", "0.0", "0.0"], (mission, first)  # a fresh world
            _say(file, "forward_Qbo(10.0)")
            _block(file)
            _say(file, "forward_Qbo(10.0)")
            _block(file)
            assert file.readline() == ""  # the budget ended the goal: closed
            file.close()
            sock.close()
        assert server.wait(60) == 0
        output = server.stdout.read()
    finally:
        if server.poll() is None:
            server.kill()
            server.wait()
    assert "run 1 goal 1 (red): budget_exhausted" in output, output
    assert "run 2 goal 1 (red): budget_exhausted" in output, output
    summary = json.loads((tmp_path / "rec" / "run1" / "summary.json").read_text())
    assert summary["status"] == "budget_exhausted"
    assert [r["goal"] for r in summary["per_goal"]] == ["red"]


def test_the_mission_suite_generates_several_targets_then_home():
    for seed in range(1, 30):
        scenario = random_scenario(seed, "mission")
        assert scenario.goals[-1] == "home" and 3 <= len(scenario.goals) <= 4
        assert len(set(scenario.goals[:-1])) == len(scenario.goals) - 1
        assert len(scenario.obstacles) >= len(scenario.goals) - 1  # one a leg, most often
    assert random_scenario(7, "mission") == random_scenario(7, "mission")


def test_only_the_decision_programs_run_missions():
    with pytest.raises(ValueError, match="'bug2' does not run the mission suite"):
        plan_jobs(["mission"], 1, 1, ["bug2"], [1.0])


def test_goal_success_counts_reached_tried_and_planned():
    rows = [{"goals": 3, "goal_statuses": "red:reached blue:reached home:budget_exhausted"},
            {"goals": 3, "goal_statuses": "blue:budget_exhausted red:not_tried home:not_tried"}]
    table = goal_success(rows)
    assert table["by_place"]["goal 1"] == {"reached": 1, "tried": 2, "planned": 2,
                                           "success_rate": 0.5}
    assert table["home"] == {"reached": 0, "tried": 1, "planned": 2, "success_rate": 0.0}
    assert table["targets"]["reached"] == 2 and table["targets"]["planned"] == 4


@pytest.mark.slow
def test_a_short_mission_evaluation_records_per_goal_success(tmp_path):
    jobs = plan_jobs(["mission"], 1, 3, ["beliefs"], [1.0])  # seed 3: four goals, 258 s robot time
    summary = evaluate(jobs, tmp_path, EvalOptions(jobs=1), progress=None)
    row = summary["table"][0]
    assert row["suite"] == "mission" and row["runs"] == 1
    places = row["goal_success"]["by_place"]
    assert list(places) == [f"goal {k}" for k in range(1, len(places) + 1)]
    csv_text = (tmp_path / "results.csv").read_text()
    assert "goal_statuses" in csv_text.splitlines()[0] and "home:" in csv_text
    assert (tmp_path / "goal_success.png").is_file()
    assert (tmp_path / "trajectories_mission.png").is_file()


@pytest.mark.slow
def test_qbo_run_reports_a_mission_cut_short_without_blaming_the_program(tmp_path):
    """A goal out of budget ends the mission; mission/3's next connection is refused,
    which is the mission's end, not the program's failure."""
    path = tmp_path / "short.toml"
    path.write_text(dump_scenario(parse_scenario(MISSION + "\n[limits]\nmax_decisions = 2\n")))
    done = _run_without_pictures(tmp_path / "rec", str(path), "--program",
                                 "prolog/beliefs.pl")
    assert done.returncode == 1, done.stderr
    assert "the decision program failed" not in done.stderr, done.stderr
    assert "budget_exhausted (goals red budget_exhausted)" in done.stdout, done.stdout[-500:]
    summary = json.loads((tmp_path / "rec" / "summary.json").read_text())
    assert summary["goals_reached"] == 0 and len(summary["per_goal"]) == 1
