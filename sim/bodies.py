"""The one body factory, its bodies registered as data (as Gymnasium registers its
environments): a name and an entry point, "module:function", imported only when a body
of that name is made.

A mission (and so `qbo serve`, `qbo eval`, the bench and the tests) gets its world and
robot from `make_body`.  "sim" is PyBullet in this process (`in_process`); "ros", a body
over ROS 1, is registered by the server (server/__init__.py), which sim/ never imports.
An entry point takes (scenario, out_dir, **options) and returns a Body whose world's
`close()` releases the robot too.
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING

from sim.errors import UsageError

if TYPE_CHECKING:  # numpy and PyBullet load only when a body is made (sim/host/cores.py)
    from sim.robot import Body
    from sim.scenario import Scenario

BODIES: dict[str, str] = {"sim": "sim.bodies:in_process"}


@dataclass(frozen=True)
class BodySpec:
    """Which body a mission gets: a registered name and the options its entry point
    takes (sim: `gui`; ros: the ROS session and options)."""

    name: str = "sim"
    options: Mapping = field(default_factory=lambda: MappingProxyType({}))


IN_PROCESS = BodySpec()  # PyBullet in this process, without a window


def register(name: str, entry_point: str) -> None:
    """Make `name` a body: `entry_point` is "module:function" (imported when used)."""
    if name in BODIES and BODIES[name] != entry_point:
        raise ValueError(f"body {name!r} is already registered as {BODIES[name]}")
    BODIES[name] = entry_point


def make_body(spec: BodySpec, scenario: Scenario, out_dir: Path | None = None) -> Body:
    """A new body of `spec` in the world of `scenario` (its record, if any, in `out_dir`)."""
    if spec.name not in BODIES:
        raise UsageError(f"no body {spec.name!r}; known: {', '.join(sorted(BODIES))}")
    module, function = BODIES[spec.name].split(":")
    return getattr(importlib.import_module(module), function)(scenario, out_dir,
                                                              **spec.options)


def in_process(scenario: Scenario, out_dir: Path | None = None, *, gui: bool = False,
               tick_s: float | None = None) -> Body:
    """The scenario's world in this process's PyBullet and a Q.bo at its start, disturbed
    as the scenario says (`gui`: PyBullet's window; `tick_s`: the robot time a tick lets
    pass, as SimQbo takes it; None: the control period).  It keeps no record of its own
    (`out_dir` unused)."""
    from sim.disturbances import Disturbances
    from sim.qbo import CONTROL_PERIOD_S, SimQbo
    from sim.robot import Body
    from sim.world import World

    world = World(scenario, gui=gui)
    robot = SimQbo(world, scenario.robot, Disturbances(scenario.seed, scenario.noise_scale),
                   tick_s=tick_s or CONTROL_PERIOD_S)
    return Body(world, robot)
