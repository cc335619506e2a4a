"""`qbo serve --live`: the runs as they run, on Foxglove's WebSocket protocol.

One server per `qbo serve` process, on channels of its own: each run has a recorder
for the viewers here and, with --out, another for its MCAP file (server/actions/
watch.py's Observers feeds both), so that what the viewers do never reaches the file.

A viewer sees one session, whose clock only moves forward: run n's robot time 0 is
1 ms after the last message of run n-1 (a file's times still start at 0), each
run starts with an `run_start` event and with the world of the last one
cleared, and the server broadcasts the time of each control tick (the protocol's
`time` capability), so a viewer's clock follows robot time instead of its own wall
clock.  A viewer that subscribes late gets the scene (world, robot outline, fixed
frames) at once, and from then on what is logged; the recorder paces a simulated run
to robot time x `pace` so that a viewer sees it move (a ROS robot's own clock: None).
"""

from __future__ import annotations

from pathlib import Path

import foxglove
from foxglove import Capability
from foxglove.messages import (
    Log,
    LogLevel,
    SceneEntityDeletion,
    SceneEntityDeletionType,
    SceneUpdate,
)
from foxglove.websocket import ServerListener

from server.actions.watch import Observers
from server.foxglove.recorder import (
    FoxgloveRecorder,
    RunDescription,
    mcap_recorder,
    nanoseconds,
)
from server.foxglove.scene import timestamp
from server.foxglove.topics import Channels
from sim.errors import UsageError

SCENE_TOPICS = ("/world", "/robot")
DEFAULT_PORT = 8765  # Foxglove's default for a WebSocket connection
RUN_GAP_S = 0.001  # between the last message of a run and the next one's start


class LiveView(ServerListener):
    """A Foxglove WebSocket server on host:port (port 0: a free one); stop with close().

    It is the server's listener: the SDK calls every callback of ServerListener on it,
    from the server's thread; those it does not override (unsubscribe, parameters,
    client channels) do nothing, as the SDK's own defaults.  A listener without them
    made the SDK print "Callback failed" for each unsubscribe, a viewer's closing too.
    """

    def __init__(self, host: str, port: int, *, pace: float | None = 1.0):
        if pace is not None and not pace > 0:
            raise UsageError(f"--live-speed must be positive, got {pace}")
        self.pace = pace
        self.channels = Channels(foxglove.Context())
        self.runs = 0
        self._current: FoxgloveRecorder | None = None
        self._server = foxglove.start_server(name="qbo", host=host, port=port,
                                             context=self.channels.context,
                                             capabilities=[Capability.Time],
                                             server_listener=self)
        self.address = (host, self._server.port)

    def recorder(self, mcap_path: Path | None, description: RunDescription | None = None) \
            -> FoxgloveRecorder | Observers:
        """The next run's observer: the viewers' recorder, on the session's clock,
        and (with `mcap_path`) the file's own, described by `description`."""
        start_s = 0.0 if self._current is None else self._current.last_t_s + RUN_GAP_S
        self.runs += 1
        live = FoxgloveRecorder(self.channels, pace=self.pace, clock_offset_s=start_s,
                                on_time=self._server.broadcast_time)
        self._start_episode(start_s)
        self._current = live
        return live if mcap_path is None else \
            Observers(mcap_recorder(mcap_path, description), live)

    def _start_episode(self, t_s: float) -> None:
        """The last run's world cleared, and the start said, at session time t_s."""
        stamp, log_time = timestamp(t_s), nanoseconds(t_s)
        if self._current is not None:
            for topic in SCENE_TOPICS:
                self.channels[topic].log(SceneUpdate(deletions=[SceneEntityDeletion(
                    timestamp=stamp, type=SceneEntityDeletionType.All)]), log_time=log_time)
        event = {"kind": "run_start", "run": self.runs, "t_s": t_s}
        self.channels["/events"].log(event, log_time=log_time)
        self.channels["/log"].log(Log(timestamp=stamp, level=LogLevel.Info, name="qbo serve",
                                      message=f"run {self.runs} starts"),
                                  log_time=log_time)

    def on_subscribe(self, client, channel) -> None:
        """When a viewer subscribes to a channel: a scene topic gets the scene at once."""
        if channel.topic in SCENE_TOPICS and self._current is not None:
            self._current.send_scene()

    def close(self) -> None:
        self._server.stop()
