"""Work for the evaluation's engines in the tests: tasks that crash, fail, hang or answer.

A module of its own (not a test module) because the workers import it by name: the local
pool's processes and a Dask cluster's alike.
"""

from __future__ import annotations

import os
import time

from server.evaluation.harness import Job


def flaky_work(task: int) -> int:
    """A worker's task that crashes, fails, hangs or succeeds, by its number."""
    if task == 2:
        os._exit(3)  # the process dies without a word
    if task == 3:
        raise RuntimeError("task 3 failed")
    if task == 4:
        time.sleep(60)  # never answers in time
    return task * 10


def fake_episode(task: tuple[Job, str]) -> dict:
    """An evaluation worker that dies on seed 2 and answers a fixed row otherwise."""
    job, _ = task
    if job.seed == 2:
        os._exit(9)
    row = {"suite": job.suite, "seed": job.seed, "method": job.method, "noise": job.noise,
           "status": "reached", "reached": True, "decisions": 5, "sim_time_s": 40.0,
           "wall_time_s": 1.0, "path_length_m": 2.0, "collisions": 0, "start_distance_m": 2.0,
           "final_distance_m": 0.4, "odometry_heading_error_deg": 1.5, "operators_sha1": "x",
           "error": ""}
    return {"row": row, "path": [(0.0, 0.0), (1.0, 0.5)], "goals": [[2.0, 0.0]]}
