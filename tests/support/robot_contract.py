"""A body over ROS held to the Robot contract, in a process of its own (rospy keeps one
node a process): `python -m tests.support.robot_contract BODY` makes the body with the
project's factory (sim/bodies.py), runs sim/checker.py's check_robot on it and prints one
JSON line: {"failures": [...], "robot": its class, "truth": whether it knows it}.

BODY: ros-lockstep and ros-free start their own master and simulated node (as `qbo run
--robot ros [--lockstep]`); ros-attached drives the robot of ROS_MASTER_URI (a standing
`qbo sim-node`, as a real Q.bo: no ground truth, the real driver's silent sonars).
"""

from __future__ import annotations

import argparse
import json

from server.ros.client.options import RosOptions
from server.ros.client.session import RosSession
from sim.bodies import BodySpec, make_body
from sim.checker import check_robot
from sim.scenario_file import load_scenario

BODIES = {"ros-lockstep": RosOptions(simulate=True, lockstep=True),
          # at most twice real time, as the ROS tests' free runs (tests/support/ros_runs.py:
          # PACE): a node free to outrun a server that shares a busy machine
          "ros-free": RosOptions(simulate=True, real_time_factor=2.0),
          "ros-attached": RosOptions(simulate=False)}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("body", choices=sorted(BODIES))
    options = BODIES[parser.parse_args().body]
    scenario = load_scenario("open_space")
    with RosSession(own_master=options.simulate) as session:
        if options.simulate:
            session.standing_sim(scenario, real_time_factor=options.real_time_factor,
                                 lockstep=options.lockstep)
        body = make_body(BodySpec("ros", {"session": session, "options": options}), scenario)
        try:
            failures = check_robot(body.robot)
            print(json.dumps({"failures": failures, "robot": type(body.robot).__name__,
                              "truth": body.robot.truth is not None}), flush=True)
        finally:
            body.world.close()


if __name__ == "__main__":
    main()
