"""Angles: one definition of a heading's range, shared by the body and the protocol."""

from __future__ import annotations

import math


def normalize_degrees(angle_deg: float) -> float:
    """The same direction in (-180, 180], PROTOCOL.md's range for headings."""
    wrapped = math.fmod(angle_deg, 360.0)
    if wrapped <= -180.0:
        wrapped += 360.0
    elif wrapped > 180.0:
        wrapped -= 360.0
    return wrapped + 0.0  # turns -0.0 into 0.0
