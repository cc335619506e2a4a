"""`--part protocol`: decision cycles per second over the wire: decide.pl (through pyswip
and swipl) against the least client that speaks the protocol as it does
(prolog/bench_clients.pl's minimal_client/2, its ceiling), and a bare swipl ping-pong (the wire's).
"""

from __future__ import annotations

import socket
import subprocess
import time
from collections.abc import Callable

from server.actions.executor import SensorBlock, Sighting
from server.bench.rows import Row
from server.wire.decision_client import REPO, run_pyswip, run_swipl
from server.wire.replay import ReplayExecutor
from server.wire.serving import EpisodeThread
from sim.host.quiet import silenced

BENCH_CLIENTS_PL = REPO / "prolog" / "bench_clients.pl"  # pingpong/2, minimal_client/2


# Fig. 4's first block, and a look that alternates so that both branches of
# decide_action/6 run
BENCH_BLOCK = SensorBlock(-0.56674860676, 0.421715378761, 0.365578144789, False)


BENCH_LOOKS = (Sighting(False), Sighting(True, -18.9268259345))


def _decision_cycles_per_s(run_client: Callable[[str, int], None], cycles: int) -> float:
    """`cycles` decisions of decide.pl against a replay whose actions take no time."""
    executor = ReplayExecutor([BENCH_BLOCK], BENCH_LOOKS, cycle=True)
    with EpisodeThread([executor], max_decisions=cycles, join_timeout_s=60) as served, \
            silenced(1):
        run_client(*served.address)  # decide.pl logs six lines a cycle (swipl inherits)
    return cycles / (executor.finished_s - executor.first_sensed_s)


def run_minimal(host: str, port: int) -> None:
    """prolog/bench_clients.pl's minimal_client/2 in a swipl child, to its end."""
    subprocess.run(["swipl", "-q", "-g", f"minimal_client('{host}', {port})", "-t", "halt",
                    str(BENCH_CLIENTS_PL)], check=True, timeout=120)


def _pingpong_round_trips_per_s(round_trips: int) -> float:
    """A bare line-for-line echo between swipl and Python: the ceiling."""
    with socket.socket() as listening:
        listening.bind(("127.0.0.1", 0))
        listening.listen(1)
        host, port = listening.getsockname()
        child = subprocess.Popen(["swipl", "-q", "-g", f"pingpong('{host}', {port})",
                                  "-t", "halt", str(BENCH_CLIENTS_PL)])
        conn, _ = listening.accept()
        with conn:
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
            reader = conn.makefile("rb")
            started = time.perf_counter()
            for _ in range(round_trips):
                conn.sendall(b"ping\n")
                reader.readline()
            elapsed = time.perf_counter() - started
            reader.close()
        child.wait(30)
    return round_trips / elapsed


def bench_protocol(cycles: int = 20000, rounds: int = 5) -> list[Row]:
    """Decision cycles per second (block, looking_Qbo, reply, operator): decide.pl via
    pyswip and via swipl against the minimal client, `rounds` runs of each alternated
    (the order turned each round, so that all three see the same machine), medians;
    the bare ping-pong beside them."""
    import statistics

    clients = {"minimal client (swipl)": run_minimal, "decide.pl via pyswip": run_pyswip,
               "decide.pl via swipl": run_swipl}
    rates: dict[str, list[float]] = {name: [] for name in clients}
    for i in range(rounds):
        for name in list(clients) if i % 2 == 0 else reversed(clients):
            rates[name].append(_decision_cycles_per_s(clients[name], cycles))
    medians = {name: statistics.median(values) for name, values in rates.items()}
    ceiling = medians["minimal client (swipl)"]
    wire = _pingpong_round_trips_per_s(2 * cycles) / 2  # a cycle is two round trips
    rows = [Row("protocol", "ping-pong, the wire alone (2 round trips)", wire, "cycles/s"),
            Row("protocol", f"minimal client (swipl), median of {rounds}", ceiling, "cycles/s",
                "", ceiling / wire)]
    for name in ("decide.pl via pyswip", "decide.pl via swipl"):
        rate = medians[name]
        rows.append(Row("protocol", f"{name}, median of {rounds}", rate, "cycles/s",
                        ">= 0.85 of the minimal client", rate / ceiling,
                        rate / ceiling >= 0.85))
    return rows
