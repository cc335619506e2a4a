"""A run's rosbag: what the server received from the robot and sent to it.

rosbag's own writer (Debian's python3-rosbag), fed by the RosQbo's callbacks and commands
(server/ros/client/robot.py) from several threads, hence the lock.  It writes `run.bag.active`
and renames it `run.bag` when closed, as `rosbag record` does: a run killed outright
leaves the .active file, which `rosbag reindex` repairs.  `rosbag info run.bag` reads it.
"""

from __future__ import annotations

import os
import threading
from pathlib import Path

import rosbag
import rospy


class BagRecorder:
    """Lifecycle: construction opens the .active file (once); `write` from any thread,
    any number of times; `close` (once, later calls do nothing) renames it."""

    def __init__(self, path: Path):
        self.path = path
        self._active = path.with_name(path.name + ".active")
        self._lock = threading.Lock()
        self._bag: rosbag.Bag | None = rosbag.Bag(str(self._active), "w")
        self.messages = 0

    def write(self, topic: str, message, stamp: rospy.Time) -> None:
        with self._lock:
            if self._bag is not None:
                self._bag.write(topic, message, stamp)
                self.messages += 1

    def close(self) -> None:
        with self._lock:
            if self._bag is None:
                return
            self._bag.close()
            self._bag = None
            os.replace(self._active, self.path)
