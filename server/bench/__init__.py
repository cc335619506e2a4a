"""`qbo bench`: every benchmark of the project, printed as one table and saved as JSON.

Each part returns rows of (what, value, unit, goal, ratio to a ceiling measured in the
same run).  Numbers come from this run on this machine, never from a constant.  The
parts are registered by name in PARTS (`qbo bench --part NAME`); each lives in a module
of its own here, with the helpers that only it uses.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from dataclasses import asdict
from datetime import UTC, datetime
from pathlib import Path

from server.bench.body import bench_body, bench_eye, bench_solver
from server.bench.evaluation import bench_evaluation, bench_scaling, bench_suite
from server.bench.experiment import bench_experiment, bench_mcap
from server.bench.gym import bench_gym
from server.bench.listener import bench_listener
from server.bench.protocol import bench_protocol
from server.bench.ros import bench_ros, bench_ros_attached, bench_ros_loaded, bench_ros_viewer
from server.bench.rows import Row, format_table
from sim.host.files import write_atomically
from sim.host.machine import describe_machine, source_commit

PARTS: dict[str, Callable[[], list[Row]]] = {
    "protocol": bench_protocol,
    "listener": bench_listener,
    "body": bench_body,
    "solver": bench_solver,
    "eye": bench_eye,
    "experiment": bench_experiment,
    "mcap": bench_mcap,
    "ros": bench_ros,
    "ros-viewer": bench_ros_viewer,
    "ros-loaded": bench_ros_loaded,
    "ros-attached": bench_ros_attached,
    "eval": bench_evaluation,
    "scaling": bench_scaling,
    "suite": bench_suite,
    "gym": bench_gym,
}


def run_benchmarks(out: Path, parts: list[str] | None = None) -> int:
    """Run the named parts (all by default), print the table, write `out` as JSON."""
    machine = describe_machine()
    print("machine: " + ", ".join(f"{k} {v}" for k, v in machine.items()), flush=True)
    rows: list[Row] = []
    for name in parts or list(PARTS):
        part_rows = PARTS[name]()
        print(format_table(part_rows).split("\n", 2)[-1], flush=True)
        rows += part_rows
    print()
    print(format_table(rows))
    command = "qbo bench" + (f" --part {' '.join(parts)}" if parts else "")
    record = {"command": command, "date": datetime.now(UTC).isoformat(timespec="seconds"),
              "commit": source_commit(), "machine": machine, "rows": [asdict(row) for row in rows]}
    write_atomically(out, json.dumps(record, indent=2) + "\n")
    print(f"\nwritten: {out}")
    return 0
