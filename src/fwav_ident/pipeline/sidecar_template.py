"""A commented sidecar template for a log kind: ``fwav-ident sidecar KIND [LOG]``.

The keys, types and ranges come from the kind's schema (``schemas/sidecar_<kind>.json``), so the
template never offers a key the loader would reject. Required fields are written as ``~`` (YAML
null) with a ``REQUIRED`` comment, so an unedited template is rejected (``wrong_type``) instead of
silently accepted. With a CSV log given, its header is read and each column whose header names one
canonical signal, and only one, is mapped under ``columns:`` with the unit written in the header
(``Time (ms)``, ``Ibatt [mA]``); canonically named columns (``voltage_V``) need no mapping.
"""

from __future__ import annotations

import csv
import re
from pathlib import Path
from typing import Any

from fwav_ident.docs_gen import allowed, load_schema, resolve_ref, type_of
from fwav_ident.nomenclature import (
    CANONICAL_COLUMNS,
    CANONICAL_UNITS,
    CSV_KINDS,
    KINDS,
    REQUIRED_SIGNALS,
)

#: Header words (lower case, unit removed) that name one canonical signal unambiguously.
SYNONYMS: dict[str, tuple[str, ...]] = {
    "time": ("time", "t", "timestamp", "elapsed", "elapsed time", "time elapsed"),
    "voltage": ("voltage", "volt", "volts", "v", "vbatt", "vbat", "u", "battery voltage",
                "pack voltage", "supply voltage"),
    "current": ("current", "i", "ibatt", "ibat", "curr", "amps", "battery current",
                "supply current"),
    "torque": ("torque", "tau", "load torque"),
    "speed": ("speed", "omega", "angular speed", "angular velocity", "rpm"),
    "angle": ("angle", "theta", "phi", "position", "stroke angle", "plunge angle"),
    "encoder_count": ("encoder", "encoder count", "encoder counts", "counts", "count", "enc"),
    "temperature": ("temperature", "temp", "cell temperature"),
    "drive_frequency": ("drive frequency", "frequency", "freq", "f"),
    "saturated": ("saturated", "sat", "saturation", "at limit"),
}

_UNIT = re.compile(r"^(?P<name>.*?)\s*[\(\[](?P<unit>[^\)\]]*)[\)\]]\s*$")
_COMMON_SKIP = {"kind", "columns", "csv", "synthetic", "signals", "use", "exclude", "recorded",
                "rig", "operator", "notes"}


def read_header(log: str | Path) -> tuple[list[str], str | None]:
    """The column names of a CSV log's header row and the delimiter sniffed from it.

    Comment lines (``#``) before the header are skipped. The delimiter is one of ``,``, ``;`` and
    tab, the one that splits the header into the most fields (None when it has only one field).
    """
    with open(log, encoding="utf-8-sig", errors="replace") as fh:
        for line in fh:
            if line.strip() and not line.lstrip().startswith("#"):
                break
        else:
            return [], None
    line = line.rstrip("\r\n")
    best = max((",", ";", "\t"), key=line.count)
    if line.count(best) == 0:
        return [line.strip()], None
    return [c.strip() for c in next(csv.reader([line], delimiter=best))], best


def split_unit(header: str) -> tuple[str, str | None]:
    """``"Time (ms)" -> ("time", "ms")``; the name lower-cased with ``_`` read as a space."""
    m = _UNIT.match(header)
    name, unit = (m.group("name"), m.group("unit").strip() or None) if m else (header, None)
    return " ".join(name.replace("_", " ").lower().split()), unit


def map_columns(headers: list[str]) -> dict[str, dict[str, str]]:
    """Canonical key -> ``{name, unit}`` for the headers that name exactly one signal.

    A canonical column name (``voltage_V``) is left out (it needs no mapping); a key that more
    than one header could mean, or a header that could mean more than one key, is left out too.
    """
    canonical = set(CANONICAL_COLUMNS.values())
    hits: dict[str, list[tuple[str, str | None]]] = {}
    taken = {k for k, col in CANONICAL_COLUMNS.items() if col in headers}
    for h in headers:
        if h in canonical:
            continue
        name, unit = split_unit(h)
        keys = [k for k, words in SYNONYMS.items() if name in words]
        if name == "rpm" and unit is None:
            unit = "rpm"
        if len(keys) == 1 and keys[0] not in taken:
            hits.setdefault(keys[0], []).append((h, unit))
    out = {}
    for key, found in hits.items():
        if len(found) == 1:
            header, unit = found[0]
            out[key] = {"name": header, **({"unit": unit} if unit else {})}
    return out


def _comment(node: dict[str, Any], required: bool) -> str:
    words = [w for w in (type_of(node), allowed(node)) if w]
    desc = node.get("description")
    text = ", ".join(words) + (f"; {desc}" if desc else "")
    return f"REQUIRED: {text}" if required else text


def _lines(node: dict[str, Any], common: dict[str, Any], indent: int, commented: bool,
           top: bool) -> list[str]:
    out = []
    props = node.get("properties") or {}
    required = set(node.get("required", []))
    conditional = set((node.get("then") or {}).get("required", []))
    pad = "  " * indent
    for key, child in props.items():
        if top and key in _COMMON_SKIP:
            continue
        child = resolve_ref(child, common)
        req = key in required and not commented
        hash_ = "" if req else "# "
        if child.get("properties"):
            out.append(f"{pad}{hash_}{key}:")
            out += _lines(child, common, indent + 1, not req, False)
        else:
            note = _comment(child, req)
            if key in conditional:
                note = "required for some types: " + note
            out.append(f"{pad}{hash_}{key}: ~".ljust(36) + f"  # {note}")
    return out


def template(kind: str, log: str | Path | None = None) -> str:
    """The commented YAML sidecar template of ``kind``, columns pre-mapped from ``log``.

    Parameters
    ----------
    kind : str
        A log kind with a sidecar schema.
    log : path, optional
        A CSV log whose header is read to pre-map the columns.

    Returns
    -------
    str
        YAML text with comments; required fields are ``~`` until filled in.
    """
    schema = load_schema(f"sidecar_{kind}.json")
    if schema is None:
        raise ValueError(f"no sidecar schema for kind {kind!r}; kinds: {', '.join(KINDS)}")
    common = load_schema("sidecar_common.json") or {}
    lines = [f"# Sidecar of a {kind} log (docs/data-contract.md section 3).",
             "# Fill in every REQUIRED field (~ is empty), uncomment the optional ones you need;",
             "# numbers are bare, in the unit their key names (capacity_mAh: 450, not 450 mAh).",
             f"kind: {kind}",
             "# recorded: 2026-01-31T10:00:00Z   # ISO-8601",
             "# rig: ...", "# operator: ...", "# notes: ..."]
    lines += _lines(schema, common, 0, False, True)
    if kind in CSV_KINDS:
        lines += _columns_block(kind, log)
    elif kind == "flight":
        lines += ["# signals:                          # override a default source "
                  "(docs/data-contract.md section 4)",
                  "#   current: {source: \"BAT.Curr\", instance: 0, scale: -1}"]
    lines += ["# use: {start_s: 0, end_s: 600}     # use only this window of the log",
              "# exclude: {reason: \"...\"}          # keep the file, leave it out"]
    return "\n".join(lines) + "\n"


def _columns_block(kind: str, log: str | Path | None) -> list[str]:
    if log is None:
        return ["# columns:                          # map columns whose header is not canonical",
                "#   time: {name: \"Time (ms)\", unit: ms}",
                "# csv: {delimiter: \";\", decimal: \",\"}   # only for another dialect"]
    headers, delimiter = read_header(log)
    mapped = map_columns(headers)
    canonical = [h for h in headers if h in set(CANONICAL_COLUMNS.values())]
    out = [f"# header of {Path(log).name}: {', '.join(headers) or '(none)'}"]
    if canonical:
        out.append(f"# canonical columns, no mapping needed: {', '.join(canonical)}")
    if mapped:
        out.append("columns:")
        for key, spec in mapped.items():
            unit = f", unit: {_yaml_str(spec['unit'])}" if "unit" in spec else ""
            canon = CANONICAL_UNITS.get(CANONICAL_COLUMNS[key])
            note = "" if "unit" in spec or canon is None else (
                f"   # unit? add unit: ... unless the log's is {canon}")
            out.append(f"  {key}: {{name: {_yaml_str(spec['name'])}{unit}}}{note}")
    have = set(mapped) | {k for k, c in CANONICAL_COLUMNS.items() if c in canonical}
    for req in REQUIRED_SIGNALS.get(kind, ()):
        options = req if isinstance(req, tuple) else (req,)
        if not have.intersection(options):
            out.append(f"# columns.{' or '.join(options)}: REQUIRED, not found in the header: "
                       "map it as {name: \"<header>\", unit: <unit>}")
    if delimiter not in (None, ","):
        out.append(f"csv: {{delimiter: {_yaml_str(delimiter)}}}")
    return out


def _yaml_str(text: str) -> str:
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("\t", "\\t")
    return f'"{escaped}"'
