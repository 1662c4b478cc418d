"""Write MCAP files with JSON channels (``message_encoding: json``) for the synthetic lab."""

from __future__ import annotations

import heapq
import json
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

from fwav_ident.atomic import open_binary

#: A message: (log time [s], JSON object, or raw bytes written verbatim).
Message = tuple[float, Mapping[str, Any] | bytes]

_SCHEMA = json.dumps({"type": "object"}).encode()


def write_mcap_json(path: Path | str, channels: Mapping[str, Iterable[Message]], *,
                    chunked: bool = True) -> Path:
    """Write one JSON channel per topic, messages merged in log-time order.

    Parameters
    ----------
    path : path-like
        Output file (overwritten).
    channels : dict
        ``{topic: [(log_time_s, message), ...]}`` with each topic's messages in time order;
        ``message`` is a dict (JSON-encoded here) or bytes (written as is, e.g. to test a reader
        on bad JSON). ``log_time_s`` becomes the MCAP ``log_time`` and ``publish_time`` [ns].
    chunked : bool
        Write chunks (zstd-compressed when the zstandard package is present) and a summary.

    Returns
    -------
    Path
        ``path``.
    """
    from mcap.writer import CompressionType, Writer

    path = Path(path)
    streams = []
    with open_binary(path) as fh:
        try:
            import zstandard  # noqa: F401
            compression = CompressionType.ZSTD
        except ImportError:
            compression = CompressionType.NONE
        writer = Writer(fh, compression=compression if chunked else CompressionType.NONE,
                        use_chunking=chunked)
        writer.start(profile="", library="fwav_ident.io.mcap_writer")
        for topic, msgs in channels.items():
            schema_id = writer.register_schema(name=topic.strip("/").replace("/", ".") or "root",
                                               encoding="jsonschema", data=_SCHEMA)
            channel_id = writer.register_channel(topic=topic, message_encoding="json",
                                                 schema_id=schema_id)
            streams.append(_stamped(msgs, channel_id))
        seq: dict[int, int] = {}
        for log_ns, channel_id, msg in heapq.merge(*streams, key=lambda x: x[0]):
            data = msg if isinstance(msg, bytes) else json.dumps(msg, separators=(",", ":")).encode()
            seq[channel_id] = seq.get(channel_id, 0) + 1
            writer.add_message(channel_id, log_time=log_ns, data=data, publish_time=log_ns,
                               sequence=seq[channel_id])
        writer.finish()
    return path


def _stamped(msgs: Iterable[Message], channel_id: int):
    """``(log_time_ns, channel_id, message)`` for one channel (binds ``channel_id`` now)."""
    for t, m in msgs:
        yield int(round(t * 1e9)), channel_id, m
