"""The Foxglove layout for a run, in two formats kept in docs/foxglove/ (a test checks that
the files are what this builds, and that every topic they name is one topics.py logs).

qbo-layout.json is built with the SDK's layout types (the SDK's and Foxglove's current
format); qbo-layout-lichtblick.json is the classic import format (`configById` and a
react-mosaic tree of binary splits, Lichtblick's `LayoutData`), which Lichtblick and
Foxglove Studio's earlier releases import.  `python -m server.foxglove.layout` rewrites
both after a change.  The layout: a 3-D view following the robot (world, body outline
true and believed, sonar cones), the camera image with the recogniser's window, the log,
and plots of the sonar ranges and the odometry's heading error.
"""

from __future__ import annotations

import json
from pathlib import Path

import foxglove.layouts as fl

from server.foxglove.topics import BASE_FRAME, WORLD_FRAME

LAYOUT_DIR = Path(__file__).resolve().parents[2] / "docs" / "foxglove"
LAYOUT_FILE = LAYOUT_DIR / "qbo-layout.json"
CLASSIC_LAYOUT_FILE = LAYOUT_DIR / "qbo-layout-lichtblick.json"
SCENE_TITLE = "world (truth solid, odometry faint)"
CAMERA_TITLE = "left eye, as the recogniser saw it"
LOG_TITLE = "operators, wire lines, events"
SONARS_TITLE, HEADING_TITLE = "sonar ranges (m)", "heading error: truth - odometry (deg)"
SCENE_TOPICS = ("/world", "/robot", "/sonar/front_left", "/sonar/front_right")
SONAR_SERIES = (("/sonar/ranges.left_m", "front left"), ("/sonar/ranges.right_m", "front right"))
HEADING_SERIES = (("/heading_error.deg", "heading error"),)


def build_layout() -> fl.Layout:
    scene = fl.ThreeDeePanel(title=SCENE_TITLE, config=fl.ThreeDeeConfig(
        follow_tf=BASE_FRAME, fixed_frame=WORLD_FRAME, follow_mode="follow-position",
        topics={"/world": fl.BaseRendererSceneUpdateTopicSettings(visible=True),
                "/robot": fl.BaseRendererSceneUpdateTopicSettings(visible=True),
                "/sonar/front_left": fl.BaseRendererLaserScanTopicSettings(visible=True),
                "/sonar/front_right": fl.BaseRendererLaserScanTopicSettings(visible=True)}))
    camera = fl.ImagePanel(title=CAMERA_TITLE, config=fl.ImageConfig(
        image_mode=fl.ImageModeConfig(
            image_topic="/camera/image", calibration_topic="/camera/calibration",
            annotations={"/camera/detection": fl.ImageAnnotationSettings(visible=True)})))
    log = fl.LogPanel(title=LOG_TITLE, config=fl.LogConfig(topic_to_render="/log",
                                                           show_name=True))
    sonars = fl.PlotPanel(title=SONARS_TITLE, config=fl.PlotConfig(paths=[
        fl.PlotSeries(value=value, label=label) for value, label in SONAR_SERIES]))
    heading = fl.PlotPanel(title=HEADING_TITLE, config=fl.PlotConfig(paths=[
        fl.PlotSeries(value=value, label=label) for value, label in HEADING_SERIES]))
    return fl.Layout(content=fl.SplitContainer(direction="row", items=[
        fl.SplitItem(proportion=3, content=fl.SplitContainer(direction="column", items=[
            fl.SplitItem(proportion=3, content=scene),
            fl.SplitItem(proportion=1, content=log)])),
        fl.SplitItem(proportion=2, content=fl.SplitContainer(direction="column", items=[
            fl.SplitItem(proportion=2, content=camera),
            fl.SplitItem(proportion=1, content=sonars),
            fl.SplitItem(proportion=1, content=heading)]))]))


def build_classic_layout() -> dict:
    """The same panels in the classic format: panel ids `Type!name`, each panel's
    config under configById (Lichtblick's panel configs: ThreeDeeRender's RendererConfig,
    the Image panel's imageMode, the Log panel, "RosOut", and the Plot's paths), and
    the layout as nested binary splits (splitPercentage: the first's share)."""
    def plot(series) -> dict:
        return {"paths": [{"value": value, "label": label, "enabled": True,
                           "timestampMethod": "receiveTime"} for value, label in series],
                "showLegend": True, "xAxisVal": "timestamp"}

    config_by_id = {
        "3D!scene": {"followTf": BASE_FRAME, "followMode": "follow-position",
                     "topics": {topic: {"visible": True} for topic in SCENE_TOPICS},
                     "scene": {}, "transforms": {}, "layers": {}},
        "Image!camera": {"imageMode": {"imageTopic": "/camera/image",
                                       "calibrationTopic": "/camera/calibration",
                                       "annotations": {"/camera/detection": {"visible": True}}}},
        "RosOut!log": {"topicToRender": "/log", "searchTerms": [], "minLogLevel": 1},
        "Plot!sonars": plot(SONAR_SERIES),
        "Plot!heading": plot(HEADING_SERIES),
    }
    titles = {"3D!scene": SCENE_TITLE, "Image!camera": CAMERA_TITLE, "RosOut!log": LOG_TITLE,
              "Plot!sonars": SONARS_TITLE, "Plot!heading": HEADING_TITLE}
    for panel, title in titles.items():
        config_by_id[panel]["foxglovePanelTitle"] = title  # the panel's title in both apps
    return {
        "configById": config_by_id,
        "globalVariables": {}, "userNodes": {},
        "playbackConfig": {"speed": 1.0},
        "layout": {"direction": "row", "splitPercentage": 60,
                   "first": {"direction": "column", "splitPercentage": 75,
                             "first": "3D!scene", "second": "RosOut!log"},
                   "second": {"direction": "column", "splitPercentage": 50,
                              "first": "Image!camera",
                              "second": {"direction": "column", "splitPercentage": 50,
                                         "first": "Plot!sonars", "second": "Plot!heading"}}},
    }


def layout_json() -> str:
    """The SDK-format layout as the committed file holds it (indented, one newline)."""
    return json.dumps(json.loads(build_layout().to_json()), indent=2) + "\n"


def classic_layout_json() -> str:
    """The classic layout as its committed file holds it."""
    return json.dumps(build_classic_layout(), indent=2) + "\n"


def main() -> None:
    LAYOUT_DIR.mkdir(parents=True, exist_ok=True)
    LAYOUT_FILE.write_text(layout_json())
    CLASSIC_LAYOUT_FILE.write_text(classic_layout_json())
    print(f"wrote {LAYOUT_FILE} and {CLASSIC_LAYOUT_FILE}")


if __name__ == "__main__":
    main()
