"""Reading an run.mcap back, as a viewer would: every message decoded."""

from __future__ import annotations

import json
import struct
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


def raw_messages(path: Path) -> list[tuple[str, int, bytes]]:
    """(topic, log time ns, payload) of every message, in log-time order."""
    with path.open("rb") as stream:
        return [(channel.topic, message.log_time, message.data) for _, channel, message
                in make_reader(stream).iter_messages(log_time_order=True)]


def recover_messages(path: Path) -> list[tuple[str, int]]:
    """(topic, log time ns) of every message a streaming read recovers from a file that
    may end anywhere (a recording killed outright): what its whole chunks and records
    hold, up to the first record that is cut short."""
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message
    from mcap.stream_reader import StreamReader

    topics: dict[int, str] = {}
    recovered = []
    with path.open("rb") as stream:
        try:
            for record in StreamReader(stream).records:
                if isinstance(record, Channel):
                    topics[record.id] = record.topic
                elif isinstance(record, Message):
                    recovered.append((topics[record.channel_id], record.log_time))
        except (McapError, EOFError, ValueError, struct.error):
            pass  # the end of what was written out
    return recovered
