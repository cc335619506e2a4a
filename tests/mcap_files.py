"""Reading an episode.mcap back, as a viewer would: every message decoded."""

from __future__ import annotations

import json
from pathlib import Path

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory


def read_mcap(path: Path) -> tuple[dict, dict[str, list[tuple[int, object]]]]:
    """({topic: schema name}, {topic: [(log time ns, decoded message), ...]}): protobuf
    messages decoded by their schema, JSON ones parsed."""
    protobuf = DecoderFactory()
    schemas: dict[str, str] = {}
    messages: dict[str, list[tuple[int, object]]] = {}
    with path.open("rb") as stream:
        reader = make_reader(stream)
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            schemas[channel.topic] = schema.name
            if channel.message_encoding == "json":
                decoded = json.loads(message.data)
            else:
                decoded = protobuf.decoder_for(channel.message_encoding, schema)(message.data)
            messages.setdefault(channel.topic, []).append((message.log_time, decoded))
    return schemas, messages
