"""The robot's side of the command line: `--robot sim|ros` and its flags for `qbo serve`
and `qbo run`, checked before anything starts, and `qbo sim-node`.

server/cli.py builds the parser and hands these the parsed arguments; a bad flag is a
UsageError, which server/cli.py says in one line.
"""

from __future__ import annotations

import argparse
import os

from server.cli_values import existing_file, positive
from sim.errors import SetupError


def add_robot_options(parser: argparse.ArgumentParser) -> None:
    robot = parser.add_argument_group("the robot")
    robot.add_argument("--robot", choices=("sim", "ros"), default="sim",
                       help="sim: PyBullet in this process (default); ros: over ROS 1 topics")
    robot.add_argument("--ros-sim", action=argparse.BooleanOptionalAction, default=None,
                       help="start a ROS master on 127.0.0.1 and a simulated Q.bo node "
                            "(default unless ROS_MASTER_URI is set); --no-ros-sim: drive "
                            "the robot of ROS_MASTER_URI (docs/tutorials/real-qbo.md)")
    robot.add_argument("--ros-interface", type=existing_file(".toml"), default=None,
                       metavar="FILE.toml",
                       help="topic names, frames and rates ([ros] table); default Q.bo's")
    robot.add_argument("--real-time-factor", type=positive, default=None, metavar="X",
                       help="with --ros-sim, hold the simulation to X times real time "
                            "(default: as fast as it runs)")
    robot.add_argument("--lockstep", action="store_true",
                       help="the simulated node's world moves only when the server asks, "
                            "one control tick at a time: the decisions of --robot sim, "
                            "however busy the machine (with --no-ros-sim: a node started "
                            "by `qbo sim-node --lockstep`)")


def add_sim_node_options(parser: argparse.ArgumentParser) -> None:
    """`qbo sim-node`'s flags: the node's own (server/ros/node_protocol.py's NodeOptions,
    which imports no ROS)."""
    from server import cli_values
    from server.ros.node_protocol import NodeOptions

    NodeOptions.add_arguments(parser, cli_values)


def sim_node(args: argparse.Namespace, remaps: list[str]) -> int:
    """The simulated Q.bo as a ROS node of its own on ROS_MASTER_URI's master, its time
    running, until Ctrl-C or SIGTERM (server/ros/node/sim_node.py)."""
    from server.ros.node_protocol import NodeOptions
    from sim.scenario_file import load_scenario

    options = NodeOptions.from_args(args)  # what the command says first, then ROS
    if options.scenario is not None:  # a bad file: exit 2 here, before the node starts
        load_scenario(options.scenario)
    from server.ros.client.session import master_answers, ros_available

    missing = ros_available()
    uri = os.environ.get("ROS_MASTER_URI", "")
    if missing:
        raise SetupError(missing)
    if not uri:
        raise SetupError("ROS_MASTER_URI is not set: start a master (roscore) and point "
                         "it there")
    if not master_answers(uri):
        raise SetupError(f"no ROS master answers at ROS_MASTER_URI={uri}")
    from server.ros.node.sim_node import run_node

    run_node(options, remaps)
    return 0
