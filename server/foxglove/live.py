"""`qbo serve --live`: the episodes as they run, on Foxglove's WebSocket protocol.

One server per `qbo serve` process, on one set of channels that every episode's
recorder logs on (and its MCAP file, with --out, records from).  Each episode's times
start again at robot time 0.  A viewer that subscribes late gets the scene (world and
robot outline) at once, and from then on what is logged: the recorder paces the
episode to robot time x `pace` so that a viewer sees it move.
"""

from __future__ import annotations

from pathlib import Path

import foxglove
from foxglove.websocket import ServerListener

from server.foxglove.recorder import FoxgloveRecorder
from server.foxglove.topics import Channels

SCENE_TOPICS = ("/world", "/robot")
DEFAULT_PORT = 8765  # Foxglove's default for a WebSocket connection


class LiveView(ServerListener):
    """A Foxglove WebSocket server on host:port (port 0: a free one); stop with close().

    It is the server's listener: the SDK calls every callback of ServerListener on it,
    from the server's thread; those it does not override (unsubscribe, parameters,
    client channels) do nothing, as the SDK's own defaults.  A listener without them
    made the SDK print "Callback failed" for each unsubscribe, a viewer's closing too.
    """

    def __init__(self, host: str, port: int, *, pace: float = 1.0):
        if not pace > 0:
            raise ValueError(f"--live-speed must be positive, got {pace}")
        self.pace = pace
        self.channels = Channels(foxglove.Context())
        self._current: FoxgloveRecorder | None = None
        self._server = foxglove.start_server(name="qbo", host=host, port=port,
                                             context=self.channels.context,
                                             server_listener=self)
        self.address = (host, self._server.port)

    def recorder(self, mcap_path: Path | None) -> FoxgloveRecorder:
        """The next episode's recorder (also writing `mcap_path` when given)."""
        self._current = FoxgloveRecorder(self.channels, mcap_path=mcap_path, pace=self.pace)
        return self._current

    def on_subscribe(self, client, channel) -> None:
        """When a viewer subscribes to a channel: a scene topic gets the scene at once."""
        if channel.topic in SCENE_TOPICS and self._current is not None:
            self._current.send_scene()

    def close(self) -> None:
        self._server.stop()
