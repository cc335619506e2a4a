"""A mission's goals in an evaluation: how each one ended, counted by place and kind.

results.csv's `goal_statuses` holds a mission's goals in order as `name:status`, with
NOT_TRIED for each goal after one not reached; summary.json's `goal_success` and
goal_success.png are both counted here.
"""

from __future__ import annotations

from server.actions.executor import EndStatus
from sim.looks import HOME

NOT_TRIED = "not_tried"  # a mission's goal after one not reached


def goal_success(rows: list[dict]) -> dict:
    """Per place in the missions (1st goal, 2nd, ...) and for targets and home apart:
    goals reached, of those the missions tried, of those planned (a goal after an
    unreached one is never tried)."""
    places: dict[int, list[int]] = {}
    kinds = {"target": [0, 0, 0], "home": [0, 0, 0]}
    for row in rows:
        for index, entry in enumerate(str(row.get("goal_statuses") or "").split()):
            goal, status = entry.split(":")
            for tally in (places.setdefault(index + 1, [0, 0, 0]),
                          kinds["home" if goal == HOME else "target"]):
                tally[0] += status == EndStatus.REACHED
                tally[1] += status != NOT_TRIED
                tally[2] += 1

    def shaped(tally: list[int]) -> dict:
        reached, tried, planned = tally
        return {"reached": reached, "tried": tried, "planned": planned,
                "success_rate": round(reached / planned, 4) if planned else None}

    return {"by_place": {f"goal {k}": shaped(places[k]) for k in sorted(places)},
            "targets": shaped(kinds["target"]), "home": shaped(kinds["home"])}
