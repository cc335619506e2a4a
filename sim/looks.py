"""How things look: the colours of the targets, the distractors and the obstacles.

A target is a striped post whose bands alternate a colour and white; its name is its
colour.  The eye (classifier/) learns each name as a class; a scenario's targets and
distractors name one of TARGET_COLOURS.  RGBA in [0, 1], as PyBullet takes them.
"""

from __future__ import annotations

# Saturated primaries, far apart in hue, so that each lights up one chroma plane of
# classifier/features.py (that colour minus the larger of the other two) and no other.
TARGET_COLOURS: dict[str, tuple[float, float, float, float]] = {
    "red": (0.80, 0.08, 0.08, 1.0),
    "blue": (0.10, 0.18, 0.85, 1.0),
    "green": (0.08, 0.62, 0.12, 1.0),
}
TARGET_NAMES = tuple(TARGET_COLOURS)
HOME = "home"  # the goal that is no target: where the robot started its mission
WHITE = (0.95, 0.95, 0.93, 1.0)
POLE_GREY = (0.35, 0.35, 0.35, 1.0)
FLOOR = (0.62, 0.60, 0.55, 1.0)
OBSTACLE_COLOURS = ((0.45, 0.38, 0.30, 1.0), (0.40, 0.42, 0.45, 1.0), (0.55, 0.50, 0.40, 1.0))
PLACED_COLOUR = (0.30, 0.27, 0.36, 1.0)  # an obstacle placed by an event: dark, no chroma
