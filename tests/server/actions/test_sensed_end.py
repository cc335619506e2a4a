"""The sensed end rule (server/actions/sensed_end.py) on numbers: a real robot's "reached"."""

import pytest

from server.actions.executor import Sighting
from server.actions.sensed_end import sensed_reached
from sim.looks import HOME
from sim.robot import SONAR_MOUNTS

REACH_M = 0.5
AXLE_TO_SONAR_M = SONAR_MOUNTS[0][0]


def test_home_is_reached_by_the_odometry_alone():
    assert sensed_reached(HOME, None, (0.0, 0.0), (0.3, 0.3, 90.0), (2.0, 2.0), REACH_M)
    assert not sensed_reached(HOME, None, (0.0, 0.0), (0.4, 0.4, 90.0), (0.1, 0.1), REACH_M)


@pytest.mark.parametrize(("sighting", "echo_m", "reached"), [
    (Sighting(True, 10.0, 0.45), 0.45, True),  # seen ahead, the echo where the eye put it
    (Sighting(True, 10.0, 1.2), 0.45, False),  # an echo nearer than the target: an obstacle
    (Sighting(True, 40.0, 0.45), 0.45, False),  # seen outside the sonar's cone
    (Sighting(False), 0.45, False),  # nothing seen
    (None, 0.45, False),  # no look since the last turn
    (Sighting(True, 10.0, None), 0.45, False),  # seen, but no range estimated
])
def test_a_target_is_reached_by_an_echo_where_the_last_look_put_it(sighting, echo_m, reached):
    sonar = (echo_m - AXLE_TO_SONAR_M, 2.0)  # the reading is from the sonar, not the axle
    assert sensed_reached("red", sighting, (0.0, 0.0), (0.0, 0.0, 0.0), sonar,
                          REACH_M) == reached
