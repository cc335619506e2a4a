"""A mission's body over ROS, made for `qbo serve --robot ros` (server/run.py).

`RosOptions` is what the command line says; `mission_body` makes, for one mission, the
world and robot that actions/mission.py's Mission takes as its `body`: with `simulate`,
the session's standing simulated Q.bo node, its world reset to the scenario's start (new,
as `--robot sim` builds a new one), else the real robot on the session's master.  With a
record folder, the mission's rosbag goes beside the rest of the record.  Closing the world
(the mission's end) stops the base and closes the bag; the node stays up for the next.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from server.ros.bag import BagRecorder
from server.ros.bodies import RealQbo, RealWorld, SimNodeWorld, SimTruthQbo
from server.ros.interface import RosInterface, load_interface
from server.ros.lockstep import LockstepQbo
from server.ros.session import RosSession
from sim.robot import Body
from sim.scenario import Scenario

BAG_NAME = "run.bag"


@dataclass(frozen=True)
class RosOptions:
    """`--ros-sim`, `--ros-interface`, `--real-time-factor`, `--lockstep`."""

    simulate: bool = True  # start a simulated Q.bo node; False: the master's real robot
    interface_file: Path | None = None  # topic names, frames, rates; None: Q.bo's
    real_time_factor: float | None = None  # the simulation's ceiling; None: as fast as it can
    lockstep: bool = False  # the node's world moves only at this server's requests

    def interface(self) -> RosInterface:
        return RosInterface() if self.interface_file is None \
            else load_interface(self.interface_file)


def mission_body(session: RosSession, scenario: Scenario, options: RosOptions,
                 out_dir: Path | None) -> Body:
    """The world and robot of one mission; the world's close() releases both."""
    interface = options.interface()
    releases = []  # what the mission holds, released newest first

    def release() -> None:
        while releases:
            releases.pop()()

    try:
        if out_dir is not None:
            bag = BagRecorder(_bag_path(out_dir))
            releases.append(bag.close)
        record = None if out_dir is None else bag.write
        if options.simulate:
            # the standing node, its world reset: it stays up between missions
            session.sim_for_mission(scenario, options.interface_file,
                                    options.real_time_factor, lockstep=options.lockstep)
            robot = LockstepQbo(interface, record=record) if options.lockstep \
                else SimTruthQbo(interface, record=record)
            releases.append(robot.close)
            world = SimNodeWorld(scenario, release, record=record)
        else:
            robot = LockstepQbo(interface, record=record, truth=False) if options.lockstep \
                else RealQbo(interface, record=record)
            releases.append(robot.close)
            world = RealWorld(release, record=record)
    except BaseException:
        release()
        raise
    return Body(world, robot)


def _bag_path(out_dir: Path) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    return out_dir / BAG_NAME
