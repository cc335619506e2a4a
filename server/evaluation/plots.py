"""The evaluation's pictures: success rate per method and suite, the time-to-goal
distribution, every trajectory of a suite overlaid (one panel per method), for missions
the success of each goal by its place in the mission, and for graded worlds success
against the level and each measure of the layout (grades.py)."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from server.actions.pictures import save_figure
from server.evaluation.goals import goal_success
from server.evaluation.grades import graded_rows, graded_success
from server.evaluation.stats import wilson_interval


def draw_all(out: Path, rows: list[dict], paths: list[dict]) -> None:
    methods = list(dict.fromkeys(r["method"] for r in rows))
    groups = list(dict.fromkeys((r["suite"], r["noise"]) for r in rows))
    _success(out / "success_rate.png", rows, methods, groups)
    _time_to_goal(out / "time_to_goal.png", rows, methods, groups)
    for suite in dict.fromkeys(r["suite"] for r in rows):
        _trajectories(out / f"trajectories_{suite}.png", suite,
                      [p for p in paths if p["suite"] == suite], methods)
    missions = [r for r in rows if r["suite"] == "mission"]
    if missions:
        _goal_success(out / "goal_success.png", missions, methods)
    if graded_rows(rows):
        _graded(out / "graded.png", graded_success(rows, methods))


def _success(path: Path, rows, methods, groups) -> None:
    figure, axes = plt.subplots(figsize=(2.2 + 1.6 * len(groups), 4))
    width = 0.8 / len(methods)
    for m, method in enumerate(methods):
        rates, errors = [], [[], []]
        for suite, noise in groups:
            members = [r for r in rows if (r["method"], r["suite"], r["noise"])
                       == (method, suite, noise)]
            wins = sum(1 for r in members if r["reached"])
            rate = wins / len(members) if members else 0.0
            low, high = wilson_interval(wins, len(members))
            rates.append(100 * rate)
            errors[0].append(100 * max(0.0, rate - low))  # rounding can put low above 0/n
            errors[1].append(100 * max(0.0, high - rate))
        axes.bar([g + m * width for g in range(len(groups))], rates, width, yerr=errors,
                 capsize=2, label=method)
    axes.set_xticks([g + 0.4 - width / 2 for g in range(len(groups))],
                    [f"{suite}\nnoise {noise:g}" for suite, noise in groups])
    axes.set_ylabel("target reached (% of runs, 95 % CI;\nmissions: every goal)")
    axes.set_ylim(0, 105)
    axes.legend(fontsize=7, loc="lower left")
    save_figure(figure, path, dpi=110, bbox_inches="tight")


def _time_to_goal(path: Path, rows, methods, groups) -> None:
    figure, axes = plt.subplots(figsize=(2.2 + 1.6 * len(groups), 4))
    data, labels = [], []
    for suite, noise in groups:
        for method in methods:
            data.append([r["sim_time_s"] for r in rows if r["reached"] and
                         (r["method"], r["suite"], r["noise"]) == (method, suite, noise)])
            labels.append(f"{method}\n{suite} {noise:g}")
    axes.boxplot([d if d else [float("nan")] for d in data], tick_labels=labels)
    axes.tick_params(axis="x", labelsize=6, rotation=90)
    axes.set_ylabel("robot time to reach the target (s), reached runs")
    save_figure(figure, path, dpi=110, bbox_inches="tight")


def _trajectories(path: Path, suite: str, paths: list[dict], methods) -> None:
    figure, panels = plt.subplots(1, len(methods), figsize=(3.2 * len(methods), 3.4),
                                  squeeze=False, sharex=True, sharey=True)
    # a mission's or graded suite's panels frame its goals, 2 m round them: a lost
    # program drives on for tens of metres, off the panel
    places = [place for run in paths for place in run["goals"]] or [(0.0, 0.0)]
    frame = (min(x for x, _ in places) - 2, max(x for x, _ in places) + 2,
             min(y for _, y in places) - 2, max(y for _, y in places) + 2)
    for panel, method in zip(panels[0], methods, strict=True):
        for run in (p for p in paths if p["method"] == method):
            xs = [x for x, _ in run["path"]]
            ys = [y for _, y in run["path"]]
            panel.plot(xs, ys, lw=0.6, alpha=0.6, color="tab:green" if run["reached"]
                       else "tab:red")
            for x, y in run["goals"]:
                panel.plot(x, y, marker="*", color="tab:orange", ms=4)
        panel.plot(0, 0, marker="o", color="black", ms=4)
        panel.set_title(method, fontsize=9)
        panel.set_aspect("equal")
        if suite not in ("static", "dynamic"):
            panel.set_xlim(*frame[:2])
            panel.set_ylim(*frame[2:])
        else:
            panel.set_xlim(-1.5, 4.0)
            panel.set_ylim(-3.0, 3.0)
    panels[0][0].set_ylabel(f"{suite} suite: y (m); green reached, red not")
    save_figure(figure, path, dpi=110, bbox_inches="tight")


def _goal_success(path: Path, rows, methods) -> None:
    """Per method, the share of missions whose k-th goal was reached (the last: home)."""
    places = list(goal_success(rows)["by_place"])
    figure, axes = plt.subplots(figsize=(2.5 + 1.2 * len(places), 4))
    width = 0.8 / len(methods)
    for m, method in enumerate(methods):
        by_place = goal_success([r for r in rows if r["method"] == method])["by_place"]
        rates = [100 * (by_place[p]["success_rate"] or 0.0) if p in by_place else 0.0
                 for p in places]
        axes.bar([k + m * width for k in range(len(places))], rates, width, label=method)
    axes.set_xticks([k + 0.4 - width / 2 for k in range(len(places))], places)
    axes.set_ylabel("goal reached (% of the missions that have it;\nhome is each one's last)")
    axes.set_ylim(0, 105)
    axes.legend(fontsize=7, loc="lower left")
    save_figure(figure, path, dpi=110, bbox_inches="tight")



AXES = {"path_ratio": "path_ratio: shortest free path / straight line",
        "clearance_m": "clearance_m: the way's bottleneck (m)",
        "visible": "visible: the target in the start view", "sudden": "sudden obstacles"}


def _graded(path: Path, graded: dict) -> None:
    """Success (95 % CI) against the level, then against each measure's bins."""
    panels = [("level", [str(level) for level in graded["levels"]], "by_level"),
              *((measure, labels, measure) for measure, labels in graded["bins"].items())]
    figure, axes = plt.subplots(1, len(panels), figsize=(3.0 * len(panels), 3.6), sharey=True)
    count = len(graded["methods"])
    for axis, (name, labels, key) in zip(axes, panels, strict=True):
        for m, (method, counts) in enumerate(graded["methods"].items()):
            cells = [counts["by_level"][label] for label in labels] if key == "by_level" \
                else counts["by_measure"][key]
            xs = [i + (m - (count - 1) / 2) * 0.08 for i, c in enumerate(cells) if c["runs"]]
            rates = [100 * c["success_rate"] for c in cells if c["runs"]]
            errors = [[100 * max(0.0, c["success_rate"] - c["success_95ci"][0])
                       for c in cells if c["runs"]],
                      [100 * max(0.0, c["success_95ci"][1] - c["success_rate"])
                       for c in cells if c["runs"]]]
            axis.errorbar(xs, rates, yerr=errors, marker="o", ms=3, capsize=2, lw=1,
                          label=method)
        axis.set_xticks(range(len(labels)), labels, fontsize=7)
        axis.set_xlabel(AXES.get(name, name), fontsize=8)
        axis.set_ylim(-3, 103)
    axes[0].set_ylabel("target reached (% of runs, 95 % CI)")
    axes[0].legend(fontsize=7, loc="lower left")
    save_figure(figure, path, dpi=110, bbox_inches="tight")
