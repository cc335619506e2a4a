"""`--part protocol`: decision cycles per second over the wire: decide.pl (through pyswip
and swipl) against the least client that speaks the protocol as it does
(prolog/bench_clients.pl's minimal_client/2, its ceiling), and a bare swipl ping-pong (the wire's);
with each client's CPU a cycle, the cost the client itself adds.
"""

from __future__ import annotations

import resource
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


def _decision_cycles(run_client: Callable[[str, int], None], cycles: int, *,
                     in_this_thread: bool) -> tuple[float, float]:
    """`cycles` decisions against a replay whose actions take no time: cycles per second,
    and the client's CPU microseconds a cycle, a quieter measure than the rate on a
    shared machine.  The CPU is this thread's for a client that runs in it (pyswip's
    embedded Prolog), else the swipl child's, its start-up included (about 105 ms, 5 us
    a cycle at 20,000)."""
    executor = ReplayExecutor([BENCH_BLOCK], BENCH_LOOKS, cycle=True)
    children, thread = resource.getrusage(resource.RUSAGE_CHILDREN), time.thread_time()
    with EpisodeThread([executor], max_decisions=cycles, join_timeout_s=60) as served, \
            silenced(1):
        run_client(*served.address)  # decide.pl logs six lines a cycle (swipl inherits)
    if in_this_thread:
        cpu_s = time.thread_time() - thread
    else:
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu_s = after.ru_utime - children.ru_utime + after.ru_stime - children.ru_stime
    return cycles / (executor.finished_s - executor.first_sensed_s), cpu_s / cycles * 1e6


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
    the bare ping-pong beside them; and each client's CPU a cycle, which a busy machine
    moves less than the rates."""
    import statistics

    clients = {"minimal client (swipl)": run_minimal, "decide.pl via pyswip": run_pyswip,
               "decide.pl via swipl": run_swipl}
    runs: dict[str, list[tuple[float, float]]] = {name: [] for name in clients}
    for i in range(rounds):
        for name in list(clients) if i % 2 == 0 else reversed(clients):
            runs[name].append(_decision_cycles(clients[name], cycles,
                                               in_this_thread=clients[name] is run_pyswip))
    rates = {name: statistics.median(rate for rate, _ in done) for name, done in runs.items()}
    cpus = {name: statistics.median(cpu for _, cpu in done) for name, done in runs.items()}
    minimal = "minimal client (swipl)"
    ceiling = rates[minimal]
    wire = _pingpong_round_trips_per_s(2 * cycles) / 2  # a cycle is two round trips
    rows = [Row("protocol", "ping-pong, the wire alone (2 round trips)", wire, "cycles/s"),
            Row("protocol", f"{minimal}, median of {rounds}", ceiling, "cycles/s",
                "", ceiling / wire)]
    for name in ("decide.pl via pyswip", "decide.pl via swipl"):
        rate = rates[name]
        rows.append(Row("protocol", f"{name}, median of {rounds}", rate, "cycles/s",
                        ">= 0.85 of the minimal client", rate / ceiling,
                        rate / ceiling >= 0.85))
    # the ratio: the minimal client's CPU over this client's, the share of its work that
    # the protocol itself needs
    rows += [Row("protocol", f"{name}: client CPU a cycle", cpus[name], "us", "",
                 cpus[minimal] / cpus[name]) for name in clients]
    return rows
