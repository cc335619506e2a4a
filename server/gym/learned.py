"""The learned baseline: a policy for qbo/Decisions-v0 learned from its episodes alone.

Fitted Q iteration (Ernst, Geurts, Wehenkel 2005) with a table as the regressor: the
observation is cut into STATES (the obstacle flag, whether the last look found the
target, the way to aim — toward the target when it was found, else toward the start
heading — in AIM_BINS sectors, and whether the last action was a look: the policy's one
bit of memory), and Q(s, a) is fitted again and again to r + GAMMA max Q(s') over the
transitions that left s by a: their mean less PESSIMISM standard errors, since a random
action that once got lucky must not outbid the many tries of the behaviour's (offline
RL's pessimism); one tried fewer than MIN_TRIES times is never chosen, and in a state with
no such action the policy does what the behaviour would (rhythm.py).  The model is the
table (a few kB, data/models/learned.npz); `qbo learn` (learning.py) fits it.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from server.gym.decisions import MENU
from server.gym.rhythm import LOOK, PaperRhythm
from sim.geometry import normalize_degrees

AIM_BINS = 8  # sectors of the way to aim, 45 deg each, the first centred straight ahead
STATES = 2 * 2 * AIM_BINS * 2  # obstacle, found, aim sector, the last action a look
GAMMA = 0.97  # per step: a reward 30 steps away is worth 0.4 of one now
ITERATIONS = 80  # of the fit: enough for a reward to reach back 80 steps
MIN_TRIES = 8  # of an action in a state, for the table to choose it
PESSIMISM = 1.0  # standard errors of the mean taken off each value
UNTRIED = -1e9  # Q of an action not tried MIN_TRIES times in a state: never chosen


def state_of(observation: np.ndarray, looked: bool) -> int:
    """The table's row for an observation (DecisionSteps.observation) and the memory bit."""
    direction, _x, _y, obstacle, found, target_deg = (float(v) for v in observation)
    aim = normalize_degrees((target_deg if found else 0.0) - direction)
    sector = int(((aim + 180.0 / AIM_BINS) % 360.0) // (360.0 / AIM_BINS))
    return ((int(obstacle) * 2 + int(found)) * AIM_BINS + sector) * 2 + int(looked)


def fit(transitions: np.ndarray) -> np.ndarray:
    """Q (STATES x len(MENU)) from transitions, rows (s, a, r, s', terminal)."""
    s, a = transitions[:, 0].astype(int), transitions[:, 1].astype(int)
    r, s2, done = transitions[:, 2], transitions[:, 3].astype(int), transitions[:, 4] > 0
    counts = np.zeros((STATES, len(MENU)))
    np.add.at(counts, (s, a), 1.0)
    tried = counts >= MIN_TRIES
    q = np.where(tried, 0.0, UNTRIED)
    for _ in range(ITERATIONS):
        best = q.max(axis=1)
        best = np.where(best <= UNTRIED / 2, 0.0, best)  # a state never left: no future
        target = r + GAMMA * np.where(done, 0.0, best[s2])
        sums, squares = np.zeros_like(counts), np.zeros_like(counts)
        np.add.at(sums, (s, a), target)
        np.add.at(squares, (s, a), target ** 2)
        n = np.maximum(counts, 1.0)
        mean = sums / n
        error = np.sqrt(np.maximum(squares / n - mean ** 2, 0.0) / n)
        q = np.where(tried, mean - PESSIMISM * error, UNTRIED)
    return q


class LearnedPolicy:
    """The greedy policy of a fitted table: `policy(observation) -> action`; one object an
    episode (it remembers whether its last action was a look)."""

    def __init__(self, q: np.ndarray):
        if q.shape != (STATES, len(MENU)):
            raise ValueError(f"a learned table is {STATES} x {len(MENU)}, not {q.shape}")
        self.q = q
        self._rhythm = PaperRhythm()  # where the table knows nothing (else: look forever)

    @classmethod
    def load(cls, path: Path) -> LearnedPolicy:
        with np.load(path) as model:
            return cls(model["q"])

    def __call__(self, observation: np.ndarray) -> int:
        values = self.q[state_of(observation, self._rhythm.looked)]
        action = int(np.argmax(values)) if values.max() > UNTRIED / 2 \
            else self._rhythm.next_action(observation)
        self._rhythm.looked = action == LOOK
        return action
