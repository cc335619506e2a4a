"""The ground truth of a run: the body's true path, its length, collisions and contacts.

Only a simulator knows it; a real robot's body has none (its `truth` is None).  It is for
scoring, the pictures and the record, never for deciding.  Every body that knows truth
feeds one `TruthLog`: the PyBullet Q.bo tick by tick (`touching`: what touches it now),
a ROS body from the simulated node's messages or its lockstep replies (`began`: what the
node says began).
"""

from __future__ import annotations

import math
from typing import NamedTuple

Thing = int | str  # what the body touched: a PyBullet body id here, its name over ROS


class PathPoint(NamedTuple):
    """Where the body truly was, and where its odometry believed it was."""

    t_s: float  # robot time
    x_m: float
    y_m: float
    odometry_x_m: float
    odometry_y_m: float


class Collision(NamedTuple):
    """The body began to touch a thing (any part of it)."""

    t_s: float
    thing: Thing


class Contact(NamedTuple):
    """A part of the body (shell, tyres, caster, a head link) began to touch a thing."""

    t_s: float
    part: str
    thing: Thing


class TruthLog:
    """The true path and what the body touched, appended as the body learns them."""

    def __init__(self, start_xy: tuple[float, float] | None = None):
        """`start_xy`: where the body stands before its first pose (the path's length
        counts from there); None: from the first pose."""
        self.path: list[PathPoint] = []
        self.path_length_m = 0.0
        self.collisions: list[Collision] = []
        self.contacts: list[Contact] = []
        self._last_xy = start_xy
        self._touching: set[tuple[str, Thing]] = set()

    def moved(self, x_m: float, y_m: float) -> None:
        """The body truly stands at (x, y): the path's length grows by the step."""
        if self._last_xy is not None:
            self.path_length_m += math.dist((x_m, y_m), self._last_xy)
        self._last_xy = (x_m, y_m)

    def pose(self, t_s: float, x_m: float, y_m: float, odometry_xy: tuple[float, float]) -> None:
        """A point of the path at robot time `t_s`, beside the odometry's belief."""
        self.moved(x_m, y_m)
        self.path.append(PathPoint(t_s, x_m, y_m, *odometry_xy))

    def touching(self, t_s: float, parts: set[tuple[str, Thing]]) -> None:
        """What touches the body now, (part, thing) pairs: the contacts (and collisions,
        per thing) that are new since the last call began at `t_s`."""
        if parts == self._touching:  # most ticks: the same as the last (mostly nothing)
            return
        things_before = {thing for _, thing in self._touching}
        for thing in sorted({thing for _, thing in parts} - things_before):
            self.collisions.append(Collision(t_s, thing))
        for part, thing in sorted(parts - self._touching):
            self.contacts.append(Contact(t_s, part, thing))
        self._touching = set(parts)

    def began(self, collisions: list[Collision], contacts: list[Contact]) -> None:
        """Collisions and contacts that began, as someone who saw them says."""
        self.collisions += [Collision(*c) for c in collisions]
        self.contacts += [Contact(*c) for c in contacts]
