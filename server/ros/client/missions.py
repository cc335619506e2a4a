"""The body over ROS that sim/bodies.py's factory makes for `--robot ros`: one mission's.

With `options.simulate`, the session's standing simulated Q.bo node, its world reset to the
scenario's start (new, as `--robot sim` builds a new one), with its ground truth; else the
robot on the session's master, with none.  Free-running (RosQbo) or `--lockstep`
(LockstepQbo).  With a record folder, the mission's rosbag goes beside the rest of the
record.  Closing the world (the mission's end) stops the base and closes the bag; the node
stays up for the next mission.
"""

from __future__ import annotations

from pathlib import Path

from server.ros.client.bag import BagRecorder
from server.ros.client.bodies import NodeTruth, RealWorld, SimNodeWorld
from server.ros.client.lockstep import LockstepQbo
from server.ros.client.options import RosOptions
from server.ros.client.robot import RosQbo
from server.ros.client.session import RosSession
from sim.robot import Body
from sim.scenario import Scenario

BAG_NAME = "run.bag"


def ros_body(scenario: Scenario, out_dir: Path | None = None, *, session: RosSession,
             options: RosOptions) -> Body:
    """The world and robot of one mission; the world's close() releases both."""
    interface = options.interface()
    releases = []  # what the mission holds, released newest first

    def release() -> None:
        while releases:
            releases.pop()()

    try:
        record = None
        if out_dir is not None:
            bag = BagRecorder(_bag_path(out_dir))
            releases.append(bag.close)
            record = bag.write
        if options.simulate:
            # the standing node, its world reset: it stays up between missions
            session.sim_for_mission(scenario, options.interface_file,
                                    options.real_time_factor, lockstep=options.lockstep)
        if options.lockstep:
            robot = LockstepQbo(interface, record=record, truth=options.simulate)
        else:
            truth = NodeTruth(record=record) if options.simulate else None
            if truth is not None:
                releases.append(truth.close)  # until the robot stands, which closes it
            robot = RosQbo(interface, record=record, truth=truth)
            if truth is not None:
                releases.remove(truth.close)
        releases.append(robot.close)
        world = SimNodeWorld(scenario, release, record=record) if options.simulate \
            else RealWorld(release, record=record)
    except BaseException:
        release()
        raise
    return Body(world, robot)


def _bag_path(out_dir: Path) -> Path:
    out_dir.mkdir(parents=True, exist_ok=True)
    return out_dir / BAG_NAME
