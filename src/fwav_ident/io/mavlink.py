"""MAVLink telemetry logs (``.tlog``): ground-station recordings of a MAVLink 2 stream.

A tlog is a sequence of ``8-byte big-endian host time [us] + MAVLink packet``. The file is opened
with pymavlink's reader classes directly (``mavutil.mavmmaplog``, falling back to the sequential
``mavutil.mavlogfile``), never with ``mavutil.mavlink_connection``, which executes files whose path
contains ``/bin/`` and opens sockets for names with ``:``. Only the message types the signal
sources need are decoded (pymavlink's ``type=`` filter skips the rest through its offset index).

Clocks (docs/data-contract.md section 4): the reference is the vehicle's ``time_boot_ms``. Messages
without it (SYS_STATUS, BATTERY_STATUS, VFR_HUD) are moved from the host clock onto it by the
median of ``host - time_boot_ms`` over the messages that carry both. See docs/flight-readers.md.
"""

from __future__ import annotations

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
    import_mavutil,
    override_missing,
    parse_overrides,
    plan_sources,
    to_canonical,
    warn,
)


@dataclass(frozen=True)
class Source:
    """Where a canonical signal lives in a MAVLink stream."""

    msg: str
    field: str
    unit: str | None = None      # None: the unit pymavlink's message definition gives
    name: str | None = None      # NAMED_VALUE_FLOAT / NAMED_VALUE_INT name
    instance: int | None = None  # BATTERY_STATUS id

    def describe(self) -> str:
        extra = f" name {self.name}" if self.name else ""
        extra += f" id {self.instance}" if self.instance is not None else ""
        return f"{self.msg}.{self.field}{extra}"


#: Default sources per canonical signal, in order of preference (docs/data-contract.md section 4).
DEFAULT_SOURCES: dict[str, tuple[Source, ...]] = {
    "voltage_V": (Source("BATTERY_STATUS", "voltages", instance=0), Source("SYS_STATUS", "voltage_battery")),
    "current_A": (Source("BATTERY_STATUS", "current_battery", instance=0), Source("SYS_STATUS", "current_battery")),
    "roll_rad": (Source("ATTITUDE", "roll"),),
    "pitch_rad": (Source("ATTITUDE", "pitch"),),
    "yaw_rad": (Source("ATTITUDE", "yaw"),),
    "heading_rad": (Source("VFR_HUD", "heading"),),
    "airspeed_m_s": (Source("VFR_HUD", "airspeed"),),
    "altitude_m": (Source("VFR_HUD", "alt"),),
    "climb_m_s": (Source("VFR_HUD", "climb"),),
    "plunge_left_rad": (Source("NAMED_VALUE_FLOAT", "value", unit="rad", name="PLUNGE_L"),),
    "plunge_right_rad": (Source("NAMED_VALUE_FLOAT", "value", unit="rad", name="PLUNGE_R"),),
}

#: Messages always decoded because they carry ``time_boot_ms`` for the host -> vehicle offset.
CLOCK_TYPES = frozenset({"ATTITUDE", "SYSTEM_TIME"})
_NAMED = frozenset({"NAMED_VALUE_FLOAT", "NAMED_VALUE_INT"})
_INVALID = {("SYS_STATUS", "voltage_battery"): 65535, ("SYS_STATUS", "current_battery"): -1,
            ("BATTERY_STATUS", "current_battery"): -1}
_CELL_INVALID = 65535
#: Frames decoded up front to decide whether the file is MAVLink at all.
_PROBE_FRAMES = 32


def read_tlog(path: Path | str, signals: Mapping[str, Any] | None = None) -> ReadResult:
    """Read a MAVLink 2 telemetry log into the long-format flight table.

    Parameters
    ----------
    path : path-like
        The ``.tlog`` file (any name: ``/bin/`` or spaces in the path are harmless).
    signals : dict, optional
        The sidecar ``signals:`` overrides, ``{key: {source: "MSG.field", instance, unit, scale,
        offset}}``; ``NAMED_VALUE_FLOAT.<NAME>`` selects a named value, ``instance`` the
        BATTERY_STATUS id.

    Returns
    -------
    ReadResult
        Table ``time_s, signal, value`` (vehicle clock [s], canonical name, SI value); info adds
        ``bad_packets``, ``truncated``, ``clock`` and ``channels`` (message types present).

    Raises
    ------
    LogRejected
        ``empty_file``, ``unreadable`` (no valid MAVLink packet), ``no_flight_signals``,
        ``bad_signal_override``, ``unknown_field``, ``unknown_unit``, ``time_backwards``.
    """
    path = Path(path)
    check_file(path)
    problems: list[Problem] = []
    overrides = parse_overrides(signals, path)
    mavutil = import_mavutil()
    data = path.read_bytes()
    framing = scan_framing(data)
    if _count_valid(mavutil, data, framing["offsets"][:_PROBE_FRAMES]) == 0:
        raise fail(path, "unreadable", f"no valid MAVLink packet found ({len(framing['offsets'])} "
                   "candidate frames, none passes its CRC); expected a telemetry log of 8-byte "
                   "timestamps followed by MAVLink packets")
    log, reader_kind = _open(mavutil, path)
    try:
        present = sorted(n for n, i in log.name_to_id.items() if log.counts.get(i, 0) > 0) \
            if reader_kind == "mavmmaplog" else None
        plans = _plan(overrides, present, path, problems)
        wanted = {src.msg for cands in plans.values() for src in cands} | CLOCK_TYPES
        msgs, bad, bad_reason, seen = _collect(log, reader_kind, wanted)
    finally:
        log.close()
    channels = present if present is not None else sorted(seen)
    info: dict[str, Any] = {"format": "tlog", "reader": reader_kind,
                            "bad_packets": bad + framing["junk_runs"], "truncated": framing["truncated"]}
    _framing_problems(path, framing, bad, bad_reason, len(data), problems)
    clock = _estimate_clock(msgs, path, problems)
    info["clock"] = {k: v for k, v in clock.items() if k != "shift"}
    series: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    cache: dict = {}   # (message, name, instance) -> (selected messages, their times)
    for signal, cands in plans.items():
        got = _first_usable(msgs, cands, clock, signal, overrides.get(signal), path, problems, cache)
        if got is not None:
            series[signal] = got
    expected = {s: " or ".join(c.describe() for c in cands) for s, cands in plans.items()}
    return finish(path, series, problems, info, channels, expected)


# --------------------------------------------------------------------------- framing


def scan_framing(data: bytes) -> dict[str, Any]:
    """Walk the tlog framing (timestamp + MAVLink 1/2 header lengths) without decoding.

    Returns the frame offsets, the number of junk runs skipped to resynchronise (bad prefixes),
    and whether the file ends inside a frame (``truncated``, with ``end`` the last good byte).
    """
    n = len(data)
    ofs = 0
    offsets: list[int] = []
    junk_runs = 0
    in_junk = False
    truncated = False
    while ofs + 9 <= n:
        marker = data[ofs + 8]
        if marker == 0xFD:
            if ofs + 11 > n:
                truncated = True
                break
            flen = 20 + data[ofs + 9] + (13 if data[ofs + 10] & 1 else 0)
        elif marker == 0xFE:
            if ofs + 10 > n:   # the file ends on the marker, before the payload length
                truncated = True
                break
            flen = 16 + data[ofs + 9]
        else:
            if not in_junk:
                junk_runs += 1
                in_junk = True
            ofs += 1
            continue
        if ofs + flen > n:
            truncated = True
            break
        in_junk = False
        offsets.append(ofs)
        ofs += flen
    if not truncated and not in_junk and ofs < n:
        truncated = True   # a tail shorter than a timestamp and a marker
    return {"offsets": offsets, "junk_runs": junk_runs, "truncated": truncated, "end": ofs}


def _count_valid(mavutil, data: bytes, offsets: list[int]) -> int:
    """How many of the frames at ``offsets`` decode as known messages with a correct CRC."""
    mav = mavutil.mavlink.MAVLink(None)
    good = 0
    for ofs in offsets:
        marker, plen = data[ofs + 8], data[ofs + 9]
        flen = (12 + plen + (13 if data[ofs + 10] & 1 else 0)) if marker == 0xFD else 8 + plen
        try:
            msg = mav.decode(bytearray(data[ofs + 8: ofs + 8 + flen]))
        except Exception:  # noqa: BLE001 - pymavlink raises MAVError and struct errors alike
            continue
        good += not msg.get_type().startswith("UNKNOWN")   # MAVLink_unknown skips the CRC check
    return good


def _framing_problems(path: Path, framing: dict, bad: int, bad_reason: str | None, size: int,
                      problems: list[Problem]) -> None:
    if framing["truncated"]:
        problems.append(warn(path, "truncated", f"file ends inside a packet at byte {framing['end']} "
                             f"of {size}; read the {len(framing['offsets'])} complete packets before "
                             "it (expected whole 8-byte timestamp + MAVLink packets)",
                             offset=framing["end"]))
    if bad or framing["junk_runs"]:
        detail = f"; first: {bad_reason}" if bad_reason else ""
        problems.append(warn(path, "bad_packets", f"{bad} corrupt packets among the decoded message "
                             f"types (CRC or header errors) and {framing['junk_runs']} runs of bytes "
                             f"that are not packets, skipped (expected timestamped MAVLink packets with valid "
                             f"CRCs){detail}"))


# --------------------------------------------------------------------------- reading


def _open(mavutil, path: Path):
    """Open with the indexed mmap reader; fall back to the sequential reader if indexing fails.

    A failed indexer leaves pymavlink's half-built reader holding the open file and its mmap;
    they are closed here, not left to the garbage collector.
    """
    log = mavutil.mavmmaplog.__new__(mavutil.mavmmaplog)
    try:
        log.__init__(str(path))
        return log, "mavmmaplog"
    except Exception:  # noqa: BLE001 - pymavlink's indexer can trip over corrupt first packets
        for handle in (getattr(log, "data_map", None), getattr(log, "f", None)):
            if handle is not None:
                handle.close()
        return mavutil.mavlogfile(str(path), robust_parsing=True), "mavlogfile"


def _collect(log, reader_kind: str, wanted: set[str]):
    """Decode the wanted message types: ``({type: [msg, ...]}, n_bad, first_bad_reason, seen)``."""
    msgs: dict[str, list] = {t: [] for t in wanted}
    bad = 0
    reason = None
    seen: set[str] = set()
    if reader_kind == "mavmmaplog":
        types = set(wanted) | {"BAD_DATA"}
        recv = log.recv_match
        while (m := recv(type=types)) is not None:
            mtype = m.get_type()
            if mtype == "BAD_DATA":
                bad += 1
                reason = reason or str(getattr(m, "reason", ""))
            else:
                msgs[mtype].append(m)
    else:
        recv = log.recv_msg
        while (m := recv()) is not None:
            mtype = m.get_type()
            if mtype == "BAD_DATA":
                bad += 1
                reason = reason or str(getattr(m, "reason", ""))
                continue
            seen.add(mtype)
            if mtype in msgs:
                msgs[mtype].append(m)
    return msgs, bad, reason, seen


def _plan(overrides: Mapping[str, Override], present: list[str] | None, path: Path,
          problems: list[Problem]) -> dict[str, tuple[Source, ...]]:
    """Candidate sources per signal: a usable override first, then the defaults."""
    def resolve(ov: Override) -> tuple[Source | None, str]:
        mf = ov.message_field()
        if mf is None:
            return None, "a tlog has no topics"
        msg, fld = mf
        if present is not None and msg not in present:
            return None, f"no {msg} messages"
        if msg in _NAMED:
            return Source(msg, "value", unit=ov.unit, name=fld), ""
        return Source(msg, fld, unit=ov.unit,
                      instance=ov.instance if msg == "BATTERY_STATUS" else None), ""

    return plan_sources(overrides, DEFAULT_SOURCES, path, problems, resolve)


def _estimate_clock(msgs: Mapping[str, list], path: Path, problems: list[Problem]) -> dict[str, Any]:
    """Reference source and host -> vehicle offsets from messages carrying ``time_boot_ms``.

    The reference is the source (system, component) with the most such messages; every source's
    offset is the median of ``host - time_boot_ms``, and ``shift`` maps another source's
    ``time_boot_ms`` onto the reference's clock.
    """
    src, host, boot = [], [], []
    for mlist in msgs.values():
        if mlist and "time_boot_ms" in mlist[0].fieldnames:
            src.extend(m.get_srcSystem() * 256 + m.get_srcComponent() for m in mlist)
            host.extend(m._timestamp for m in mlist)
            boot.extend(m.time_boot_ms for m in mlist)
    if not src:
        hosts = [m._timestamp for mlist in msgs.values() for m in mlist]
        t0 = min(hosts) if hosts else 0.0
        problems.append(warn(path, "no_vehicle_clock", "no message carries time_boot_ms; times are "
                             "host (telemetry-log) time from the first packet, not the vehicle clock"))
        return {"reference": "host time from the first packet", "host_offset_s": t0,
                "shift": {}, "system": None, "n_pairs": 0}
    keys = np.asarray(src)
    diff = np.asarray(host) - np.asarray(boot, dtype=np.float64) * 1e-3
    uniq, counts = np.unique(keys, return_counts=True)
    ref = int(uniq[np.argmax(counts)])
    offsets = {(int(k) // 256, int(k) % 256): float(np.median(diff[keys == k])) for k in uniq}
    ref_key = (ref // 256, ref % 256)
    q75, q25 = np.percentile(diff[keys == ref], [75, 25])
    return {"reference": f"time_boot_ms of system {ref_key[0]} component {ref_key[1]}",
            "host_offset_s": offsets[ref_key], "host_offset_iqr_s": float(q75 - q25),
            "n_pairs": int(counts.max()), "system": ref_key[0],
            "shift": {k: o - offsets[ref_key] for k, o in offsets.items()}}


def _select(mlist: list, src: Source, system: int | None) -> list:
    out = mlist if system is None else [m for m in mlist if m.get_srcSystem() == system]
    if src.name is not None:
        out = [m for m in out if m.name == src.name]
    if src.msg == "BATTERY_STATUS":
        inst = 0 if src.instance is None else src.instance
        out = [m for m in out if m.id == inst]
    return out


def _times(sel: list, clock: dict[str, Any]) -> np.ndarray:
    if sel and "time_boot_ms" in sel[0].fieldnames and clock["shift"]:
        shift = clock["shift"]
        return np.array([m.time_boot_ms * 1e-3 + shift.get((m.get_srcSystem(), m.get_srcComponent()), 0.0)
                         for m in sel])
    return np.array([m._timestamp for m in sel], dtype=np.float64) - clock["host_offset_s"]


def _raw_values(sel: list, src: Source) -> tuple[np.ndarray, np.ndarray]:
    """Raw values and a validity mask (sentinels such as 65535 mV or -1 cA are not measured)."""
    if src.msg == "BATTERY_STATUS" and src.field == "voltages":
        cells = np.array([m.voltages for m in sel], dtype=np.float64).reshape(len(sel), -1)
        ext = np.array([getattr(m, "voltages_ext", [0] * 4) for m in sel], dtype=np.float64).reshape(len(sel), -1)
        valid = cells != _CELL_INVALID
        total = np.where(valid, cells, 0.0).sum(axis=1)
        full = valid.all(axis=1)
        total += np.where(full[:, None] & (ext != 0) & (ext != _CELL_INVALID), ext, 0.0).sum(axis=1)
        return total, valid.any(axis=1)
    raw = np.array([getattr(m, src.field) for m in sel], dtype=np.float64)
    invalid = _INVALID.get((src.msg, src.field))
    return raw, (raw != invalid) if invalid is not None else np.ones(raw.shape, bool)


def _first_usable(msgs: Mapping[str, list], cands: tuple[Source, ...], clock: dict[str, Any],
                  signal: str, ov: Override | None, path: Path, problems: list[Problem],
                  cache: dict) -> tuple[np.ndarray, np.ndarray] | None:
    """The series from the first candidate source with valid samples.

    When the plan starts with an override that yields nothing, warn and use the defaults.
    """
    has_override = ov is not None and len(cands) > len(DEFAULT_SOURCES[signal])
    for i, src in enumerate(cands):
        use_ov = has_override and i == 0
        key = (src.msg, src.name, src.instance)
        if key not in cache:
            chosen = _select(msgs.get(src.msg, []), src, clock["system"])
            cache[key] = (chosen, _times(chosen, clock) if chosen else np.empty(0))
        sel, all_times = cache[key]
        if sel and src.field not in sel[0].fieldnames:
            raise fail(path, "unknown_field", f"{signal}: {src.msg} has no field {src.field!r}; "
                       f"expected one of {', '.join(sel[0].fieldnames)}", problems)
        if sel and isinstance(getattr(sel[0], src.field), (list, str, bytes)) and src.field != "voltages":
            raise fail(path, "unknown_field", f"{signal}: {src.msg}.{src.field} is not a number; "
                       "expected a numeric field", problems)
        raw, ok = _raw_values(sel, src) if sel else (np.empty(0), np.empty(0, bool))
        if not ok.any():
            if use_ov:
                default = " or ".join(s.describe() for s in DEFAULT_SOURCES[signal])
                why = "no valid samples" if sel else f"no {src.describe()} messages"
                problems.append(override_missing(path, ov, default, why))
            continue
        unit = src.unit if src.unit is not None else type(sel[0]).fieldunits_by_name.get(src.field)
        values = to_canonical(raw[ok], unit, signal, ov if use_ov else None, path, problems)
        times = all_times[ok]
        if "time_boot_ms" not in sel[0].fieldnames:
            reported = cache.setdefault("bursts reported", set())
            times, values = _collapse_bursts(times, values, src, path, problems, reported)
        return times, values
    return None


def _collapse_bursts(times: np.ndarray, values: np.ndarray, src: Source, path: Path,
                     problems: list[Problem], reported: set[str]) -> tuple[np.ndarray, np.ndarray]:
    """Keep the newest of messages that reached the ground station at the same host instant.

    A telemetry link delivers buffered messages in bursts stamped with one host time; only the
    last of a burst is current at that time. Reported once per message type at ``info``
    severity (a property of the link, not a log defect).
    """
    last = np.ones(times.size, dtype=bool)
    last[:-1] = times[1:] != times[:-1]
    n = int((~last).sum())
    if n and src.msg not in reported:
        reported.add(src.msg)
        problems.append(Problem("info", "host_clock_bursts", f"{path}: {n} of {times.size} {src.msg} "
                                "messages share a host timestamp with the next one (delivered in "
                                f"bursts); kept the newest of each burst for every {src.msg} signal",
                                {"file": str(path), "column": src.msg}))
    return times[last], values[last]
