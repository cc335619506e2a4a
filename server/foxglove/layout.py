"""The Foxglove layout for an episode, built with the SDK's layout types and kept in
docs/foxglove/qbo-layout.json (a test checks that the file is what this builds).

    python -m server.foxglove.layout     # rewrite the file after changing the layout

A 3-D view following the robot (world, body outline true and believed, sonar cones), the
camera image with the recogniser's window, the log, and plots of the sonar ranges and
the odometry's heading error.
"""

from __future__ import annotations

import json
from pathlib import Path

import foxglove.layouts as fl

from server.foxglove.topics import BASE_FRAME, WORLD_FRAME

LAYOUT_FILE = Path(__file__).resolve().parents[2] / "docs" / "foxglove" / "qbo-layout.json"


def build_layout() -> fl.Layout:
    scene = fl.ThreeDeePanel(title="world (truth solid, odometry faint)", config=fl.ThreeDeeConfig(
        follow_tf=BASE_FRAME, fixed_frame=WORLD_FRAME, follow_mode="follow-position",
        topics={"/world": fl.BaseRendererSceneUpdateTopicSettings(visible=True),
                "/robot": fl.BaseRendererSceneUpdateTopicSettings(visible=True),
                "/sonar/front_left": fl.BaseRendererLaserScanTopicSettings(visible=True),
                "/sonar/front_right": fl.BaseRendererLaserScanTopicSettings(visible=True)}))
    camera = fl.ImagePanel(title="left eye, as the recogniser saw it", config=fl.ImageConfig(
        image_mode=fl.ImageModeConfig(
            image_topic="/camera/image",
            annotations={"/camera/detection": fl.ImageAnnotationSettings(visible=True)})))
    log = fl.LogPanel(title="operators, wire lines, events",
                      config=fl.LogConfig(topic_to_render="/log", show_name=True))
    sonars = fl.PlotPanel(title="sonar ranges (m)", config=fl.PlotConfig(paths=[
        fl.PlotSeries(value="/sonar/ranges.left_m", label="front left"),
        fl.PlotSeries(value="/sonar/ranges.right_m", label="front right")]))
    heading = fl.PlotPanel(title="heading error: truth - odometry (deg)", config=fl.PlotConfig(
        paths=[fl.PlotSeries(value="/heading_error.deg", label="heading error")]))
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=fl.SplitContainer(direction="column", items=[
            fl.SplitItem(proportion=3, content=scene),
            fl.SplitItem(proportion=1, content=log)])),
        fl.SplitItem(proportion=2, content=fl.SplitContainer(direction="column", items=[
            fl.SplitItem(proportion=2, content=camera),
            fl.SplitItem(proportion=1, content=sonars),
            fl.SplitItem(proportion=1, content=heading)]))]))


def layout_json() -> str:
    """The layout as the committed file holds it (indented, one trailing newline)."""
    return json.dumps(json.loads(build_layout().to_json()), indent=2) + "\n"


def main() -> None:
    LAYOUT_FILE.parent.mkdir(parents=True, exist_ok=True)
    LAYOUT_FILE.write_text(layout_json())
    print(f"wrote {LAYOUT_FILE}")


if __name__ == "__main__":
    main()
