"""`qbo`: the command line of the project.

    qbo run SCENARIO [--out DIR] [--program FILE.pl] [ROBOT] ...   one whole run
    qbo serve SCENARIO [--port P] [--out DIR] [--live] [ROBOT] ...   the action server
    qbo eval | train | bench | scenarios | sim-node | --version
    ROBOT: --robot sim|ros [--ros-sim | --no-ros-sim] [--lockstep] ...

SCENARIO is a name under data/scenarios/ (experiment1) or a path to a TOML file; each
command's --help has every option (and docs/reference/cli.md, generated from them).
Every error the project names (sim/errors.py) is said here, in one line, with its kind's
exit code: 0 success, 1 the run did not reach its goal (or the robot failed), 2 a usage,
input or set-up error, 130 stopped by SIGINT (Ctrl-C), 143 by SIGTERM; a stopped command
leaves a whole record.
"""

from __future__ import annotations

import argparse
import faulthandler
import os
import signal
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from server import cli_values as values
from server.cli_robot import add_robot_options, add_sim_node_options, sim_node
from server.cli_values import OneLineParser
from server.ros.client.options import RosOptions
from sim.errors import QboError, UsageError
from sim.host.exiting import run_as_process
from sim.host.streams import open_closed_streams
from sim.version import version

if TYPE_CHECKING:
    from sim.host.stopping import Stopping

PROGRAM = values.existing_file(".pl", "decision program", "a Prolog .pl file")
SCENARIO_HELP = "a name under data/scenarios/ (qbo scenarios lists them) or a TOML file"


class _SayVersion(argparse.Action):
    """argparse's "version" action, the version looked up only when asked for (sim/version.py)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS,
                 help="show the program's version number and exit"):
        super().__init__(option_strings, dest, nargs=0, default=default, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"qbo {version()}")  # on stdout, as argparse's own
        parser.exit()


def _stop_on_signals() -> Stopping:
    """SIGINT and SIGTERM stop the command once, never while it writes its record
    (sim/host/stopping.py); it then exits with the Stopping's exit_code."""
    from sim.host.stopping import install
    return install()


def _bench(args: argparse.Namespace) -> int:
    from server.bench import PARTS, run_benchmarks

    unknown = [part for part in args.part or [] if part not in PARTS]
    if unknown:
        raise UsageError(f"unknown part(s) {', '.join(unknown)}; known: {', '.join(PARTS)}")
    stopping = _stop_on_signals()
    try:
        return run_benchmarks(args.out, args.part)
    except KeyboardInterrupt:
        print("qbo bench: stopped; nothing written", file=sys.stderr)
        return stopping.exit_code


def _scenario(args: argparse.Namespace):
    from dataclasses import replace

    from sim.scenario_file import load_scenario

    scenario = load_scenario(args.scenario)
    return scenario if args.seed is None else replace(scenario, seed=args.seed)


def _serve(args: argparse.Namespace) -> int:
    from dataclasses import replace

    from server.serve import ServeOptions, serve
    from server.wire.handshake import Handshake

    # `qbo run` learns the server's address, or why it cannot serve, from the handshake
    handshake = None if args.ready_fd is None else Handshake(args.ready_fd)
    stopping = _stop_on_signals()  # the episode under way ends `interrupted`
    try:
        options = ServeOptions.from_args(args)
        lost = serve(_scenario(args), replace(options, handshake=handshake))
    except QboError as error:
        if handshake is not None and handshake.fail(error):
            return error.exit_code  # said to the `qbo run` that started it, which says it
        raise
    except KeyboardInterrupt:
        print("qbo serve: stopped", file=sys.stderr)
        return stopping.exit_code
    return 1 if lost else 0  # a run lost its robot (its record says how)


def _run(args: argparse.Namespace) -> int:
    from server.run import RunOptions, run
    from server.wire.decision_client import DECIDE_PL, check_program

    scenario = _scenario(args)  # checked here, so that a bad file is exit 2 at once
    try:
        program = check_program(args.program) if args.program else DECIDE_PL
    except UsageError as error:
        raise UsageError(f"--program: {error}") from error
    ros = RosOptions.from_args(args)  # checked here: the server would say it only later
    if args.gui:
        values.display_needed("--gui")
    client = args.client or ("pyswip" if program == DECIDE_PL else "swipl")
    stopping = _stop_on_signals()  # run() passes it on to the server, which ends the record
    try:
        return run(args.scenario, scenario, args.out, RunOptions(
            port=args.port, seed=args.seed, client=client, gui=args.gui, program=program,
            mcap=not args.no_mcap, pictures=not args.no_pictures, ros=ros))
    except KeyboardInterrupt:
        return stopping.exit_code


def _eval(args: argparse.Namespace) -> int:
    from server.evaluation.cluster import check_engine
    from server.evaluation.harness import (
        EvalOptions,
        evaluate,
        format_goal_table,
        format_table,
        plan_jobs,
    )
    from server.evaluation.methods import get_method, method_names
    from server.evaluation.record import check_plan
    from sim.graded import LEVELS, graded_suite

    suites = {"all": ["static", "dynamic"],
              "graded": [graded_suite(level) for level in sorted(set(args.level or LEVELS))]
              }.get(args.suite, [args.suite])
    if args.level and args.suite != "graded":
        raise UsageError("--level selects graded worlds: give it with --suite graded")
    # without --method: every registered method (that runs missions, for the mission
    # suite), or only the --program files
    every = [m for m in method_names() if "mission" not in suites or get_method(m).missions]
    methods = args.method or ([] if args.program or args.policy else every)
    jobs_list = plan_jobs(suites, args.n, args.seed, methods, args.noise or [1.0],
                          programs=args.program, mcap=args.mcap, policies=args.policy)
    check_engine(args.executor, args.address)
    if args.jobs < 1 or args.timeout <= 0:
        raise UsageError("--jobs must be at least 1 and --timeout positive")
    if not args.fresh:
        check_plan(args.out, jobs_list)  # another evaluation there: refused at once
    where = f"the Dask cluster at {args.address}" if args.address else \
        f"{args.jobs} {args.executor} workers"
    print(f"qbo eval: {len(jobs_list)} runs on {where}; record in {args.out}",
          file=sys.stderr)
    stopping = _stop_on_signals()  # the evaluation stops its workers, keeps a consistent record
    summary = evaluate(jobs_list, args.out, EvalOptions(
        jobs=args.jobs, timeout_s=args.timeout, engine=args.executor, address=args.address,
        fresh=args.fresh))
    print(format_table(summary))
    if "mission" in suites:
        print(format_goal_table(summary))
    agreement = summary["paper_vs_paper_python"]
    if agreement["compared"]:
        print(f"paper vs paper-python: equal operators on {agreement['equal']} of "
              f"{agreement['compared']} worlds")
    print(f"{summary['runs']} runs in {summary['wall_time_s']:.0f} s wall; "
          f"record in {args.out}")
    return stopping.exit_code if summary["interrupted"] else 0


def _learn(args: argparse.Namespace) -> int:
    from server.gym.learning import learn

    if args.jobs < 1:
        raise UsageError("--jobs must be at least 1")
    print(f"qbo learn: {args.episodes} episodes of qbo/Decisions-v0 on {args.jobs} "
          f"workers; the model to {args.out}", file=sys.stderr)
    record = learn(args.episodes, args.jobs, args.out)
    print(f"{record['transitions']} transitions, {record['states_visited']} states seen, "
          f"the behaviour reached {record['behaviour_reached']} of {record['episodes']}; "
          f"{record['wall_s']:.0f} s; {args.out} ({record['model_bytes']} bytes)")
    return 0


def _scenarios(_args: argparse.Namespace) -> int:
    from sim.scenario_file import SCENARIO_DIR, load_scenario

    for path in sorted(SCENARIO_DIR.glob("*.toml")):
        scenario = load_scenario(path)
        goals = f" (goals {', '.join(scenario.goals)})" if scenario.is_mission else ""
        print(f"{path.stem:24} {scenario.description or '(no description)'}{goals}")
    return 0


def _train(args: argparse.Namespace) -> int:
    from classifier.evaluate import train_and_report

    train_and_report(tuple(args.method or ("svm", "opencv-svm")), out=args.out)
    return 0


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """`command`: the line's, if known; sim-node's flags (a 4-6 ms import) only for it."""
    parser = OneLineParser(prog="qbo", description=__doc__.split("\n\n")[0])
    parser.add_argument("--version", action=_SayVersion)
    commands = parser.add_subparsers(dest="command", required=True, parser_class=OneLineParser)

    scenarios = commands.add_parser("scenarios", help="list the scenarios qbo run NAME takes",
                                    description="Every scenario under data/scenarios/: its "
                                                "name and what it is.")
    scenarios.set_defaults(handler=_scenarios)

    serve = commands.add_parser("serve", help="the action server: one episode per client")
    serve.add_argument("scenario", type=values.scenario, help=SCENARIO_HELP)
    serve.add_argument("--host", type=values.host, default="127.0.0.1",
                       help="the address to listen on (default 127.0.0.1, loopback)")
    serve.add_argument("--port", type=values.port, default=50001,
                       help="the action server's TCP port (default 50001, 0: a free one)")
    serve.add_argument("--out", type=values.out_dir, default=None,
                       help="where the runs' records go (one run: in it; several: run1/, ...)")
    serve.add_argument("--seed", type=values.seed, default=None,
                       help="override the scenario's seed")
    serve.add_argument("--runs", type=values.count, default=None,
                       help="stop after N runs (a run: a scenario's goals, one episode each)")
    serve.add_argument("--idle-timeout", type=values.positive, default=300.0,
                       help="seconds a silent client is waited for (default 300)")
    serve.add_argument("--allow-remote", action="store_true",
                       help="allow a --host that is not loopback (docs/concepts/protocol.md)")
    serve.add_argument("--gui", action="store_true", help="open the PyBullet window")
    serve.add_argument("--record-program", type=PROGRAM, default=None, metavar="FILE.pl",
                       help="the decision program that will connect (qbo run passes its "
                            "own): named in each run.mcap's metadata and attached")
    serve.add_argument("--ready-fd", type=values.open_fd, default=None, metavar="FD",
                       help="once listening, write one JSON line {\"address\": [host, port], "
                            "\"live\": [host, port] or null} to this inherited file "
                            "descriptor and close it (how qbo run learns the port)")
    serve.add_argument("--no-mcap", action="store_true",
                       help="with --out, do not write run.mcap (docs/tutorials/foxglove.md)")
    serve.add_argument("--no-pictures", action="store_true",
                       help="with --out, do not draw trajectory.png and figure.png (each "
                            "costs a second or two of CPU a run)")
    serve.add_argument("--live", action="store_true",
                       help="stream each run to Foxglove over WebSocket while it runs")
    serve.add_argument("--live-port", type=values.port, default=8765,
                       help="the live view's port on --host (default 8765, 0: a free one)")
    serve.add_argument("--live-speed", type=values.positive, default=None, metavar="FACTOR",
                       help="with --live, hold runs to robot time x FACTOR (default 1; "
                            "not with --robot ros, whose clock is the robot's)")
    add_robot_options(serve)
    serve.set_defaults(handler=_serve)

    run = commands.add_parser("run", help="one run: server and decide.pl; exit 0 if reached")
    run.add_argument("scenario", type=values.scenario, help=SCENARIO_HELP)
    run.add_argument("--out", type=values.out_dir, default=Path("runs/latest"),
                     help="the record's folder (default runs/latest)")
    run.add_argument("--port", type=values.port, default=0,
                     help="the server's port on 127.0.0.1 (default 0: a free one)")
    run.add_argument("--seed", type=values.seed, default=None,
                     help="override the scenario's seed")
    run.add_argument("--client", choices=("pyswip", "swipl"), default=None,
                     help="how the program runs: pyswip (default for decide.pl) or swipl")
    run.add_argument("--program", type=PROGRAM, default=None, metavar="FILE.pl",
                     help="a decision program defining top(+Host, +Port); default "
                          "prolog/decide.pl")
    run.add_argument("--gui", action="store_true", help="open the PyBullet window")
    run.add_argument("--no-mcap", action="store_true", help="do not write run.mcap")
    run.add_argument("--no-pictures", action="store_true",
                     help="do not draw trajectory.png and figure.png")
    add_robot_options(run)
    run.set_defaults(handler=_run)

    train = commands.add_parser("train", help="train the recognisers, report them side by side")
    train.add_argument("--method", nargs="+", action="extend", choices=("svm", "opencv-svm"),
                       metavar="NAME", help="svm and/or opencv-svm (default both)")
    train.add_argument("--out", type=values.out_file, default=Path("runs/recogniser-report.json"),
                       help="the report's JSON file (default runs/recogniser-report.json)")
    train.set_defaults(handler=_train)

    evaluation = commands.add_parser("eval", help="every method on the same random worlds")
    evaluation.add_argument("--suite", choices=("static", "dynamic", "mission", "graded", "all"),
                            default="all", help="all: static and dynamic (missions apart); "
                                                "graded: the levels of --level")
    evaluation.add_argument("--level", type=int, nargs="+", action="extend", metavar="N",
                            choices=range(1, 6),
                            help="graded worlds' levels, 1 (easy) to 5 (default all five)")
    evaluation.add_argument("--n", type=values.count, default=20,
                            help="worlds per suite, a graded level a suite (default 20)")
    evaluation.add_argument("--seed", type=values.seed, default=1, help="first world's seed")
    evaluation.add_argument("--jobs", type=values.count, default=2, help="worker processes")
    # the list flags take one or more values, and may be repeated: --method a b --method c
    evaluation.add_argument("--noise", type=values.non_negative, nargs="+", action="extend",
                            metavar="SCALE",
                            help="disturbance scale(s): 0 ideal, 1 default (default 1)")
    evaluation.add_argument("--method", type=values.name, nargs="+", action="extend",
                            metavar="NAME",
                            help="method(s) to compare; default: all of them (none when "
                                 "--program or --policy is given)")
    evaluation.add_argument("--program", type=PROGRAM, nargs="+",
                            action="extend", metavar="FILE.pl",
                            help="decision program(s) defining top(+Host, +Port), each a "
                                 "method named after its file")
    evaluation.add_argument("--policy", type=values.name, nargs="+", action="extend",
                            metavar="SPEC",
                            help="Gymnasium policies for qbo/Decisions-v0, each a method: "
                                 "a learned model FILE.npz (qbo learn) or module:callable")
    evaluation.add_argument("--out", type=values.out_dir, default=Path("runs/eval"),
                            help="the evaluation's folder (default runs/eval)")
    evaluation.add_argument("--timeout", type=values.positive, default=300.0,
                            help="wall seconds after which a run counts as hung")
    evaluation.add_argument("--executor", choices=("local", "dask"), default="local",
                            help="the engine that schedules the runs: local (a process "
                                 "pool, default) or dask (a cluster: docs/tutorials/cluster.md)")
    evaluation.add_argument("--address", type=values.scheduler, default=None,
                            metavar="tcp://HOST:PORT",
                            help="a running Dask scheduler; default: a local cluster on "
                                 "127.0.0.1 for this run")
    evaluation.add_argument("--fresh", action="store_true",
                            help="start afresh in an --out that holds another evaluation "
                                 "(without it: the same command goes on with the runs not "
                                 "yet done, and another plan is refused)")
    evaluation.add_argument("--mcap", action="store_true",
                            help="also write each run's run.mcap (off: about 0.7 MB "
                                 "a run)")
    evaluation.set_defaults(handler=_eval)

    learning = commands.add_parser(
        "learn", help="train the learned baseline on qbo/Decisions-v0",
        description="Fitted Q iteration over qbo/Decisions-v0's episodes on training "
                    "worlds no evaluation uses (server/gym/learning.py); writes the model "
                    "and its training record (FILE-training.json) beside it.")
    learning.add_argument("--episodes", type=values.count, default=200,
                          help="training episodes (default 200)")
    learning.add_argument("--jobs", type=values.count, default=2, help="worker processes")
    learning.add_argument("--out", type=values.out_file, default=Path("data/models/learned.npz"),
                          help="the model (default data/models/learned.npz)")
    learning.set_defaults(handler=_learn)

    node = commands.add_parser(
        "sim-node", help="the simulated Q.bo as a ROS node on its own, until stopped",
        description="The simulated Q.bo on ROS_MASTER_URI's master, as a robot: its time "
                    "runs (/clock all along, /use_sim_time set), it obeys /cmd_vel and "
                    "/cmd_joints and keeps the last command, and offers stop_base.  ROS "
                    "remappings (cmd_vel:=/qbo/cmd_vel) follow the options.")
    if command in (None, "sim-node"):
        add_sim_node_options(node)
    node.set_defaults(handler=sim_node)

    bench = commands.add_parser("bench", help="run the benchmarks, print a table, save JSON")
    bench.add_argument("--out", type=values.out_file, default=Path("bench.json"),
                       help="the results' JSON file (default bench.json)")
    bench.add_argument("--part", type=values.name, nargs="+", action="extend", metavar="NAME",
                       help="run only these parts; default: all")
    bench.set_defaults(handler=_bench)
    return parser


def main(argv: list[str] | None = None) -> int:
    from sim.host.cores import limit_to_one_core

    stopping = _stop_on_signals()  # first: a Ctrl-C while the modules load is a clean stop
    limit_to_one_core()  # before numpy loads (sim/host/cores.py: why)
    # `kill -USR1 PID`: every thread's stack on stderr, for a run that seems stuck
    faulthandler.register(signal.SIGUSR1, all_threads=True)
    argv = sys.argv[1:] if argv is None else argv
    remaps = [arg for arg in argv if ":=" in arg]  # ROS remappings, for sim-node only
    line = [arg for arg in argv if ":=" not in arg]
    args = build_parser(line[0] if line else None).parse_args(line)  # usage: 2
    try:
        if remaps and args.command != "sim-node":
            raise UsageError(f"{remaps[0]}: ROS remappings are for qbo sim-node")
        return args.handler(args, remaps) if args.command == "sim-node" \
            else args.handler(args)
    except QboError as error:  # every error the project names, here alone: one line
        print(f"qbo {args.command}: {error}", file=sys.stderr)
        return error.exit_code
    except KeyboardInterrupt:  # a command with a record to keep has caught it itself
        print(f"qbo {args.command}: stopped", file=sys.stderr)
        return stopping.exit_code
    except BrokenPipeError:  # whoever read our stdout is gone (`qbo run`, killed outright)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # no flush error
        return 1


def program() -> None:
    """`qbo` as a process (the console script, `python -m server.cli`)."""
    open_closed_streams()  # first: a file opened meanwhile would take a closed fd 1
    if sys.argv[1:2] == ["run"]:  # its server forked before the run loads (server/run.py)
        from server.run import prestart_server
        prestart_server(program)
    run_as_process(main)


if __name__ == "__main__":
    program()
