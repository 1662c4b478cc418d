"""ArduPilot DataFlash logs (``.bin`` / ``.BIN``): the on-board recorder's binary log.

Read through pymavlink's ``DFReader_binary`` directly. The log describes itself: FMT records give
each message's layout, FMTU/UNIT/MULT records (ArduPilot 4.x) each field's unit, multiplier and
instance field. Values come out of DFReader already scaled by the format character (``c`` =
int16 * 0.01, ...); the remaining unit (``deg``, ``cm/s``, ``degheading``) is converted to SI here.
Older logs without FMTU fall back to the units of docs/data-contract.md section 4.

Time is ``TimeUS`` (microseconds since boot): the vehicle clock.
"""

from __future__ import annotations

import contextlib
import io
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
    import_dfreader,
    override_missing,
    parse_overrides,
    plan_sources,
    to_canonical,
    warn,
)

#: DataFlash records start with these two bytes.
HEAD = b"\xa3\x95"
#: Names an instance field may have when FMTU does not mark one with ``#``.
_INSTANCE_NAMES = ("Instance", "Inst", "I")
#: pymavlink tolerates this much garbage after the last record (block-log page padding).
_TAIL_PADDING = 528


@dataclass(frozen=True)
class Source:
    """Where a canonical signal lives in a DataFlash log."""

    msg: str
    field: str
    unit: str | None          # fallback unit when the log has no FMTU for the field
    instance: int | None = 0  # instance to keep when the message has an instance field

    def describe(self) -> str:
        return f"{self.msg}.{self.field}" + (f" instance {self.instance}" if self.instance else "")


#: Default sources per canonical signal, in order of preference (docs/data-contract.md section 4).
DEFAULT_SOURCES: dict[str, tuple[Source, ...]] = {
    "voltage_V": (Source("BAT", "Volt", "V"),),
    "current_A": (Source("BAT", "Curr", "A"),),
    "roll_rad": (Source("ATT", "Roll", "deg"),),
    "pitch_rad": (Source("ATT", "Pitch", "deg"),),
    "yaw_rad": (Source("ATT", "Yaw", "deg"),),
    "heading_rad": (Source("ATT", "Yaw", "deg"),),
    "airspeed_m_s": (Source("ARSP", "Airspeed", "m/s"),),
    "altitude_m": (Source("BARO", "Alt", "m"),),
    "climb_m_s": (Source("CTUN", "CRt", "m/s"), Source("BARO", "CRt", "m/s")),
    "plunge_left_rad": (Source("PLNG", "L", "rad"),),
    "plunge_right_rad": (Source("PLNG", "R", "rad"),),
}


def read_dataflash(path: Path | str, signals: Mapping[str, Any] | None = None) -> ReadResult:
    """Read an ArduPilot DataFlash log into the long-format flight table.

    Parameters
    ----------
    path : path-like
        The ``.bin``/``.BIN`` file.
    signals : dict, optional
        Sidecar ``signals:`` overrides ``{key: {source: "MSG.Field", instance, unit, scale,
        offset}}``; ``unit`` overrides the unit the log declares.

    Returns
    -------
    ReadResult
        Table ``time_s, signal, value``; info adds ``bad_packets`` (runs of bytes that are not
        records), ``truncated``, ``units`` (the unit used per signal) and ``channels``.

    Raises
    ------
    LogRejected
        ``empty_file``, ``unreadable``, ``no_flight_signals``, ``bad_signal_override``,
        ``unknown_field``, ``unknown_unit``, ``time_backwards``.
    """
    path = Path(path)
    size = check_file(path)
    problems: list[Problem] = []
    overrides = parse_overrides(signals, path)
    reader, chatter = _open(path)
    try:
        present = sorted(n for n, i in reader.name_to_id.items() if reader.counts[i] > 0 and n != "FMT")
        if not present:
            raise fail(path, "unreadable", "no DataFlash records found (expected FMT records and "
                       "messages starting with bytes A3 95)", problems)
        framing = _framing(reader, size)
        plans = _plan(overrides, present, path, problems)
        wanted = {src.msg for cands in plans.values() for src in cands}
        msgs = _Columns(_collect(reader, wanted))
        series, units = {}, {}
        for signal, cands in plans.items():
            got = _first_usable(reader, msgs, cands, signal, overrides.get(signal), path, problems)
            if got is not None:
                series[signal], units[signal] = got[:2], got[2]
    finally:
        reader.close()
    _framing_problems(path, framing, size, chatter, problems)
    info: dict[str, Any] = {"format": "dataflash", "bad_packets": framing["bad_runs"],
                            "truncated": framing["truncated"], "units": units,
                            "clock": "TimeUS (vehicle boot clock)"}
    expected = {s: " or ".join(c.describe() for c in cands) for s, cands in plans.items()}
    return finish(path, series, problems, info, present, expected)


def _open(path: Path):
    """Open with DFReader_binary, keeping its stderr chatter (bad headers) for the QC record."""
    DFReader = import_dfreader()
    sink = io.StringIO()
    try:
        with contextlib.redirect_stderr(sink), contextlib.redirect_stdout(sink):
            reader = DFReader.DFReader_binary(str(path), zero_time_base=True)
    except Exception as exc:  # noqa: BLE001 - DFReader raises bare Exceptions on garbage
        raise fail(path, "unreadable", f"not a readable DataFlash log ({type(exc).__name__}: {exc}); "
                   "expected FMT-described records starting with bytes A3 95") from exc
    return reader, sink.getvalue()


def _framing(reader, size: int) -> dict[str, Any]:
    """Gaps between records (runs of garbage) and whether the last record is cut off."""
    starts, ends = [], []
    for mtype, offs in enumerate(reader.offsets):
        if offs and mtype in reader.formats:
            o = np.asarray(offs, dtype=np.int64)
            starts.append(o)
            ends.append(o + reader.formats[mtype].len)
    start = np.concatenate(starts)
    order = np.argsort(start, kind="stable")
    start, end = start[order], np.concatenate(ends)[order]
    gaps = start[1:] - end[:-1]
    bad_runs = int((gaps > 0).sum()) + int(start[0] > 0)
    last_end = int(end[-1])
    tail = size - last_end
    truncated = last_end > size
    if tail >= _TAIL_PADDING:
        bad_runs += 1
    return {"bad_runs": bad_runs, "truncated": truncated, "end": int(start[-1]) if truncated else last_end,
            "bad_bytes": int(gaps[gaps > 0].sum()) + int(start[0])}


def _framing_problems(path: Path, framing: dict, size: int, chatter: str,
                      problems: list[Problem]) -> None:
    if framing["truncated"]:
        problems.append(warn(path, "truncated", f"file ends inside a record at byte {size} (the last "
                             f"record starts at byte {framing['end']}); read the complete records "
                             "before it (expected whole records)", offset=framing["end"]))
    if framing["bad_runs"]:
        first = chatter.strip().splitlines()[0] if chatter.strip() else ""
        problems.append(warn(path, "bad_packets", f"{framing['bad_runs']} runs of bytes that are not "
                             f"DataFlash records ({framing['bad_bytes']} bytes) were skipped (expected "
                             "records starting with A3 95)"
                             + (f"; first: {first}" if first else "")))


def _instance_field(fmt) -> str | None:
    if fmt.instance_field is not None:
        return fmt.instance_field
    return next((c for c in _INSTANCE_NAMES if c in fmt.colhash), None)


def _plan(overrides: Mapping[str, Override], present: list[str], path: Path,
          problems: list[Problem]) -> dict[str, tuple[Source, ...]]:
    def resolve(ov: Override) -> tuple[Source | None, str]:
        mf = ov.message_field()
        if mf is None:
            return None, "a DataFlash log has no topics"
        if mf[0] not in present:
            return None, f"no {mf[0]} messages"
        return Source(mf[0], mf[1], None, ov.instance if ov.instance is not None else 0), ""

    return plan_sources(overrides, DEFAULT_SOURCES, path, problems, resolve)


def _collect(reader, wanted: set[str]) -> dict[str, list]:
    msgs: dict[str, list] = {t: [] for t in wanted}
    recv = reader.recv_match
    while (m := recv(type=wanted, strict=True)) is not None:
        mtype = m.fmt.name   # what m.get_type() returns, without the call
        if mtype in msgs:
            msgs[mtype].append(m)
    return msgs


class _Columns:
    """The collected messages per type, with each instance selection and field column read once.

    Several signals share messages (roll, pitch, yaw and heading are all ATT; voltage and current
    both BAT instance 0): each DFReader field access runs Python code (``DFMessage.__getattr__``),
    so the same time column or instance filter is not read again per signal.
    """

    def __init__(self, msgs: dict[str, list]):
        self.msgs = msgs
        self._selected: dict[tuple, list] = {}
        self._columns: dict[tuple, list] = {}

    def get(self, msg: str, default=None):
        return self.msgs.get(msg, default)

    def select(self, msg: str, inst: str, instance) -> list:
        """The messages of type ``msg`` whose field ``inst`` equals ``instance``."""
        key = (msg, inst, instance)
        if key not in self._selected:
            self._selected[key] = [m for m in self.msgs[msg] if getattr(m, inst) == instance]
        return self._selected[key]

    def column(self, msg: str, selection: tuple, field: str, sel: list) -> list:
        """``getattr(m, field)`` for each message of ``sel`` (the ``selection`` of ``msg``)."""
        key = (msg, selection, field)
        if key not in self._columns:
            self._columns[key] = [getattr(m, field) for m in sel]
        return self._columns[key]


def _unit_of(reader, msg: str, field: str, fallback: str | None) -> str | None:
    fmt = reader.formats[reader.name_to_id[msg]]
    unit = fmt.get_unit(field) if fmt.units is not None else ""
    return unit if unit and unit not in ("UNKNOWN", "instance") else fallback


def _first_usable(reader, msgs: _Columns, cands: tuple[Source, ...], signal: str,
                  ov: Override | None, path: Path, problems: list[Problem]):
    """``(time_s, value, unit)`` from the first candidate with samples, or None."""
    has_override = ov is not None and len(cands) > len(DEFAULT_SOURCES[signal])
    for i, src in enumerate(cands):
        use_ov = has_override and i == 0
        sel = msgs.get(src.msg, [])
        selection: tuple = ()
        if sel:
            fmt = sel[0].fmt
            if src.field not in fmt.colhash and not use_ov:
                continue   # e.g. CTUN without CRt in older ArduPlane logs: next candidate
            if src.field not in fmt.colhash:
                raise fail(path, "unknown_field", f"{signal}: {src.msg} has no field {src.field!r}; "
                           f"expected one of {', '.join(fmt.columns)}", problems)
            inst = _instance_field(fmt)
            if inst is not None:
                selection = (inst, src.instance)
                sel = msgs.select(src.msg, inst, src.instance)
            elif src.instance not in (0, None):
                sel = []
        if not sel:
            if use_ov:
                default = " or ".join(s.describe() for s in DEFAULT_SOURCES[signal])
                problems.append(override_missing(path, ov, default, f"no {src.describe()} records"))
            continue
        tfield = "TimeUS" if "TimeUS" in sel[0].fmt.colhash else "TimeMS"
        if tfield not in sel[0].fmt.colhash:
            problems.append(warn(path, "no_time_field", f"{signal}: {src.msg} has neither TimeUS nor "
                                 "TimeMS; skipped", column=signal))
            continue
        t = np.array(msgs.column(src.msg, selection, tfield, sel), dtype=np.float64)
        t *= 1e-6 if tfield == "TimeUS" else 1e-3
        try:
            raw = np.array(msgs.column(src.msg, selection, src.field, sel), dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise fail(path, "unknown_field", f"{signal}: {src.msg}.{src.field} is not a number "
                       f"({exc}); expected a numeric field", problems) from exc
        unit = _unit_of(reader, src.msg, src.field, src.unit)
        values = to_canonical(raw, unit, signal, ov if use_ov else None, path, problems)
        return t, values, (ov.unit if use_ov and ov.unit else unit)
    return None
