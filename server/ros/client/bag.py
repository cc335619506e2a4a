"""A run's rosbag: what the server received from the robot and sent to it.

rosbag's own writer (Debian's python3-rosbag), fed by the robot's callbacks and commands
(server/ros/client/link.py) from several threads, hence the lock.  It writes
`run.bag.active` and renames it `run.bag` when closed, as `rosbag record` does: a run killed
outright leaves the .active file, which `rosbag reindex` repairs.  On a full disk a write
is a RecordError naming the bag (the run ends), and the bag is still closed and renamed.
"""

from __future__ import annotations

import contextlib
import os
import threading
from pathlib import Path
from typing import NamedTuple

import rosbag
import rospy

from sim.errors import RecordError
from sim.host.files import cannot_write


class Raw(NamedTuple):
    """A message as it came off the wire (a rospy.AnyMsg's bytes), of a known kind: it goes
    into the bag as it is, as `rosbag record` writes, neither read nor made again."""

    kind: type  # its message class: the type name, md5sum and definition for the bag
    data: bytes


class BagRecorder:
    """Lifecycle: construction opens the .active file (once); `write` from any thread,
    any number of times; `close` (once, later calls do nothing) renames it."""

    def __init__(self, path: Path):
        self.path = path
        self._active = path.with_name(path.name + ".active")
        self._lock = threading.Lock()
        self._bag: rosbag.Bag | None = rosbag.Bag(str(self._active), "w")
        self.messages = 0
        self.failed: str | None = None  # why a write failed (a full disk)

    def write(self, topic: str, message, stamp: rospy.Time) -> None:
        with self._lock:
            if self.failed is not None:  # once full, every later write says so again
                raise RecordError(self.failed)
            if self._bag is not None:
                try:
                    if isinstance(message, Raw):
                        kind = message.kind
                        self._bag.write(topic, (kind._type, message.data, kind._md5sum, kind),
                                        stamp, raw=True)
                    else:
                        self._bag.write(topic, message, stamp)
                except OSError as exc:
                    self.failed = str(cannot_write(self.path, exc))
                    raise RecordError(self.failed) from exc
                self.messages += 1

    def close(self) -> None:
        with self._lock:
            if self._bag is None:
                return
            bag, self._bag = self._bag, None
            with contextlib.suppress(OSError):  # a full disk: its index may be cut
                bag.close()
            os.replace(self._active, self.path)
