"""What the command line says of a robot over ROS, to and from its flags in one place.

`RosOptions.from_args` checks `qbo serve`'s and `qbo run`'s robot flags (a bad one is a
UsageError, before anything starts); `argv` gives them back for the `qbo serve` that
`qbo run` starts.  It imports no ROS: a usage error is said without it.
"""

from __future__ import annotations

import argparse
import os
from dataclasses import dataclass
from pathlib import Path

from sim.errors import UsageError


@dataclass(frozen=True)
class RosOptions:
    """`--ros-sim`, `--ros-interface`, `--real-time-factor`, `--lockstep`."""

    simulate: bool = True  # start a simulated Q.bo node; False: the master's real robot
    interface_file: Path | None = None  # topic names, frames, rates; None: Q.bo's
    real_time_factor: float | None = None  # the simulation's ceiling; None: as fast as it can
    lockstep: bool = False  # the node's world moves only at this server's requests

    def interface(self):
        """The RosInterface (server/ros/interface.py, which imports ROS's messages)."""
        from server.ros.interface import RosInterface, load_interface

        return RosInterface() if self.interface_file is None \
            else load_interface(self.interface_file)

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> RosOptions | None:
        """The options of `--robot ros`, None for `--robot sim`; UsageError names a bad
        flag or a combination that does not fit."""
        if args.robot == "sim":
            given = [flag for flag, value in (("--ros-sim/--no-ros-sim", args.ros_sim),
                                              ("--ros-interface", args.ros_interface),
                                              ("--real-time-factor", args.real_time_factor),
                                              ("--lockstep", args.lockstep or None))
                     if value is not None]
            if given:
                raise UsageError(f"{', '.join(given)}: only with --robot ros")
            return None
        from server.ros.client.session import ros_available

        missing = ros_available()
        if missing is not None:
            raise UsageError(missing)
        simulate = args.ros_sim if args.ros_sim is not None \
            else "ROS_MASTER_URI" not in os.environ
        factor = args.real_time_factor
        if factor is not None and factor <= 0:
            raise UsageError(f"--real-time-factor must be positive, got {factor:g}")
        if factor is not None and not simulate:
            raise UsageError("--real-time-factor: a real robot runs in real time (--no-ros-sim)")
        if factor is not None and args.lockstep:
            raise UsageError("--real-time-factor and --lockstep: a lockstep world moves only "
                             "when the server asks, as fast as it answers")
        if args.gui:
            raise UsageError("--gui: with --robot ros the world is the ROS node's (no window)")
        options = cls(simulate, args.ros_interface, factor, args.lockstep)
        if args.ros_interface is not None:
            options.interface()  # InterfaceError (a UsageError) names what is wrong
        return options

    def argv(self) -> list[str]:
        """The flags that make these options again."""
        flags = ["--robot", "ros", "--ros-sim" if self.simulate else "--no-ros-sim"]
        if self.interface_file is not None:
            flags += ["--ros-interface", str(self.interface_file)]
        if self.real_time_factor is not None:
            flags += ["--real-time-factor", repr(self.real_time_factor)]
        if self.lockstep:
            flags.append("--lockstep")
        return flags
