"""`qbo bench --part protocol` measures every client it names: the rows' shape, not their
speed (speed goals are the bench's own rows, never a timed test)."""

from server.bench.protocol import bench_protocol


def test_every_client_gets_a_rate_and_a_cpu_cost_a_cycle():
    rows = bench_protocol(cycles=300, rounds=1)
    by_what = {row.what: row for row in rows}
    clients = ("minimal client (swipl)", "decide.pl via pyswip", "decide.pl via swipl")
    for client in clients:
        rate, cpu = by_what[f"{client}, median of 1"], by_what[f"{client}: client CPU a cycle"]
        assert rate.unit == "cycles/s" and rate.value > 0, rows
        assert cpu.unit == "us" and cpu.value > 0 and cpu.ratio > 0, rows
    assert by_what["minimal client (swipl): client CPU a cycle"].ratio == 1.0, rows
    assert sum(row.met is not None for row in rows) == 2, rows  # the two goals
