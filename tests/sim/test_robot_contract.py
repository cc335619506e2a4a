"""Every body held to the Robot contract by one checker (sim/checker.py), as Gymnasium's
check_env holds every environment: the PyBullet Q.bo in this process, and over ROS 1 the
simulated node in lockstep, free-running, and attached as a real robot (the real driver's
silent sonars, no ground truth), each made by the project's body factory."""

import json
import subprocess
import sys

import pytest

from sim.bodies import IN_PROCESS, make_body
from sim.checker import check_robot
from sim.scenario_file import load_scenario
from tests.support.ros_runs import REPO, standing_node


def test_the_pybullet_body_keeps_the_contract():
    body = make_body(IN_PROCESS, load_scenario("open_space"))
    try:
        assert check_robot(body.robot) == []
        assert body.robot.truth is not None  # a simulator knows where it is
    finally:
        body.world.close()


def _checked_over_ros(name: str, env: dict[str, str] | None = None) -> dict:
    done = subprocess.run([sys.executable, "-m", "tests.support.robot_contract", name],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=240)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1])


@pytest.mark.ros
@pytest.mark.xdist_group("ros")  # a master and a node each: one at a time
@pytest.mark.parametrize("name, robot, truth", [("ros-lockstep", "LockstepQbo", True),
                                                ("ros-free", "RosQbo", True)])
def test_a_body_over_ros_keeps_the_contract(name, robot, truth):
    said = _checked_over_ros(name)
    assert not said["failures"], "\n".join(said["failures"])
    assert (said["robot"], said["truth"]) == (robot, truth), said


@pytest.mark.ros
@pytest.mark.xdist_group("ros")
def test_a_real_robot_s_body_keeps_the_contract(tmp_path):
    """Attached to a standing `qbo sim-node` as to a real Q.bo: no truth, and sonars
    that say nothing when nothing echoes."""
    with standing_node(tmp_path, "open_space") as (_node, env):
        said = _checked_over_ros("ros-attached", env)
    assert not said["failures"], "\n".join(said["failures"])
    assert (said["robot"], said["truth"]) == ("RosQbo", False), said
