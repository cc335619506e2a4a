"""The robot's side of the command line: `--robot sim|ros` and its flags for `qbo serve`
and `qbo run`, checked before anything starts, and `qbo sim-node`.

server/cli.py builds the parser and hands these the parsed arguments; each error is a
ValueError or a one-line message and exit 2, never a traceback (issue 25).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

USAGE_ERROR = 2  # the exit of a usage or input error, every command's


def ros_options(args: argparse.Namespace):
    """The RosOptions of --robot ros, None for --robot sim; ValueError names a bad one."""
    import os

    if args.robot == "sim":
        given = [flag for flag, value in (("--ros-sim/--no-ros-sim", args.ros_sim),
                                          ("--ros-interface", args.ros_interface),
                                          ("--real-time-factor", args.real_time_factor),
                                          ("--lockstep", args.lockstep or None))
                 if value is not None]
        if given:
            raise ValueError(f"{', '.join(given)}: only with --robot ros")
        return None
    from server.ros.session import ros_available

    missing = ros_available()
    if missing is not None:  # before server.ros.missions, which imports rosbag
        raise ValueError(missing)
    from server.ros.missions import RosOptions

    simulate = args.ros_sim if args.ros_sim is not None else "ROS_MASTER_URI" not in os.environ
    if args.real_time_factor is not None and args.real_time_factor <= 0:
        raise ValueError(f"--real-time-factor must be positive, got {args.real_time_factor:g}")
    if args.real_time_factor is not None and not simulate:
        raise ValueError("--real-time-factor: a real robot runs in real time (--no-ros-sim)")
    if args.real_time_factor is not None and args.lockstep:
        raise ValueError("--real-time-factor and --lockstep: a lockstep world moves only "
                         "when the server asks, as fast as it answers")
    if args.ros_interface is not None:
        from server.ros.interface import load_interface

        load_interface(args.ros_interface)  # InterfaceError (a ValueError) names what is wrong
    if args.gui:
        raise ValueError("--gui: with --robot ros the world is the ROS node's (no window)")
    return RosOptions(simulate, args.ros_interface, args.real_time_factor, args.lockstep)


def robot_flags(args: argparse.Namespace) -> list[str]:
    """The robot's options again, for the `qbo serve` that `qbo run` starts."""
    flags = ["--robot", args.robot]
    if args.ros_sim is not None:
        flags.append("--ros-sim" if args.ros_sim else "--no-ros-sim")
    if args.ros_interface is not None:
        flags += ["--ros-interface", str(args.ros_interface)]
    if args.real_time_factor is not None:
        flags += ["--real-time-factor", repr(args.real_time_factor)]
    if args.lockstep:
        flags.append("--lockstep")
    return flags


def add_robot_options(parser: argparse.ArgumentParser) -> None:
    robot = parser.add_argument_group("the robot")
    robot.add_argument("--robot", choices=("sim", "ros"), default="sim",
                       help="sim: PyBullet in this process (default); ros: over ROS 1 topics")
    robot.add_argument("--ros-sim", action=argparse.BooleanOptionalAction, default=None,
                       help="start a ROS master on 127.0.0.1 and a simulated Q.bo node "
                            "(default unless ROS_MASTER_URI is set); --no-ros-sim: drive "
                            "the robot of ROS_MASTER_URI (README: On a real Q.bo)")
    robot.add_argument("--ros-interface", type=Path, default=None, metavar="FILE.toml",
                       help="topic names, frames and rates ([ros] table); default Q.bo's")
    robot.add_argument("--real-time-factor", type=float, default=None, metavar="X",
                       help="with --ros-sim, hold the simulation to X times real time "
                            "(default: as fast as it runs)")
    robot.add_argument("--lockstep", action="store_true",
                       help="the simulated node's world moves only when the server asks, "
                            "one control tick at a time: the decisions of --robot sim, "
                            "however busy the machine (with --no-ros-sim: a node started "
                            "by `qbo sim-node --lockstep`)")


def sim_node(args: argparse.Namespace, remaps: list[str]) -> int:
    """The simulated Q.bo as a ROS node of its own on ROS_MASTER_URI's master, its time
    running, until Ctrl-C or SIGTERM (server/ros/sim_node.py)."""
    import os

    from server.ros.session import master_answers, ros_available

    missing = ros_available()
    uri = os.environ.get("ROS_MASTER_URI", "")
    why = missing or ("" if uri else "ROS_MASTER_URI is not set: start a master (roscore) "
                                     "and point it there") or \
        ("" if master_answers(uri) else f"no ROS master answers at ROS_MASTER_URI={uri}")
    if why:
        print(f"qbo sim-node: {why}", file=sys.stderr)
        return USAGE_ERROR
    from sim.scenario_file import load_scenario

    load_scenario(args.scenario)  # a bad name or file: exit 2 here, before the node starts
    from server.ros.sim_node import main as node_main

    pace = ["--lockstep"] if args.lockstep else \
        ["--running", "--real-time-factor", repr(args.real_time_factor)]
    node_main(["--scenario", args.scenario, *pace,
               *(["--interface", str(args.ros_interface)] if args.ros_interface else []),
               *(["--parent", str(args.parent)] if args.parent else []),
               *(["--seed", str(args.seed)] if args.seed is not None else []), *remaps])
    return 0
