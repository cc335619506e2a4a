"""A policy for qbo/Decisions-v0 that the tests evaluate as a `qbo eval --policy` method
beside server/gym/rhythm.py's example."""

from __future__ import annotations

import numpy as np

from server.gym.rhythm import LOOK


def only_looks(_observation: np.ndarray) -> int:
    """Never acts: the budget must still end its run."""
    return LOOK
