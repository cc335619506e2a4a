"""Runs you can look at in Foxglove: each run as an MCAP file, and a live view.

topics (every channel, as data: topic, schema, what it carries), scene (the world and
the robot's outline as Foxglove primitives, the frame transforms), recorder (an
RunObserver that logs a run on the channels), live (the WebSocket server of
`qbo serve --live`), layout (the Foxglove layout file in docs/foxglove/).
"""
