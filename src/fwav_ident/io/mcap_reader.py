"""MCAP flight logs: JSON channels (``message_encoding: json``) and ROS 2 CDR BatteryState.

The file is read front to back with mcap's non-seeking ``StreamReader``, so a file cut off before
its footer (a recorder that lost power) still yields every complete record before the damage.
Messages are decoded only on the topics the signal sources need. The clock is each message's
``log_time`` (nanoseconds, converted to seconds as written by the recorder).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fwav_ident.exceptions import Problem
from fwav_ident.io import ReadResult
from fwav_ident.io.flight_common import (
    Override,
    check_file,
    fail,
    finish,
    override_missing,
    parse_overrides,
    plan_sources,
    to_canonical,
    warn,
)

ROS_BATTERY = "sensor_msgs/msg/BatteryState"


@dataclass(frozen=True)
class Source:
    """A topic and a (dotted) field of its messages; ``sign`` flips the ROS current convention."""

    topic: str
    field: str
    unit: str | None = None   # None: canonical SI
    encoding: str = "json"    # "json" or "ros2"
    sign: float = 1.0

    def describe(self) -> str:
        return f"{self.topic} {self.field}" + (" (ROS 2 BatteryState)" if self.encoding == "ros2" else "")


#: Default sources per canonical signal (docs/data-contract.md section 4).
DEFAULT_SOURCES: dict[str, tuple[Source, ...]] = {
    "voltage_V": (Source("/battery", "voltage"), Source("/battery", "voltage", encoding="ros2")),
    "current_A": (Source("/battery", "current"), Source("/battery", "current", encoding="ros2", sign=-1.0)),
    "roll_rad": (Source("/attitude", "roll"),),
    "pitch_rad": (Source("/attitude", "pitch"),),
    "yaw_rad": (Source("/attitude", "yaw"),),
    "heading_rad": (Source("/air_data", "heading"),),
    "airspeed_m_s": (Source("/air_data", "airspeed"),),
    "altitude_m": (Source("/air_data", "altitude"),),
    "climb_m_s": (Source("/air_data", "climb"),),
    "plunge_left_rad": (Source("/wing/plunge", "left"),),
    "plunge_right_rad": (Source("/wing/plunge", "right"),),
}


def read_mcap(path: Path | str, signals: Mapping[str, Any] | None = None) -> ReadResult:
    """Read an MCAP flight log into the long-format flight table.

    Parameters
    ----------
    path : path-like
        The ``.mcap`` file (chunked or not, compressed or not).
    signals : dict, optional
        Sidecar ``signals:`` overrides ``{key: {topic, field, unit, scale, offset}}``; ``field``
        may be dotted (``state.voltage``) for nested JSON objects.

    Returns
    -------
    ReadResult
        Table ``time_s, signal, value`` (``log_time`` [s]); info adds ``truncated``,
        ``undecodable_messages`` per topic, ``bad_packets`` and ``channels`` (topics present).

    Raises
    ------
    LogRejected
        ``empty_file``, ``unreadable`` (not MCAP / nothing readable), ``no_flight_signals``,
        ``undecodable_messages`` (nothing usable decodes), ``bad_signal_override``.
    """
    path = Path(path)
    check_file(path)
    problems: list[Problem] = []
    overrides = parse_overrides(signals, path)
    topics, raw, schemas, damage = _scan(path)
    channels = sorted(topics)
    if damage is not None:
        problems.append(warn(path, "truncated", f"file ends or breaks before the MCAP footer "
                             f"({damage}); read the {sum(len(v) for v in raw.values())} messages "
                             "before the damage (expected a complete MCAP file ending in a footer)"))
    plans = _plan(overrides, topics, path, problems)
    series, undecodable = _decode(plans, topics, _Decoded(raw, schemas), overrides, path, problems)
    info: dict[str, Any] = {"format": "mcap", "truncated": damage is not None,
                            "undecodable_messages": undecodable,
                            "bad_packets": sum(undecodable.values()),
                            "clock": "MCAP log_time"}
    for topic, n in undecodable.items():
        problems.append(warn(path, "undecodable_messages", f"{n} of {len(raw[topic])} messages on "
                             f"{topic} could not be decoded as {topics[topic][0]} (expected numbers "
                             "in the fields the signals use); skipped", column=topic))
    if not series and any(undecodable.values()):
        raise fail(path, "undecodable_messages", "no flight signal could be decoded from "
                   f"{', '.join(undecodable)}; expected {topics[next(iter(undecodable))][0]} "
                   "messages with numeric fields", problems)
    expected = {s: " or ".join(c.describe() for c in cands) for s, cands in plans.items()}
    return finish(path, series, problems, info, channels, expected)


def _scan(path: Path):
    """Read all records: ``(topics, messages, schemas, damage)``.

    ``topics`` maps topic -> (message encoding, schema name), ``messages`` topic -> :class:`_Raw`
    (the log times, payloads and Channel records of its messages, in file order), ``schemas`` id ->
    Schema record.

    ``damage`` is None for a complete file, else a description of where reading stopped.
    """
    from mcap.exceptions import InvalidMagic
    from mcap.records import Channel, Footer, Header, Message, Schema
    from mcap.stream_reader import StreamReader

    schemas: dict[int, Any] = {}
    topics: dict[str, tuple[str, str]] = {}
    raw: dict[str, _Raw] = {}
    # channel id -> the append methods of its topic's lists and the index of its Channel record in
    # ``versions`` (a channel id may be defined again): the per-message work is three appends of
    # atoms (ints, bytes), which the garbage collector does not traverse
    sinks: dict[int, tuple] = {}
    versions: list[Any] = []
    footer = header = False
    damage = None
    with path.open("rb") as fh:
        reader = StreamReader(fh, record_size_limit=path.stat().st_size + 1024)
        try:
            for rec in reader.records:
                if isinstance(rec, Message):
                    sink = sinks.get(rec.channel_id)
                    if sink is not None:
                        sink[0](rec.log_time)
                        sink[1](rec.data)
                        sink[2](sink[3])
                elif isinstance(rec, Channel):
                    sch = schemas.get(rec.schema_id)
                    topics.setdefault(rec.topic, (rec.message_encoding, sch.name if sch else ""))
                    r = raw.setdefault(rec.topic, _Raw([], [], []))
                    versions.append(rec)
                    sinks[rec.id] = (r.times.append, r.datas.append, r.channels.append,
                                     len(versions) - 1)
                elif isinstance(rec, Schema):
                    schemas[rec.id] = rec
                elif isinstance(rec, Footer):
                    footer = True
                elif isinstance(rec, Header):
                    header = True
        except Exception as exc:  # noqa: BLE001 - mcap, struct and zstd errors alike mark damage
            what = f"{type(exc).__name__}: {exc}".rstrip(": ")
            if isinstance(exc, InvalidMagic) or not header:
                raise fail(path, "unreadable", f"not a readable MCAP file ({what}); expected the "
                           "MCAP magic and a header record") from exc
            if not topics:
                raise fail(path, "truncated", f"file breaks off before any complete channel "
                           f"({what}); nothing usable (expected channel and message records, "
                           "complete chunks)") from exc
            damage = what
    if damage is None and not footer:
        damage = "no footer record"
    for r in raw.values():
        r.versions = versions
    return topics, raw, schemas, damage


@dataclass
class _Raw:
    """The undecoded messages of one topic, in file order (parallel lists)."""

    times: list[int]          # log_time [ns]
    datas: list[bytes]        # payloads
    channels: list[int]       # each message's channel, an index into ``versions``
    versions: list[Any] | None = None   # the Channel records in file order

    def __len__(self) -> int:
        return len(self.times)


def _plan(overrides: Mapping[str, Override], topics: Mapping[str, tuple[str, str]], path: Path,
          problems: list[Problem]) -> dict[str, tuple[Source, ...]]:
    def resolve(ov: Override) -> tuple[Source | None, str]:
        if ov.topic is None:
            return None, "an MCAP log has topics, not MESSAGE.field sources"
        if ov.topic not in topics:
            return None, f"no topic {ov.topic}"
        enc = "ros2" if topics[ov.topic][0] == "cdr" else "json"
        return Source(ov.topic, ov.field or "", ov.unit, enc), ""

    return plan_sources(overrides, DEFAULT_SOURCES, path, problems, resolve)


def _applies(src: Source, topics: Mapping[str, tuple[str, str]], default: bool) -> bool:
    if src.topic not in topics:
        return False
    enc, schema = topics[src.topic]
    if src.encoding == "json":
        return enc == "json"
    return enc == "cdr" and (not default or schema == ROS_BATTERY)


def _get(obj: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        obj = obj.get(part) if isinstance(obj, dict) else getattr(obj, part, None)
        if obj is None:
            return None
    return obj


class _Decoded:
    """Per-topic decoded messages, decoded once and shared by the signals that use the topic."""

    def __init__(self, raw: Mapping[str, list], schemas: Mapping[int, Any]):
        self.raw = raw
        self.schemas = schemas
        self.cache: dict[str, tuple[np.ndarray, list]] = {}
        self.undecodable: dict[str, int] = {}
        self._factory = None

    def get(self, topic: str, encoding: str) -> tuple[np.ndarray, list]:
        if topic not in self.cache:
            r = self.raw[topic]
            if encoding == "json":
                times, objs, bad = _json_objects(r.times, r.datas)
            else:
                times, objs, bad = [], [], 0
                for log_time, data, cv in zip(r.times, r.datas, r.channels, strict=True):
                    try:
                        obj = self._ros(data, r.versions[cv])
                    except Exception:  # noqa: BLE001 - any decoder failure: an undecodable message
                        bad += 1
                        continue
                    times.append(log_time)
                    objs.append(obj)
            if bad:
                self.undecodable[topic] = bad
            self.cache[topic] = (np.asarray(times, dtype=np.float64) * 1e-9, objs)
        return self.cache[topic]

    def _ros(self, data: bytes, ch) -> Any:
        if self._factory is None:
            from mcap_ros2.decoder import DecoderFactory

            self._factory = DecoderFactory()
        fn = self._factory.decoder_for(ch.message_encoding, self.schemas.get(ch.schema_id))
        if fn is None:
            raise ValueError(f"no ROS 2 decoder for {ch.topic}")
        return fn(data)


def _json_object(data: bytes) -> dict:
    obj = json.loads(data)
    if not isinstance(obj, dict):
        raise ValueError("JSON message is not an object")
    return obj


#: The scanner of a default :class:`json.JSONDecoder` (the one :func:`json.loads` uses).
_SCAN_ONCE = json.JSONDecoder().scan_once


def _json_objects(times: list[int], datas: list[bytes]) -> tuple[list[int], list[dict], int]:
    """Decode JSON-object payloads: ``(times of the decoded, objects, number undecodable)``.

    The result is that of :func:`_json_object` on each payload. Most payloads take a fast path:
    strict UTF-8, then the decoder's scanner from the first character, accepted only when the
    value is an object spanning the whole payload. Any other payload (leading or trailing
    whitespace, a byte-order mark, UTF-16/32, surrogates, bad JSON) goes through ``json.loads``
    itself, so every payload gets exactly the verdict and value ``json.loads`` gives it. A
    payload the fast path accepts has no NUL and no BOM, so ``json.loads`` would read it as the
    same UTF-8 text and scan it the same way.
    """
    scan = _SCAN_ONCE
    kept, objs, bad = [], [], 0
    for t, data in zip(times, datas, strict=True):
        try:
            text = data.decode()
            obj, end = scan(text, 0)
            if end != len(text) or type(obj) is not dict:
                raise ValueError(end)
        except Exception:  # noqa: BLE001 - not the common shape: json.loads decides
            try:
                obj = _json_object(data)
            except Exception:  # noqa: BLE001 - any decoder failure is an undecodable message
                bad += 1
                continue
        kept.append(t)
        objs.append(obj)
    return kept, objs, bad


def _decode(plans, topics, decoded: _Decoded, overrides, path, problems):
    series: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for signal, cands in plans.items():
        ov = overrides.get(signal)
        has_override = ov is not None and len(cands) > len(DEFAULT_SOURCES[signal])
        for i, src in enumerate(cands):
            use_ov = has_override and i == 0
            if not _applies(src, topics, default=not use_ov):
                continue
            t, objs = decoded.get(src.topic, src.encoding)
            if src.encoding == "json" and "." not in src.field:
                fields = [o.get(src.field) for o in objs]
            else:
                fields = [_get(o, src.field) for o in objs]
            try:   # fast path: all numbers (None becomes NaN)
                vals = np.array(fields, dtype=np.float64)
            except (TypeError, ValueError):
                vals = np.array([_number(v) for v in fields], dtype=np.float64)
            ok = ~np.isnan(vals)
            n_text = 0 if ok.all() else sum(
                1 for v, good in zip(fields, ok, strict=True) if not good and _is_text(v))
            if n_text:
                problems.append(warn(path, "non_numeric_values", f"{signal}: {n_text} messages on "
                                     f"{src.topic} have a non-numeric {src.field!r}; skipped",
                                     column=signal))
            if not ok.any():
                if use_ov:
                    default = " or ".join(s.describe() for s in DEFAULT_SOURCES[signal])
                    problems.append(override_missing(path, ov, default, f"no numeric field "
                                                     f"{src.field!r} on {src.topic}"))
                continue
            values = to_canonical(vals[ok] * src.sign, src.unit, signal, ov if use_ov else None,
                                  path, problems)
            order = np.argsort(t[ok], kind="stable")   # MCAP files need not be in log-time order
            series[signal] = (t[ok][order], values[order])
            break
    return series, decoded.undecodable


def _is_text(v: Any) -> bool:
    return isinstance(v, str | bytes | bool)


def _number(v: Any) -> float:
    """A JSON/ROS field as float; NaN when absent, ``null``, NaN or not a number."""
    if v is None or _is_text(v):
        return np.nan
    try:
        return float(v)
    except (TypeError, ValueError):
        return np.nan
