"""Shared machinery of the flight-recorder readers (docs/data-contract.md section 4).

The three readers (:mod:`.mavlink`, :mod:`.dataflash`, :mod:`.mcap_reader`) each turn their format
into a set of per-signal series ``{canonical_signal: (time_s, value)}`` and hand them to
:func:`finish`, which checks them and builds the long-format :class:`~fwav_ident.io.ReadResult`.
This module also parses the sidecar ``signals:`` overrides, converts units, and imports pymavlink
with its process-wide environment set exactly once (:func:`import_mavutil`).
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident.exceptions import LogRejected, Problem, printable, reject
from fwav_ident.io import ReadResult
from fwav_ident.io.units import UnitProblem, factor_offset
from fwav_ident.nomenclature import FLIGHT_SIGNAL_KEYS, FLIGHT_SIGNALS

#: Canonical flight signal -> its SI unit (the unit in its name).
SIGNAL_UNITS: dict[str, str] = {
    "voltage_V": "V",
    "current_A": "A",
    "roll_rad": "rad",
    "pitch_rad": "rad",
    "yaw_rad": "rad",
    "heading_rad": "rad",
    "altitude_m": "m",
    "airspeed_m_s": "m/s",
    "climb_m_s": "m/s",
    "plunge_left_rad": "rad",
    "plunge_right_rad": "rad",
}

#: Unit spellings of MAVLink and ArduPilot that pint does not know -> (pint unit, factor).
_UNIT_ALIASES: dict[str, tuple[str, float]] = {
    "degheading": ("deg", 1.0),
    "deglatitude": ("deg", 1.0),
    "deglongitude": ("deg", 1.0),
    "degE7": ("deg", 1.0e-7),
    "cdegC": ("degC", 0.01),
    "µs": ("us", 1.0),
    "Watt": ("W", 1.0),
}

#: Conversions every flight log needs, answered without building the pint registry (which
#: costs about half a second per process); anything else goes through :mod:`fwav_ident.io.units`.
_FAST_FACTORS: dict[tuple[str, str], float] = {
    **{(u, u): 1.0 for u in ("V", "A", "rad", "m", "m/s")},
    ("mV", "V"): 1e-3, ("cA", "A"): 1e-2, ("mA", "A"): 1e-3,
    ("deg", "rad"): np.pi / 180.0, ("cdeg", "rad"): np.pi / 18000.0,
    ("cm", "m"): 1e-2, ("mm", "m"): 1e-3, ("cm/s", "m/s"): 1e-2, ("mm/s", "m/s"): 1e-3,
}

#: Most channel names listed in a ``no_flight_signals`` message.
_MAX_LISTED = 60

#: Share of duplicated timestamps above which a signal's clock is rejected.
_MAX_DUPLICATE_FRACTION = 0.01


def where_file(path: Path | str, **extra: Any) -> dict[str, Any]:
    """A Problem ``where`` dict naming the file (and any extra location)."""
    return {"file": str(path), **{k: v for k, v in extra.items() if v is not None}}


def warn(path: Path | str, code: str, message: str, **where: Any) -> Problem:
    """A warning Problem whose message starts with the file name."""
    return Problem("warning", code, f"{printable(path)}: {message}", where_file(path, **where))


def fail(path: Path | str, code: str, message: str, previous: list[Problem] | None = None,
         **where: Any) -> LogRejected:
    """A :class:`LogRejected` for one error, message starting with the file name."""
    return reject(code, f"{printable(path)}: {message}", previous=previous, **where_file(path, **where))


def check_file(path: Path, previous: list[Problem] | None = None) -> int:
    """Return the size of ``path`` in bytes; reject a missing, unreadable or empty file."""
    try:
        size = path.stat().st_size
    except OSError as exc:
        raise fail(path, "unreadable", f"cannot open the file ({exc.strerror}); expected a "
                   "readable flight log", previous) from exc
    if not path.is_file():
        raise fail(path, "unreadable", "is not a regular file; expected a flight log", previous)
    if size == 0:
        raise fail(path, "empty_file", "file is empty (0 bytes); expected a flight log", previous)
    return size


def import_mavutil():
    """Import :mod:`pymavlink.mavutil` for MAVLink 2 with the ardupilotmega dialect.

    pymavlink chooses its protocol and dialect from the environment when ``mavutil`` is first
    imported (a process-wide switch). Setting the two variables here, before the import, is the
    only place the package touches that state; an earlier import with another protocol is
    refused rather than silently reconfigured.
    """
    os.environ.setdefault("MAVLINK20", "1")
    os.environ.setdefault("MAVLINK_DIALECT", "ardupilotmega")
    from pymavlink import mavutil

    if getattr(mavutil.mavlink, "WIRE_PROTOCOL_VERSION", "") != "2.0":
        raise RuntimeError("pymavlink was imported for MAVLink 1 before fwav_ident set MAVLINK20=1; "
                           "import fwav_ident's readers before any other pymavlink user")
    return mavutil


def import_dfreader():
    """Import :mod:`pymavlink.DFReader` (which imports ``mavutil``) after :func:`import_mavutil`."""
    import_mavutil()
    from pymavlink import DFReader

    return DFReader


# --------------------------------------------------------------------------- overrides


@dataclass(frozen=True)
class Override:
    """One sidecar ``signals:`` entry: where a canonical signal comes from in this log."""

    key: str
    signal: str
    source: str | None = None   # "MSG.field" (MAVLink, DataFlash)
    topic: str | None = None    # MCAP topic, with ``field``
    field: str | None = None
    instance: int | None = None
    unit: str | None = None
    scale: float = 1.0
    offset: float = 0.0

    def message_field(self) -> tuple[str, str] | None:
        """``source`` split as ``(message, field)``, or None when no source is given."""
        if self.source is None:
            return None
        msg, _, fld = self.source.partition(".")
        return msg, fld

    def describe(self) -> str:
        if self.source is not None:
            return f"source {self.source!r}" + (f" instance {self.instance}" if self.instance is not None else "")
        return f"topic {self.topic!r} field {self.field!r}"


_OVERRIDE_KEYS = {"source", "topic", "field", "instance", "unit", "scale", "offset"}


def parse_overrides(signals: Mapping[str, Any] | None, path: Path) -> dict[str, Override]:
    """Parse the sidecar ``signals:`` mapping into ``{canonical_signal: Override}``.

    Raises
    ------
    LogRejected
        ``bad_signal_override`` for an unknown signal key, an unknown entry key, a ``source``
        without ``MSG.field`` form, a ``topic`` without ``field`` or a non-numeric scale/offset.
    """
    if not signals:
        return {}
    out: dict[str, Override] = {}
    expected_keys = ", ".join(FLIGHT_SIGNAL_KEYS)
    for key, entry in signals.items():
        where = {"key": f"signals.{key}"}
        if key not in FLIGHT_SIGNAL_KEYS:
            raise fail(path, "bad_signal_override", f"sidecar signals.{key}: unknown flight signal; "
                       f"expected one of {expected_keys}", **where)
        if not isinstance(entry, Mapping) or not set(entry) <= _OVERRIDE_KEYS or not entry:
            raise fail(path, "bad_signal_override", f"sidecar signals.{key}: expected a mapping with "
                       f"keys among {sorted(_OVERRIDE_KEYS)}, found {entry!r}", **where)
        source, topic, fld = entry.get("source"), entry.get("topic"), entry.get("field")
        if source is not None and (not isinstance(source, str) or not re.fullmatch(r"[^.\s]+\.\S+", source)):
            raise fail(path, "bad_signal_override", f"sidecar signals.{key}.source {source!r}: "
                       "expected \"MESSAGE.field\" (e.g. \"VFR_HUD.groundspeed\")", **where)
        if source is None and (topic is None or fld is None):
            raise fail(path, "bad_signal_override", f"sidecar signals.{key}: expected either "
                       "source: \"MESSAGE.field\" or both topic and field", **where)
        try:
            scale = float(entry.get("scale", 1.0))
            offset = float(entry.get("offset", 0.0))
            instance = None if entry.get("instance") is None else int(entry["instance"])
        except (TypeError, ValueError) as exc:
            raise fail(path, "bad_signal_override", f"sidecar signals.{key}: scale, offset and "
                       f"instance must be numbers ({exc})", **where) from exc
        unit = entry.get("unit")
        out[FLIGHT_SIGNAL_KEYS[key]] = Override(
            key=key, signal=FLIGHT_SIGNAL_KEYS[key], source=source, topic=topic,
            field=None if fld is None else str(fld), instance=instance,
            unit=None if unit is None else str(unit), scale=scale, offset=offset)
    return out


def override_missing(path: Path, ov: Override, default: str, why: str) -> Problem:
    """Warning for an override whose source this file lacks (the default is used instead)."""
    return warn(path, "override_source_missing",
                f"sidecar signals.{ov.key}: {ov.describe()} not in this log ({why}); "
                f"using the default source {default} for {ov.signal}", key=f"signals.{ov.key}")


def plan_sources(overrides: Mapping[str, Override], defaults: Mapping[str, tuple],
                 path: Path, problems: list[Problem],
                 resolve: Callable[[Override], tuple[Any | None, str]]) -> dict[str, tuple]:
    """Candidate sources per signal: a usable override first, then the format's defaults.

    Parameters
    ----------
    overrides : mapping
        The sidecar's ``signals`` overrides (:func:`parse_overrides`).
    defaults : mapping
        ``{signal: (source, ...)}``, the reader's default candidates in order.
    path : Path
        The log (named in the warnings).
    problems : list of Problem
        Receives an ``override_source_missing`` warning per override this log cannot serve.
    resolve : callable
        ``resolve(override) -> (source, why)``: the reader's source for the override, or
        ``(None, why)`` naming what this log lacks.

    Returns
    -------
    dict
        ``{signal: (source, ...)}`` for every signal of ``defaults``.
    """
    plans = dict(defaults)
    for signal, ov in overrides.items():
        src, why = resolve(ov)
        if src is None:
            default = " or ".join(d.describe() for d in defaults[signal])
            problems.append(override_missing(path, ov, default, why))
            continue
        plans[signal] = (src, *defaults[signal])
    return plans


# --------------------------------------------------------------------------- units


def unit_factor_offset(unit: str, target: str) -> tuple[float, float]:
    """``(factor, offset)`` turning a value in ``unit`` into ``target``.

    Understands the MAVLink/ArduPilot spellings pint lacks (``degheading``, ``degE7``) and the
    ``"1e-07 deg"`` form DFReader builds from a FMTU multiplier.

    Raises
    ------
    UnitProblem
        For an unknown unit or one of another dimension than ``target``.
    """
    unit = unit.strip()
    mult = 1.0
    match = re.fullmatch(r"([-+0-9.eE]+)\s+(\S+)", unit)
    if match:
        mult, unit = float(match.group(1)), match.group(2)
    if unit in _UNIT_ALIASES:
        unit, extra = _UNIT_ALIASES[unit]
        mult *= extra
    if (unit, target) in _FAST_FACTORS:
        return _FAST_FACTORS[(unit, target)] * mult, 0.0
    factor, offset = factor_offset(unit, target)
    return factor * mult, offset


def to_canonical(raw: np.ndarray, unit: str | None, signal: str, ov: Override | None,
                 path: Path, previous: list[Problem]) -> np.ndarray:
    """Convert ``raw`` from ``unit`` (None = already canonical) and apply the override calibration.

    ``canonical = convert(raw) * scale + offset``.
    """
    target = SIGNAL_UNITS[signal]
    if ov is not None and ov.unit is not None:
        unit = ov.unit
    values = np.asarray(raw, dtype=np.float64)
    if unit:
        try:
            factor, off = unit_factor_offset(unit, target)
        except UnitProblem as exc:
            key = f"signals.{ov.key}" if ov is not None else None
            raise fail(path, exc.code, f"{signal}: {exc}", previous, key=key) from exc
        if factor != 1.0 or off != 0.0:
            values = values * factor + off
    if ov is not None and (ov.scale != 1.0 or ov.offset != 0.0):
        values = values * ov.scale + ov.offset
    return values


# --------------------------------------------------------------------------- finishing


def _clean_series(path: Path, signal: str, t: np.ndarray, v: np.ndarray,
                  problems: list[Problem]) -> tuple[np.ndarray, np.ndarray]:
    """Drop non-finite samples and later duplicates; reject time going backwards."""
    finite = np.isfinite(v) & np.isfinite(t)
    if not finite.all():
        bad = int((~finite).sum())
        first = float(t[~finite][0]) if np.isfinite(t[~finite][0]) else None
        problems.append(warn(path, "nan_run", f"{signal}: {bad} of {v.size} samples non-finite, "
                             "dropped", column=signal, time_s=first))
        t, v = t[finite], v[finite]
    if t.size < 2:
        return t, v
    dt = np.diff(t)
    if (dt < 0).any():
        i = int(np.argmax(dt < 0))
        raise fail(path, "time_backwards", f"{signal}: time goes backwards from {t[i]:.6f} s to "
                   f"{t[i + 1]:.6f} s (sample {i + 1}); expected a non-decreasing vehicle clock",
                   problems, column=signal, time_s=float(t[i]))
    dup = dt == 0
    if dup.any():
        n_dup = int(dup.sum())
        where = {"column": signal, "time_s": float(t[1:][dup][0])}
        if n_dup > _MAX_DUPLICATE_FRACTION * t.size:
            raise fail(path, "duplicate_timestamps", f"{signal}: {n_dup} of {t.size} samples repeat "
                       "the previous timestamp (more than 1 %); expected a strictly increasing clock",
                       problems, **where)
        problems.append(warn(path, "duplicate_timestamps", f"{signal}: {n_dup} of {t.size} samples "
                             "repeat the previous timestamp; later duplicates dropped", **where))
        keep = np.concatenate(([True], ~dup))
        t, v = t[keep], v[keep]
    return t, v


def sample_rate(t: np.ndarray) -> float:
    """Typical sample rate [Hz]: the inverse of the median sample interval (0 for < 2 samples)."""
    if t.size < 2:
        return 0.0
    dt = float(np.median(np.diff(t)))
    return 1.0 / dt if dt > 0 else 0.0


def finish(path: Path, series: Mapping[str, tuple[np.ndarray, np.ndarray]], problems: list[Problem],
           info: dict[str, Any], channels: list[str], expected: Mapping[str, str]) -> ReadResult:
    """Check the per-signal series and build the long-format :class:`ReadResult`.

    Parameters
    ----------
    series : dict
        ``{canonical_signal: (time_s, value)}`` in SI units on the vehicle clock.
    problems : list of Problem
        Warnings found so far (extended in place).
    info : dict
        Format-specific facts (``bad_packets``, clock details); completed here with
        ``n_samples`` (rows of the table), ``duration_s``, ``sample_rate_Hz``, ``samples``,
        ``missing`` and ``channels``.
    channels : list of str
        Messages or topics present in the file, for the QC record and error messages.
    expected : dict
        ``{canonical_signal: "where it was looked for"}`` for the ``missing_signals`` warning.

    Raises
    ------
    LogRejected
        ``no_flight_signals`` when none of the canonical signals has a sample.
    """
    cleaned: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for signal in FLIGHT_SIGNALS:
        if signal in series:
            t, v = (np.asarray(a, dtype=np.float64) for a in series[signal])
            t, v = _clean_series(path, signal, t, v, problems)
            if t.size:
                cleaned[signal] = (t, v)
    info["channels"] = list(channels)
    missing = [s for s in FLIGHT_SIGNALS if s not in cleaned]
    info["missing"] = missing
    if not cleaned:
        listed = ", ".join(channels[:_MAX_LISTED]) or "none"
        if len(channels) > _MAX_LISTED:
            listed += f", ... ({len(channels)} in all)"
        raise fail(path, "no_flight_signals", f"no flight signals found; channels/messages present: "
                   f"{listed} (expected e.g. {expected.get('voltage_V', 'a battery voltage')})",
                   problems)
    if missing:
        wanted = "; ".join(f"{s} ({expected.get(s, '?')})" for s in missing)
        problems.append(warn(path, "missing_signals", f"{len(missing)} flight signals missing: {wanted}"))
    names = list(cleaned)
    times = np.concatenate([cleaned[s][0] for s in names])
    table = pd.DataFrame({
        "time_s": times,
        "signal": np.repeat(np.array(names, dtype=object), [cleaned[s][0].size for s in names]),
        "value": np.concatenate([cleaned[s][1] for s in names]),
    })
    info["n_samples"] = int(times.size)
    info["duration_s"] = float(times.max() - times.min())
    info["sample_rate_Hz"] = {s: sample_rate(cleaned[s][0]) for s in names}
    info["samples"] = {s: int(cleaned[s][0].size) for s in names}
    info.setdefault("bad_packets", 0)
    return ReadResult(table=table, problems=problems, info=info)
