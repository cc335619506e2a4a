"""Every atomic action ends within its bound, whatever the world (a property test over
random worlds in shards, tests/conftest.py); a failure prints the world and the outcome."""

import math

import pytest
from hypothesis import given, seed, settings
from hypothesis import strategies as st

from server.actions.atomic import (
    LOOK_BOUND_S,
    MOVE_BOUND_S,
    SEARCH_SCAN_BOUND_S,
    SETTLE_TICKS,
    TURN_BOUND_S,
    forward_qbo,
    looking_qbo,
    scan,
    search_qbo,
)
from server.actions.echoes import EchoMemory
from server.actions.executor import SensorBlock
from server.wire.protocol import (
    format_sensor_block,
)
from sim.bodies import in_process
from sim.scenario import Box, Pose, Scenario, Target
from tests.support.bodies import BOXED_IN_WALLS

# ------------------------------------------------------------------ actions always end

ACTION_BOUND_S = {
    # reverse to turn clear of remembered echoes, turn, move ahead
    "forward": TURN_BOUND_S + 2 * MOVE_BOUND_S + 6 * SETTLE_TICKS * 0.05,
    # back off, scan, (return when boxed in), face the free way, move ahead
    "search": SEARCH_SCAN_BOUND_S + TURN_BOUND_S + 3 * MOVE_BOUND_S + 8 * SETTLE_TICKS * 0.05,
    "looking": LOOK_BOUND_S + 3.0 + 0.1,
}

WORLDS = st.fixed_dictionaries({
    "kind": st.sampled_from(["random", "boxed_in", "touching", "shadow"]),
    "boxes": st.lists(st.tuples(st.floats(-2, 2), st.floats(-2, 2), st.floats(0.1, 0.8),
                                st.floats(0.1, 0.8), st.floats(0.1, 1.0), st.floats(-90, 90)),
                      max_size=4),
    "action": st.sampled_from(sorted(ACTION_BOUND_S)),
    "direction": st.floats(-720, 720),
    "noise": st.sampled_from([0.0, 1.0, 3.0]),
    "seed": st.integers(0, 2**16),
})


def _world(spec):
    if spec["kind"] == "boxed_in":
        boxes = list(BOXED_IN_WALLS)
    elif spec["kind"] == "touching":  # a box against the robot's front
        boxes = [Box(0.32, 0.0, (0.2, 0.6, 0.4))]
    elif spec["kind"] == "shadow":  # the target right behind a tall box
        boxes = [Box(1.0, 0.0, (0.3, 0.6, 0.9))]
    else:
        boxes = [Box(x, y, (sx, sy, sz), yaw) for x, y, sx, sy, sz, yaw in spec["boxes"]
                 if math.hypot(x, y) > 0.7]
    scenario = Scenario(name="property", seed=spec["seed"], robot=Pose(),
                        targets=(Target("red", 1.6, 0.0),),
                        obstacles=tuple(boxes), noise_scale=spec["noise"])
    body = in_process(scenario)
    return body.world, body.robot


class _Never:
    present, bearing_deg = False, 0.0


@pytest.mark.slow
def test_every_action_ends_within_its_bound(world_shard):
    """Random worlds (some boxed in, touching an obstacle, or with the target in an
    obstacle's shadow), --worlds of them (100 in `make test`, `make test WORLDS=500` for
    the wide sweep) in shards that the xdist workers share, each shard with its own fixed
    seed, so the same worlds every run: each action ends within its bound and senses only
    finite numbers; search_Qbo boxed in ends without moving and reports the obstacle.
    forward_Qbo runs as the executor runs it: with the echoes of a scan just before in
    its memory."""
    shard, worlds = world_shard
    check = given(spec=WORLDS)(_action_ends_within_its_bound)
    seed(shard)(settings(max_examples=worlds, deadline=None, database=None)(check))()


def _action_ends_within_its_bound(spec):
    world, robot = _world(spec)
    try:
        memory = EchoMemory()
        if spec["action"] == "forward":
            memory.remember_scan(scan(robot))
        started = robot.time_s()
        before = robot.true_pose()
        if spec["action"] == "forward":
            outcome = forward_qbo(robot, spec["direction"], memory)
        elif spec["action"] == "search":
            outcome = search_qbo(robot, spec["direction"])
        else:
            _, outcome = looking_qbo(robot, lambda image: _Never())
        took = robot.time_s() - started
        assert took <= ACTION_BOUND_S[spec["action"]], (spec, outcome, took)
        odometry = robot.odometry()
        sensed = (odometry.x_m, odometry.y_m, odometry.heading_deg, *robot.sonar_ranges())
        assert all(math.isfinite(v) for v in sensed), (spec, sensed)
        format_sensor_block(SensorBlock(odometry.heading_deg, odometry.x_m, odometry.y_m,
                                        False))
        if spec["kind"] == "boxed_in" and spec["action"] == "search":
            assert not robot.truth.contacts, (spec, outcome, robot.truth.contacts)
            if spec["noise"] <= 1.0:
                # it may have backed off up to 0.15 m to turn, then driven back: within 5 cm
                assert outcome.ended_by == "boxed_in" and outcome.found_obstacle, \
                    (spec, outcome)
                assert math.dist(before[:2], robot.true_pose()[:2]) < 0.05, (spec, outcome)
            # At 3x the disturbances, 9 % of echoes are missed, and two missed ones side by
            # side open a hole in the scan's picture of a wall: the search may take a step
            # toward it (after the back-off there is room for one, without the corridor's
            # 0.1 m margin); its move, watching the body, never touches a wall.
    finally:
        world.close()
