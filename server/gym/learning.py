"""`qbo learn`: gather qbo/Decisions-v0 episodes, fit the learned baseline (learned.py).

The transitions come from a behaviour policy, the paper's rhythm (rhythm.py), with a
random menu entry instead at rate EPSILONS (one rate an episode, in turn), on training worlds
whose seeds (TRAIN_SEED and on) no evaluation uses, of the suites TRAIN_SUITES in turn.
Episodes run in worker processes (each with its environments, made once) and are taken
in the order of their seeds, so that the same command fits the same table.  The model
(data/models/learned.npz) and its training record (learned-training.json beside it) are
written together, the transitions (learned-transitions.npz) beside them.
"""

from __future__ import annotations

import functools
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from datetime import UTC, datetime
from pathlib import Path

import numpy as np

from server.gym.decisions import MENU
from server.gym.learned import fit, state_of
from server.gym.rhythm import LOOK, PaperRhythm
from sim.host.files import write_atomically
from sim.host.machine import describe_machine, source_commit

TRAIN_SEED = 100_000  # the first training world's seed; evaluations use 1 to a few hundred
TRAIN_SUITES = ("static", "dynamic", "graded-1", "graded-2", "graded-3")
EPSILONS = (0.1, 0.3, 0.5)  # the behaviour's rate of random actions, one an episode
EPISODE_STEPS = 90  # a training episode's steps at most (looks included)


@functools.cache
def _env(suite: str):
    """A worker's environment of `suite`, made once for all its episodes."""
    import gymnasium as gym

    import server.gym  # noqa: F401  (registers qbo/Decisions-v0)
    from sim.host.quiet import silenced

    with silenced():  # PyBullet's start-up lines
        return gym.make("qbo/Decisions-v0", suite=suite, max_episode_steps=EPISODE_STEPS)


def episode(index: int) -> dict:
    """Training episode `index`: its transitions (rows s, a, r, s', terminal) and end."""
    suite, seed = TRAIN_SUITES[index % len(TRAIN_SUITES)], TRAIN_SEED + index
    epsilon = EPSILONS[index % len(EPSILONS)]
    rng = np.random.default_rng(seed)
    env = _env(suite)
    observation, _ = env.reset(seed=seed)
    rhythm, rows, reached = PaperRhythm(), [], False
    while True:
        looked = rhythm.looked
        action = int(rng.integers(len(MENU))) if rng.random() < epsilon \
            else rhythm.next_action(observation)
        rhythm.looked = action == LOOK
        after, reward, terminated, truncated, _ = env.step(action)
        rows.append((state_of(observation, looked), action, reward,
                     state_of(after, rhythm.looked), float(terminated)))
        observation = after
        if terminated or truncated:
            reached = bool(terminated)
            break
    return {"index": index, "suite": suite, "seed": seed, "epsilon": epsilon,
            "rows": rows, "reached": reached}


def learn(episodes: int, jobs: int, out: Path, progress=sys.stderr) -> dict:
    """Gather `episodes` episodes on `jobs` workers, fit, write the model and its record;
    a line on `progress` every tenth of the episodes."""
    started = time.perf_counter()
    ran = []
    with ProcessPoolExecutor(jobs) as pool:
        for ended in pool.map(episode, range(episodes)):  # in the order of their seeds
            ran.append(ended)
            if progress is not None and len(ran) % max(1, episodes // 10) == 0:
                print(f"qbo learn: {len(ran)}/{episodes} episodes, "
                      f"{sum(e['reached'] for e in ran)} reached, "
                      f"{time.perf_counter() - started:.0f} s", file=progress, flush=True)
    transitions = np.array([row for e in ran for row in e["rows"]], dtype=np.float64)
    q = fit(transitions)
    out.parent.mkdir(parents=True, exist_ok=True)
    # the data beside the model (not committed), for a fit of one's own without the episodes
    np.savez_compressed(out.with_name(out.stem + "-transitions.npz"), transitions=transitions)
    buffer = out.with_suffix(".tmp.npz")
    np.savez_compressed(buffer, q=q)
    record = {
        "command": f"qbo learn --episodes {episodes} --jobs {jobs} --out {out}",
        "date": datetime.now(UTC).isoformat(timespec="seconds"), "commit": source_commit(),
        "machine": describe_machine(), "wall_s": round(time.perf_counter() - started, 1),
        "episodes": episodes, "suites": list(TRAIN_SUITES),
        "seeds": [TRAIN_SEED, TRAIN_SEED + episodes - 1], "epsilons": list(EPSILONS),
        "episode_steps": EPISODE_STEPS, "transitions": len(transitions),
        "behaviour_reached": sum(e["reached"] for e in ran),
        "states_visited": len(np.unique(transitions[:, 0])),
        "model_bytes": buffer.stat().st_size}
    buffer.replace(out)
    write_atomically(out.with_name(out.stem + "-training.json"),
                     json.dumps(record, indent=2) + "\n")
    return record
