"""decide.pl's rhythm as a qbo/Decisions-v0 policy: the example of a policy, and the
behaviour `qbo learn` explores from.

A look, then forward_Qbo toward what it saw (its heading when it saw nothing), or
search_Qbo toward it when the last sensor block said an obstacle is in front: the
paper's decide_action/6 in the menu's entries (decisions.py's MENU).  Evaluate it as
`qbo eval --policy server.gym.rhythm:PaperRhythm`.
"""

from __future__ import annotations

import numpy as np

from server.actions.executor import OperatorName
from server.gym.decisions import MENU

LOOK = MENU.index((OperatorName.LOOKING, None))
FORWARD_TO_SIGHTING = MENU.index((OperatorName.FORWARD, "sighting"))
SEARCH_TO_SIGHTING = MENU.index((OperatorName.SEARCH, "sighting"))
OBSTACLE = 3  # the observation's obstacle flag (decisions.py)


class PaperRhythm:
    """One an episode: it remembers whether its last action was a look."""

    def __init__(self):
        self.looked = False

    def __call__(self, observation: np.ndarray) -> int:
        action = self.next_action(observation)
        self.looked = action == LOOK
        return action

    def next_action(self, observation: np.ndarray) -> int:
        """What the rhythm does now, without taking the step (`looked` unchanged)."""
        if not self.looked:
            return LOOK
        return SEARCH_TO_SIGHTING if observation[OBSTACLE] else FORWARD_TO_SIGHTING
