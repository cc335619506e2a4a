"""The pictures of a run's record, like the paper's Figs. 3 and 5.

trajectory.png: a top-down map: the targets (a mission's goals numbered in order,
home among them), the obstacles (those placed by an event hatched), the distractors,
the true path and the odometry path, numbered markers at the events.  figure.png:
third-person snapshots taken at the events, captioned like the panels of the paper's
figures.  Both use ground truth: they are for people, never for the decision program.
"""

from __future__ import annotations

import io
import math
import multiprocessing
import os
import pickle
import signal
import threading
from collections.abc import Callable
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt
from matplotlib.patches import Circle, Polygon
from PIL import Image, ImageDraw, ImageFont

from sim.geometry import world_from_odometry
from sim.host.files import write_atomically
from sim.host.lifetime import end_with_parent
from sim.looks import HOME, TARGET_COLOURS
from sim.scenario import Box, Scenario

CAPTIONS = {
    "start": "Initial state",
    "target_found": "Q.bo found target and went towards it",
    "target_found_again": "Q.bo found target again",
    "obstacle_placed": "an obstacle was put on the way",
    "obstacle_found": "Q.bo found obstacle",
    "target_lost": "Q.bo could not see target",
    "obstacle_avoided": "Q.bo avoided obstacle",
    "reached": "Q.bo reached a point in front of target",
}


# figure.png: the snapshots (rendered 480x360) at 2/3 in 320x280 px cells, composed by
# pixel (Pillow): as matplotlib axes, resampled and laid out, eight took 0.2-0.26 s
SNAPSHOTS_PER_ROW = 4
CELL_PX = (320, 280)  # (width, height)
SNAPSHOT_PX = (312, 234)
CAPTION_PX, TITLE_PX = 11, 14  # 8 and 10 points at 100 dpi, the map's sizes
CHILD_DRAWS_WITHIN_S = 120  # figure.png in a child of the drawing process: 0.1 s for 8 snapshots
# trajectory.png's margins (in), fixed: tight_layout took a quarter of the map's 0.2 s
# (experiment 1); the square map hangs from the top, its legend in the room below
MAP_MARGINS_IN = (0.8, 0.15, 0.15, 0.4)  # left, right, bottom, top
EVENTS_PER_COLUMN = 38  # lines of the events' legend a column holds at 7 points
# an event's number joined to its marker (5 points across) by a line from the marker's
# edge to 5 points short of the number's centre: matplotlib's default clips the line at
# the text's box instead, by a bisection in Python: 0.07-0.12 s of the 0.5 s a map took
# (9 events, experiment 1)
LEADER = {"arrowstyle": "-", "linewidth": 0.5, "patchA": None, "shrinkA": 5, "shrinkB": 2.5}


def _corners(box: Box) -> list[tuple[float, float]]:
    yaw = math.radians(box.yaw_deg)
    c, s = math.cos(yaw), math.sin(yaw)
    hx, hy = box.size[0] / 2, box.size[1] / 2
    return [(box.x + c * dx - s * dy, box.y + s * dx + c * dy)
            for dx, dy in ((hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy))]


def draw_trajectory(path: Path, scenario: Scenario, obstacles: list[tuple[Box, bool]],
                    track: list[tuple[float, float, float, float, float]],
                    events: list[dict], status: str) -> None:
    """`track`: (t, true x, true y, odometry x, odometry y); odometry drawn in the world
    frame through the start pose, which is where the odometry frame begins."""
    # the events' legend in columns beside the map, as many as its lines need
    columns = max(1, math.ceil(len(events) / EVENTS_PER_COLUMN))
    figure = plt.figure(figsize=(5.6 + 2.4 * columns, 6.4), dpi=100)
    width, height = figure.get_size_inches()
    left, right, bottom, top = MAP_MARGINS_IN
    # the legend's columns are places in the grid, not axes (an axes each, made and
    # cleared for its text alone, was 10 of the map's 140 ms)
    grid = figure.add_gridspec(1, 1 + columns, width_ratios=[5.6] + [2.4] * columns,
                               left=left / width, right=1 - right / width,
                               bottom=bottom / height, top=1 - top / height, wspace=0.05)
    axes = figure.add_subplot(grid[0, 0])
    for box, placed in obstacles:
        axes.add_patch(Polygon(_corners(box), closed=True, facecolor="#8c7b6b" if not placed
                               else "#5566aa", hatch="//" if placed else None,
                               edgecolor="black", alpha=0.8,
                               label="placed obstacle" if placed else "obstacle"))
    for d in scenario.distractors:
        axes.add_patch(Polygon(_corners(Box(d.x, d.y, d.size, d.yaw_deg)), closed=True,
                               facecolor="none", edgecolor=TARGET_COLOURS[d.colour][:3],
                               label=f"{d.colour} distractor"))
    for target in scenario.targets:
        colour = TARGET_COLOURS[target.name][:3]
        axes.add_patch(Circle(target.position, 0.1, facecolor=colour, edgecolor="white",
                              label="target" if len(scenario.targets) == 1
                              else f"target {target.name}"))
    reach = scenario.limits.reach_distance_m
    for number, goal in enumerate(scenario.goals, 1):
        place = scenario.goal_position(goal)
        colour = "black" if goal == HOME else TARGET_COLOURS[goal][:3]
        axes.add_patch(Circle(place, reach, fill=False, linestyle=":", edgecolor=colour))
        if scenario.is_mission:
            axes.text(place[0], place[1] - reach, f"goal {number}: {goal}", ha="center",
                      va="top", fontsize=7, color=colour)
    start = scenario.robot
    true_x = [p[1] for p in track]
    true_y = [p[2] for p in track]
    odometry = [world_from_odometry(start.x, start.y, start.yaw_deg, p[3], p[4]) for p in track]
    odo_x = [x for x, _ in odometry]
    odo_y = [y for _, y in odometry]
    axes.plot(true_x, true_y, color="black", linewidth=1.6, label="true path")
    axes.plot(odo_x, odo_y, color="#2277cc", linewidth=1.0, linestyle="--",
              label="odometry path")
    for number, event in enumerate(events, 1):
        axes.plot(event["x_m"], event["y_m"], "o", color="#ffaa00", markersize=5,
                  markeredgecolor="black")
        # numbers fan out around their marker: events at one place stay readable
        angle = 2.4 * number
        axes.annotate(str(number), (event["x_m"], event["y_m"]),
                      xytext=(12 * math.cos(angle), 12 * math.sin(angle)),
                      textcoords="offset points", ha="center", va="center", fontsize=7,
                      arrowprops=LEADER)
    lines = [f"{n}. {e['kind']} ({e['goal'] + ', ' if scenario.is_mission else ''}"
             f"decision {e['decision']})" for n, e in enumerate(events, 1)]
    for c in range(columns):
        place = grid[0, c + 1].get_position(figure)
        figure.text(place.x0, place.y1,
                    "\n".join(lines[c * EVENTS_PER_COLUMN:(c + 1) * EVENTS_PER_COLUMN]),
                    va="top", fontsize=7)
    handles, labels = axes.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    axes.legend(unique.values(), unique.keys(), loc="upper center", fontsize=7, ncol=3,
                bbox_to_anchor=(0.5, -0.14))
    places = [scenario.goal_position(goal) for goal in scenario.goals]
    xs = [*true_x, *odo_x, *(x + side * reach for x, _ in places for side in (-1, 1))] + \
        [x for box, _ in obstacles for x, _ in _corners(box)]
    ys = [*true_y, *odo_y, *(y + side * reach for _, y in places for side in (-1, 1))] + \
        [y for box, _ in obstacles for _, y in _corners(box)]
    centre = ((min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2)
    half = max(max(xs) - min(xs), max(ys) - min(ys), 2.0) / 2 + 0.3
    axes.set_xlim(centre[0] - half, centre[0] + half)
    axes.set_ylim(centre[1] - half, centre[1] + half)
    axes.set_aspect("equal", anchor="N")
    axes.set_xlabel("x (m, world)")
    axes.set_ylabel("y (m, world)")
    # y=1.0: where matplotlib's own placement puts it (no ticks on top), without the
    # search through the axes' decorations that placement makes: the same pixels, 6-10 ms
    # less of the map's 150 (24 alternated draws of experiment 1's map)
    axes.set_title(f"{scenario.name}, seed {scenario.seed}: {status}", y=1.0)
    # zlib's level 3, not Pillow's 6: 13 ms to encode, not 20, for 54 KB, not 51
    save_figure(figure, path, pil_kwargs={"compress_level": 3})


def draw_snapshots(path: Path, scenario: Scenario, snapshots: list[tuple[str, object]],
                   status: str) -> None:
    """`snapshots`: (caption key, RGB image), in the order they were taken; at most
    SNAPSHOTS_PER_ROW a row, each in a CELL_PX cell under its caption."""
    count = max(len(snapshots), 1)
    columns = min(count, SNAPSHOTS_PER_ROW)
    rows = math.ceil(count / columns)
    cell_w, cell_h = CELL_PX
    canvas = Image.new("RGB", (columns * cell_w, rows * cell_h), "white")
    pen = ImageDraw.Draw(canvas)
    caption, title = _font(CAPTION_PX), _font(TITLE_PX)
    for number, (key, image) in enumerate(snapshots):
        row, column = divmod(number, columns)
        top = (row + 1) * cell_h - 6 - SNAPSHOT_PX[1]
        shown = Image.fromarray(image).resize(SNAPSHOT_PX, Image.Resampling.BOX)
        canvas.paste(shown, (column * cell_w + (cell_w - SNAPSHOT_PX[0]) // 2, top))
        pen.text(((column + 0.5) * cell_w, top - 4), f"({number + 1}) {CAPTIONS.get(key, key)}",
                 fill="black", font=caption, anchor="md")
    pen.text((canvas.width / 2, 4), f"{scenario.name}, seed {scenario.seed}: {status}",
             fill="black", font=title, anchor="ma")
    buffer = io.BytesIO()
    canvas.save(buffer, format="png")
    write_atomically(path, buffer.getvalue())


def _font(size_px: int) -> ImageFont.FreeTypeFont:
    """matplotlib's own font (DejaVu Sans, its default), so that both pictures match."""
    return ImageFont.truetype(str(Path(matplotlib.get_data_path(), "fonts", "ttf",
                                       "DejaVuSans.ttf")), size_px)


def save_figure(figure, path: Path, **savefig_options) -> None:
    """A figure as a PNG file, written whole (sim/host/files.py); the figure is closed."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", **savefig_options)
    plt.close(figure)
    write_atomically(path, buffer.getvalue())


def draw_record(out_dir: Path, scenario: Scenario, obstacles: list[tuple[Box, bool]],
                track: list, events: list[dict],
                snapshots: Callable[[], list[tuple[str, object]]] | None,
                status: str) -> None:
    """trajectory.png and figure.png of one run, into its record folder, at once: the
    snapshots in a child forked from this process (matplotlib loaded, the snapshots in
    memory), the map here.  `snapshots` is called in the child, so that rendering the
    last of them overlaps the map; None: the run has none (its world renders in another
    process, a ROS node).  A server's exit waits for both, and its other core is idle
    by then."""
    drawing = reaper = None
    if snapshots is not None:
        drawing = multiprocessing.get_context("fork").Process(
            target=_draw_snapshots_in_child, name="qbo-snapshots",
            args=(out_dir / "figure.png", scenario, snapshots, status))
        drawing.start()
        # waited for as soon as it ends, not once the map is drawn: it was seen a zombie
        # for more than 0.5 s meanwhile (make test-loaded); only this thread waits for it
        reaper = threading.Thread(target=drawing.join, name="qbo-snapshots-reaper",
                                  daemon=True)
        reaper.start()
    try:
        draw_trajectory(out_dir / "trajectory.png", scenario, obstacles, track, events, status)
    finally:
        stuck = False
        if reaper is not None:
            reaper.join(CHILD_DRAWS_WITHIN_S)
            stuck = reaper.is_alive()
            if stuck:  # the server's exit would wait for it
                drawing.kill()
                reaper.join()
    if drawing is not None and drawing.exitcode != 0:  # a traceback of its own on stderr
        why = f"stuck for {CHILD_DRAWS_WITHIN_S} s: killed" if stuck \
            else f"exit code {drawing.exitcode}"
        raise RuntimeError(f"figure.png was not drawn ({why})")


def _draw_snapshots_in_child(path: Path, scenario: Scenario,
                             snapshots: Callable[[], list[tuple[str, object]]],
                             status: str) -> None:
    end_with_parent(os.getppid(), signal.SIGKILL)  # nothing to save if the drawing process dies
    draw_snapshots(path, scenario, snapshots(), status)


def draw_record_from(data_path: str,
                     snapshots: Callable[[], list[tuple[str, object]]] | None) -> None:
    """In the drawing process: draw_record on the run's data as PictureQueue.draw saved
    it and its snapshots; the file is removed, drawn or not."""
    try:
        with open(data_path, "rb") as data:
            out_dir, scenario, obstacles, track, events, status = pickle.load(data)
        draw_record(out_dir, scenario, obstacles, track, events, snapshots, status)
    finally:
        os.unlink(data_path)


def warm_up() -> None:
    """Draw a throwaway figure like a record's: matplotlib loads its fonts and fills its
    caches now, as the drawing process starts, and not in the first record's drawing,
    which the server's exit waits for (experiment 1's: 0.76 s cold, 0.60 s so, this
    taking 0.12 s)."""
    figure, axes = plt.subplots(figsize=(2, 2), dpi=50)
    axes.plot([0, 1], [0, 1], "o-")
    axes.annotate("1", (0, 0), xytext=(5, 5), textcoords="offset points", arrowprops=LEADER)
    axes.imshow([[[0, 0, 0]]], extent=(0, 1, 0, 1))
    axes.set_title("warm", fontsize=8)
    axes.legend(["path"], fontsize=7)
    figure.savefig(io.BytesIO(), format="png")
    plt.close(figure)
