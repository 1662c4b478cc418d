"""Bench CSV logs to canonical wide tables (docs/data-contract.md section 2, QC table of section 5).

:func:`read_csv_log` reads a dynamometer, geartrain-sweep, drive-line-sweep or discharge CSV with the
dialect its sidecar declares (comma, one header row, ``.`` decimal, UTF-8 by default; never guessed),
maps vendor columns to canonical ones with their units and calibration, unwraps absolute-encoder
counts and checks the time axis and the values. The parse is vectorised (pandas' C engine straight
to float64; measured faster and leaner than its pyarrow engine on two shared cores), and the file
is re-read line by line only to name the line of a defect.
"""

from __future__ import annotations

import codecs
import csv
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident.exceptions import LogRejected, Problem, printable
from fwav_ident.io import ReadResult
from fwav_ident.io.units import UnitProblem, factor_offset
from fwav_ident.nomenclature import (
    CANONICAL_COLUMNS,
    CANONICAL_UNITS,
    REQUIRED_SIGNALS,
    columns_for_kind,
)

#: Largest share of samples that may be non-finite (per column) or duplicated in time and still be dropped.
MAX_DROP_FRACTION = 0.01
#: Longest run of non-finite samples that may still be dropped [s].
MAX_NAN_RUN_S = 1.0
#: Longest line a CSV log may hold [bytes] (a data row is ~100 bytes; a header with 1000 columns fits).
MAX_LINE_BYTES = 64 * 1024
#: The only tokens that are non-finite values (with the empty field); any other text is an error.
NON_FINITE_TOKENS = ("nan", "NaN", "inf", "-inf")
_HEAD_BYTES = 1 << 20
_ISO = "iso8601"


@dataclass(frozen=True)
class Dialect:
    """A CSV dialect as declared by the sidecar ``csv:`` block (defaults: the contract's dialect)."""

    delimiter: str = ","
    decimal: str = "."
    header: bool = True
    names: tuple[str, ...] | None = None
    encoding: str = "utf-8"
    skip_rows: int = 0

    @classmethod
    def from_sidecar(cls, sidecar: dict) -> Dialect:
        c = dict(sidecar.get("csv") or {})
        if c.get("names") is not None:
            c["names"] = tuple(c["names"])
        return cls(**c)

    @property
    def codec(self) -> str:
        """Python codec; UTF-8 accepts a byte-order mark."""
        return "utf-8-sig" if self.encoding.lower().replace("_", "-") in ("utf-8", "utf8") else self.encoding


@dataclass(frozen=True)
class ColumnSpec:
    """How one canonical column is made from one raw column: ``(convert(raw, unit) * scale + offset)``."""

    key: str
    canonical: str
    source: str
    unit: str | None
    scale: float = 1.0
    offset: float = 0.0

    @property
    def label(self) -> str:
        """``column voltage_V`` or ``column 'Vbatt' (voltage_V)`` for messages."""
        same = self.source == self.canonical
        return f"column {self.canonical}" if same else f"column {self.source!r} ({self.canonical})"


@dataclass(frozen=True)
class Layout:
    """Where things are in the file: lines are 1-based and count comment and header lines."""

    skip: int                 # physical lines before the header (or before the data without header)
    header_line: int | None
    data_line: int            # first line that may hold data
    fields: tuple[str, ...]   # column names (header or declared names)


class _Reporter:
    """Builds problems that name the file, and maps data rows to file lines lazily."""

    def __init__(self, path: Path, dialect: Dialect, layout: Layout | None = None):
        self.path, self.dialect, self.layout = path, dialect, layout

    def problem(self, severity: str, code: str, text: str, **where: Any) -> Problem:
        where = {k: v for k, v in where.items() if v is not None}
        loc = f" line {where['line']}" if "line" in where else ""
        return Problem(severity, code, f"{printable(self.path.name)}{loc}: {text}", {"file": str(self.path), **where})

    def error(self, code: str, text: str, previous: list[Problem] | None = None, **where: Any) -> LogRejected:
        return LogRejected([*(previous or []), self.problem("error", code, text, **where)])

    def lines_of(self, rows) -> dict[int, int]:
        """File line (1-based) of each data row index in ``rows`` (blank lines hold no row)."""
        wanted = sorted({int(r) for r in rows})
        out: dict[int, int] = {}
        if not wanted:
            return out
        row, k = -1, 0
        with open(self.path, encoding=self.dialect.codec, errors="replace", newline="") as fh:
            for number, line in enumerate(fh, start=1):
                if number < self.layout.data_line or not line.strip():
                    continue
                row += 1
                while k < len(wanted) and wanted[k] == row:
                    out[row] = number
                    k += 1
                if k == len(wanted):
                    break
        return out

    def line_of(self, row: int) -> int | None:
        return self.lines_of([row]).get(int(row))


# --------------------------------------------------------------------------- file and dialect
def _check_head(path: Path, dialect: Dialect) -> str:
    """First MiB of the file as text; rejects missing, empty, binary and undecodable files."""
    rep = _Reporter(path, dialect)
    try:
        with open(path, "rb") as fh:
            head = fh.read(_HEAD_BYTES)
            complete = not fh.read(1)
    except OSError as exc:
        raise rep.error("unreadable_file", f"cannot be read ({exc.strerror or exc})") from exc
    if not head.strip():
        raise rep.error("empty_file", "the file is empty (expected a header line and data rows)")
    controls = sum(head.count(bytes([b])) for b in (*range(0, 9), 11, 12, *range(14, 32)))
    wide = dialect.codec.lower().replace("_", "-").startswith(("utf-16", "utf-32", "utf16", "utf32"))
    if not wide and (b"\x00" in head or controls > 0.01 * len(head)):
        first = next(i for i, b in enumerate(head) if b < 9 or b in (11, 12) or 14 <= b < 32)
        raise rep.error("binary_file", f"binary data, not CSV text (control byte 0x{head[first]:02x} at byte "
                        f"offset {first}); expected {dialect.encoding} text with one row per line",
                        offset=first)
    if not complete and b"\n" not in head:
        raise rep.error("line_too_long", f"line 1 is longer than {MAX_LINE_BYTES} bytes (no line break "
                        f"in the first {_HEAD_BYTES} bytes; the line-length limit of a CSV log); "
                        "expected one row per line", line=1)
    try:
        if not getattr(codecs.lookup(dialect.codec), "_is_text_encoding", True):
            raise LookupError(dialect.codec)
        decoder = codecs.getincrementaldecoder(dialect.codec)()
        return decoder.decode(head, final=complete)
    except UnicodeDecodeError as exc:
        line = head[: exc.start].count(b"\n") + 1
        raise rep.error("encoding_error", f"bytes that are not {dialect.encoding} text at byte offset "
                        f"{exc.start}; declare the encoding in the sidecar (csv: {{encoding: latin-1}})",
                        line=line, offset=exc.start) from exc
    except LookupError as exc:
        raise rep.error("unknown_dialect", f"csv.encoding {printable(dialect.encoding)!r} is not a known "
                        "text encoding (expected e.g. utf-8, latin-1, cp1252)") from exc
    except (TypeError, ValueError) as exc:  # a codec that does not decode bytes to text
        raise rep.error("unknown_dialect", f"csv.encoding {printable(dialect.encoding)!r} does not decode "
                        "bytes to text (expected e.g. utf-8, latin-1, cp1252)") from exc


def _layout(path: Path, dialect: Dialect, head: str) -> Layout:
    """Locate the header after ``skip_rows`` lines and ``#`` comment (or blank) lines."""
    rep = _Reporter(path, dialect)
    lines = head.lstrip("\ufeff").splitlines()
    i = dialect.skip_rows
    while i < len(lines) and (not lines[i].strip() or lines[i].lstrip().startswith("#")):
        i += 1
    if i >= len(lines):
        raise rep.error("empty_file", f"no header or data line (only {len(lines)} comment, blank or "
                        "skipped lines); expected a header line and data rows")
    has_data = any(s.strip() for s in lines[i + (1 if dialect.header else 0):])
    if dialect.header:
        if len(lines[i].encode("utf-8", "replace")) > MAX_LINE_BYTES:
            raise rep.error("line_too_long", f"the header line is longer than {MAX_LINE_BYTES} bytes "
                            "(the line-length limit of a CSV log)", line=i + 1)
        try:
            fields = tuple(f.strip() for f in next(csv.reader([lines[i]], delimiter=dialect.delimiter)))
        except (csv.Error, StopIteration) as exc:
            raise rep.error("malformed_row", f"the header line cannot be split into fields ({exc})",
                            line=i + 1) from exc
        _check_unique(fields, rep, line=i + 1, what="header")
        if not has_data:
            raise rep.error("header_only", f"a header ({', '.join(fields)}) but no data rows "
                            "(expected at least two samples)", line=i + 1)
        return Layout(i, i + 1, i + 2, fields)
    if not dialect.names:
        raise rep.error("missing_field", "csv.header is false but csv.names is not given "
                        "(expected the list of column names)", key="csv.names")
    _check_unique(dialect.names, rep, line=None, what="csv.names")
    return Layout(i, None, i + 1, dialect.names)


def _check_unique(fields, rep: _Reporter, line: int | None, what: str) -> None:
    """A column name that appears twice is an error (the parser would rename one silently)."""
    seen: set[str] = set()
    dups = [f for f in fields if f in seen or seen.add(f)]
    if dups:
        names = ", ".join(repr(printable(d)) for d in dict.fromkeys(dups))
        raise rep.error("duplicate_column", f"column name(s) {names} appear more than once in the {what} "
                        "(expected each column name once)", line=line, column=printable(dups[0]))


# ------------------------------------------------------------------------------ column mapping
def _column_specs(sidecar: dict, layout: Layout) -> dict[str, ColumnSpec]:
    """Canonical key -> spec, from sidecar ``columns:`` and canonically named columns."""
    mapping = sidecar.get("columns") or {}
    specs: dict[str, ColumnSpec] = {}
    for key, canonical in CANONICAL_COLUMNS.items():
        m = mapping.get(key)
        if m is not None:
            specs[key] = ColumnSpec(key, canonical, m.get("name", canonical), m.get("unit"),
                                    float(m.get("scale", 1.0)), float(m.get("offset", 0.0)))
        elif canonical in layout.fields:
            specs[key] = ColumnSpec(key, canonical, canonical, None)
        elif key == "time" and "timestamp" in layout.fields:
            specs[key] = ColumnSpec(key, canonical, "timestamp", _ISO)
    return specs


def _missing_columns(kind: str, specs: dict[str, ColumnSpec], layout: Layout, dialect: Dialect,
                     rep: _Reporter) -> list[Problem]:
    problems = []
    found = list(layout.fields)
    where = f"found columns {found}" + (f" (header line {layout.header_line}, delimiter "
                                        f"{dialect.delimiter!r})" if layout.header_line else " (csv.names)")
    hint = ""
    if len(found) == 1:
        for d in (";", "\t", "|"):
            if d in found[0] and d != dialect.delimiter:
                hint = (f"; the header contains {d!r}: if the file is {d!r}-separated, declare "
                        f"csv: {{delimiter: {d!r}}} in the sidecar")
    for spec in specs.values():
        if spec.source not in found:
            problems.append(rep.problem("error", "missing_column",
                                        f"columns.{spec.key} names column {spec.source!r}, which is not in "
                                        f"the file; {where}", column=spec.canonical, key=f"columns.{spec.key}"))
    absent = []
    for entry in REQUIRED_SIGNALS[kind]:
        keys = entry if isinstance(entry, tuple) else (entry,)
        if not any(k in specs for k in keys):
            absent.append(" or ".join(CANONICAL_COLUMNS[k] for k in keys))
    if absent:
        problems.append(rep.problem("error", "missing_column",
                                    f"missing required column(s) {', '.join(absent)} for a {kind} log; {where}; "
                                    "expected the canonical names or a mapping under columns: in the sidecar"
                                    + hint, column=absent[0]))
    return problems


def _unit_factors(specs: dict[str, ColumnSpec], rep: _Reporter) -> tuple[dict[str, tuple[float, float]],
                                                                          list[Problem]]:
    """(factor, offset) per key including calibration; problems for unknown or wrong units."""
    out, problems = {}, []
    for key, spec in specs.items():
        target = CANONICAL_UNITS[spec.canonical]
        f, o = 1.0, 0.0
        if spec.unit == _ISO and key != "time":
            problems.append(rep.problem("error", "wrong_dimension", f"{spec.label}: "
                                        "unit iso8601 is only valid for time", column=spec.canonical))
        elif spec.unit not in (None, _ISO):
            try:
                f, o = factor_offset(spec.unit, target or "dimensionless")
            except UnitProblem as exc:
                problems.append(rep.problem("error", exc.code, f"{spec.label}: "
                                            f"{exc}", column=spec.canonical, key=f"columns.{key}.unit"))
        out[key] = (f * spec.scale, o * spec.scale + spec.offset)
    return out, problems


# ---------------------------------------------------------------------------------- parsing
def _check_field_counts(path: Path, dialect: Dialect, layout: Layout, rep: _Reporter,
                        chunk_bytes: int = 1 << 24) -> None:
    """Reject a line longer than :data:`MAX_LINE_BYTES`, and a data row with more or fewer fields
    than the header (the parser would drop extra fields, or fill missing ones with NaN).

    Vectorised over chunks of the raw bytes: line lengths and delimiters are counted per line with
    numpy. The last line of a file without a final newline may be short (a file cut off
    mid-write: its missing cells become non-finite values, docs/data-contract.md section 5). Field
    counts are not checked in chunks that contain a quote character (a quoted field may hold the
    delimiter), nor in encodings where the delimiter is not one byte (UTF-16/32: only there the
    line length is not checked either).
    """
    delim = dialect.delimiter.encode(dialect.codec.replace("-sig", ""), errors="ignore")
    if len(delim) != 1 or dialect.codec.lower().startswith(("utf-16", "utf-32", "utf16", "utf32")):
        return
    expected = len(layout.fields) - 1
    first_line, carry = 1, b""
    with open(path, "rb") as fh:
        while True:
            block = fh.read(chunk_bytes)
            data = carry + block
            cut = data.rfind(b"\n") + 1 if block else len(data)
            chunk, carry = data[:cut], data[cut:]
            if len(carry) > MAX_LINE_BYTES:
                cut = len(data)  # the line is too long whatever follows: check it now
                chunk, carry = data, b""
            if chunk:
                arr = np.frombuffer(chunk, dtype=np.uint8)
                ends = np.flatnonzero(arr == 10)
                unterminated = ends.size == 0 or ends[-1] != arr.size - 1
                if unterminated:
                    ends = np.append(ends, arr.size)  # last line without newline
                starts = np.concatenate(([0], ends[:-1] + 1))
                lengths = ends - starts
                numbers = first_line + np.arange(ends.size)
                long = np.flatnonzero(lengths > MAX_LINE_BYTES)
                if long.size:
                    raise rep.error("line_too_long", f"a line of {int(lengths[long[0]])} bytes or more; "
                                    f"the line-length limit of a CSV log is {MAX_LINE_BYTES} bytes "
                                    "(expected one row of values per line)", line=int(numbers[long[0]]))
                if b'"' not in chunk:
                    before = np.searchsorted(np.flatnonzero(arr == delim[0]), ends)  # delimiters before each end
                    counts = np.diff(before, prepend=0)
                    ink = np.cumsum((arr != 32) & (arr != 9) & (arr != 13) & (arr != 10))
                    ink_at_end = np.where(ends > 0, ink[np.maximum(ends - 1, 0)], 0)
                    blank = np.diff(ink_at_end, prepend=0) == 0  # empty or only blanks
                    if ends.size and ends[0] == 0:
                        blank[0] = True
                    data_rows = (numbers >= layout.data_line) & ~blank
                    last_cut = np.zeros(ends.size, dtype=bool)
                    if not block and unterminated:
                        last_cut[-1] = True  # cut off mid-write: a short last row is tolerated
                    bad = np.flatnonzero(data_rows & ((counts > expected) | ((counts < expected) & ~last_cut)))
                    if bad.size:
                        line, n = int(numbers[bad[0]]), int(counts[bad[0]]) + 1
                        more = "more" if n > expected + 1 else "fewer"
                        raise rep.error("malformed_row", f"{n} fields where the file has {expected + 1} "
                                        f"columns (delimiter {printable(dialect.delimiter)!r}; {bad.size} row(s) "
                                        f"with {more} or a different number of fields in this part of the "
                                        "file; expected every row to have one field per column)", line=line)
                first_line += ends.size
            if not block:
                return


def _parse(path: Path, dialect: Dialect, layout: Layout, specs: dict[str, ColumnSpec],
           rep: _Reporter) -> pd.DataFrame:
    """Parse the needed columns with pandas' C engine, straight to float64 where numeric.

    The C engine parses every declared dialect, tolerates a short last row (its cells become NaN)
    and names the file line of a malformed one. If a numeric column holds text, the file is
    re-read with type inference (the slow path, only on error) so the cell can be located.
    """
    usecols = sorted({s.source for s in specs.values()})
    iso = {s.source for s in specs.values() if s.unit == _ISO}
    kwargs: dict[str, Any] = dict(sep=dialect.delimiter, decimal=dialect.decimal, skiprows=layout.skip,
                                  usecols=usecols, encoding=dialect.codec, engine="c", skip_blank_lines=True,
                                  keep_default_na=False, na_values=list(NON_FINITE_TOKENS[:2]))
    if dialect.header:
        kwargs["header"] = 0
    else:
        kwargs.update(header=None, names=list(dialect.names))
    try:
        try:
            return pd.read_csv(path, dtype={c: np.float64 for c in usecols if c not in iso}, **kwargs)
        except pd.errors.ParserError:
            raise
        except ValueError:  # a cell that is not a number: infer types, _numeric names the cell
            return pd.read_csv(path, low_memory=False, **kwargs)
    except UnicodeDecodeError as exc:
        raise rep.error("encoding_error", f"text that is not {dialect.encoding} ({exc.reason}); declare the "
                        "encoding in the sidecar (csv: {encoding: latin-1})") from exc
    except (pd.errors.ParserError, ValueError) as exc:
        m = re.search(r"in line (\d+), saw (\d+)", str(exc))
        if m:
            raise rep.error("malformed_row", f"{m.group(2)} fields where the file has {len(layout.fields)} "
                            f"columns (delimiter {dialect.delimiter!r})", line=int(m.group(1))) from exc
        text = re.sub(r"'[^']*'|\"[^\"]*\"", "'...'", " ".join(str(exc).split()))[:300]
        raise rep.error("unreadable_file", f"not parseable as CSV: {printable(text)}") from exc


def _numeric(series: pd.Series, spec: ColumnSpec, rep: _Reporter) -> np.ndarray:
    """float64 values of a column; a text cell is an error naming its line, column and text."""
    if pd.api.types.is_bool_dtype(series) or pd.api.types.is_numeric_dtype(series):
        return series.to_numpy(dtype=np.float64, na_value=np.nan)
    values = pd.to_numeric(series, errors="coerce")
    text = series.astype("string").str.strip()
    bad = np.flatnonzero((values.isna() & text.notna() & (text != "")).to_numpy())
    if bad.size == 0:
        return values.to_numpy(dtype=np.float64, na_value=np.nan)
    row = int(bad[0])
    line = rep.line_of(row)
    more = f" ({bad.size} such cells, first shown)" if bad.size > 1 else ""
    cell = str(series.iloc[row])
    if spec.key == "time" and re.match(r"\s*\d{4}-\d{2}-\d{2}", cell):
        more += "; for timestamps declare columns: {time: {name: ..., unit: iso8601}}"
    raise rep.error("text_in_numeric", f"{spec.label} holds text that is not a number "
                    f"({_describe(cell)}){more}; expected a number with decimal point "
                    f"{rep.dialect.decimal!r}, or one of {', '.join(NON_FINITE_TOKENS)} or an empty "
                    "field for a missing value", line=line, column=spec.canonical)


def _describe(cell: str) -> str:
    """What a cell holds, without quoting it (a reason never quotes file content)."""
    kinds = []
    if any(c.isalpha() for c in cell):
        kinds.append("letters")
    if any(c.isdigit() for c in cell):
        kinds.append("digits")
    if any(not c.isalnum() and not c.isspace() for c in cell):
        kinds.append("symbols")
    return f"{len(cell)} characters: {', '.join(kinds) or 'blanks'}"


def _seconds(series: pd.Series, spec: ColumnSpec, rep: _Reporter) -> np.ndarray:
    """ISO-8601 timestamps to seconds from the first sample."""
    if pd.api.types.is_datetime64_any_dtype(series):
        ts = series if series.dt.tz is not None else series.dt.tz_localize("UTC")
    else:
        ts = pd.to_datetime(series, format="ISO8601", utc=True, errors="coerce")
        bad = np.flatnonzero((ts.isna() & series.notna()).to_numpy())
        if bad.size:
            row = int(bad[0])
            raise rep.error("bad_timestamp", f"{spec.label} holds a value that is not a timestamp "
                            f"({_describe(str(series.iloc[row]))}); "
                            "expected an ISO-8601 timestamp such as 2026-03-14T10:22:00.125Z",
                            line=rep.line_of(row), column="time_s")
    valid = ts.dropna()
    if valid.empty:
        return np.full(len(ts), np.nan)
    return (ts - valid.iloc[0]).dt.total_seconds().to_numpy(dtype=np.float64, na_value=np.nan)


def _unwrap(counts: np.ndarray, counts_per_rev: int) -> np.ndarray:
    """Unwrap absolute-encoder counts that wrap at ``counts_per_rev`` (steps below half a turn)."""
    out = counts.copy()
    ok = np.isfinite(counts)
    c = counts[ok]
    if c.size > 1:
        step = np.diff(c)
        step -= counts_per_rev * np.round(step / counts_per_rev)
        out[ok] = c[0] + np.concatenate(([0.0], np.cumsum(step)))
    return out


# ------------------------------------------------------------------------------------------ QC
def _runs(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and end (inclusive) indices of the runs of True in ``mask``."""
    d = np.diff(np.concatenate(([0], mask.view(np.int8), [0])))
    return np.flatnonzero(d == 1), np.flatnonzero(d == -1) - 1


def _filled_time(t: np.ndarray) -> np.ndarray:
    ok = np.isfinite(t)
    if ok.all() or ok.sum() < 2:
        return t
    idx = np.arange(t.size)
    return np.interp(idx, idx[ok], t[ok])


def _non_finite(cols: dict[str, np.ndarray], required: set[str], rep: _Reporter,
                problems: list[Problem]) -> np.ndarray:
    """Rows to keep; a few short non-finite runs are dropped with a warning, more is an error.

    An optional column with too many non-finite values is removed from the table (warning).
    """
    t_fill = _filled_time(cols["time_s"])
    n = t_fill.size
    keep = np.ones(n, dtype=bool)
    errors: list[Problem] = []
    for name in list(cols):
        bad = ~np.isfinite(cols[name])
        count = int(bad.sum())
        if not count:
            continue
        starts, ends = _runs(bad)
        lengths = t_fill[ends] - t_fill[starts]
        k = int(np.nanargmax(lengths)) if np.isfinite(lengths).any() else 0
        longest = float(lengths[k]) if np.isfinite(lengths[k]) else float("nan")
        t0 = float(t_fill[starts[k]]) if np.isfinite(t_fill[starts[k]]) else None
        line = rep.line_of(int(starts[k]))
        where = dict(column=name, line=line, time_s=t0)
        small = count <= MAX_DROP_FRACTION * n and longest < MAX_NAN_RUN_S
        if small:
            problems.append(rep.problem("warning", "nan_run", f"{name}: {count} non-finite samples dropped "
                                        f"(longest run {longest:.3g} s)", **where))
            keep &= ~bad
            continue
        text = (f"{name}: {count} non-finite samples ({100 * count / n:.2f} % of {n}, {starts.size} runs, "
                f"longest {longest:.3g} s starting at t = {t0} s); expected at most "
                f"{100 * MAX_DROP_FRACTION:g} % in runs shorter than {MAX_NAN_RUN_S:g} s")
        if name in required:
            errors.append(rep.problem("error", "nan_excess", text, **where))
        else:
            problems.append(rep.problem("warning", "optional_column_dropped", text + "; column left out", **where))
            del cols[name]
    if errors:
        raise LogRejected([*problems, *errors])
    return keep


def _check_time(t: np.ndarray, rows: np.ndarray, rep: _Reporter, problems: list[Problem]) -> np.ndarray:
    """Rows (positions in ``t``) to keep: backwards time is an error, later duplicates are dropped."""
    if t.size < 2:
        raise rep.error("too_few_samples", f"{t.size} usable sample(s); expected at least 2", previous=problems)
    step = np.diff(t)
    back = np.flatnonzero(step < 0)
    if back.size:
        i = int(back[0]) + 1
        raise rep.error("time_backwards", f"time goes backwards: time_s = {t[i]:.6g} s after {t[i - 1]:.6g} s "
                        f"({back.size} place(s)); expected non-decreasing time", previous=problems,
                        line=rep.line_of(rows[i]), column="time_s", time_s=float(t[i]))
    dup = np.flatnonzero(step == 0) + 1
    keep = np.ones(t.size, dtype=bool)
    if dup.size:
        i = int(dup[0])
        where = dict(line=rep.line_of(rows[i]), column="time_s", time_s=float(t[i]))
        share = dup.size / t.size
        if share > MAX_DROP_FRACTION:
            raise rep.error("duplicate_time_excess", f"{dup.size} duplicated timestamps ({100 * share:.2f} % of "
                            f"{t.size} samples, first at t = {t[i]:.6g} s); expected at most "
                            f"{100 * MAX_DROP_FRACTION:g} %", previous=problems, **where)
        problems.append(rep.problem("warning", "duplicate_time", f"time_s: {dup.size} duplicated timestamps "
                                    f"dropped (later samples kept out; first at t = {t[i]:.6g} s)", **where))
        keep[dup] = False
    return keep


def _check_flag(values: np.ndarray, rows: np.ndarray, rep: _Reporter, problems: list[Problem]) -> None:
    bad = np.flatnonzero((values != 0) & (values != 1))
    if bad.size:
        i = int(bad[0])
        raise rep.error("bad_flag", f"saturated is {values[i]:g}; expected 0 or 1", previous=problems,
                        line=rep.line_of(rows[i]), column="saturated")


def _sample_rates(t: np.ndarray, names: list[str]) -> dict[str, float]:
    step = np.diff(t)
    step = step[step > 0]
    rate = float(1.0 / np.median(step)) if step.size else float("nan")
    return {name: rate for name in names if name != "time_s"}


def _canonical_columns(frame: pd.DataFrame, specs: dict[str, ColumnSpec],
                       factors: dict[str, tuple[float, float]], rep: _Reporter) -> dict[str, np.ndarray]:
    """Canonical name -> float64 values in the canonical unit, calibration applied."""
    cols: dict[str, np.ndarray] = {}
    for key, spec in specs.items():
        series = frame[spec.source]
        if spec.unit == _ISO or (key == "time" and pd.api.types.is_datetime64_any_dtype(series)):
            values = _seconds(series, spec, rep)
        else:
            values = _numeric(series, spec, rep)
        f, o = factors[key]
        cols[spec.canonical] = values if (f, o) == (1.0, 0.0) else values * f + o
    return cols


# ------------------------------------------------------------------------------------ public API
def read_csv_log(path: str | Path, kind: str, sidecar: dict) -> ReadResult:
    """Read one bench CSV log into the canonical wide table.

    Parameters
    ----------
    path : str or Path
        The log file.
    kind : str
        ``dynamometer``, ``geartrain_sweep``, ``driveline_sweep``, ``discharge`` or ``wing_bench``.
    sidecar : dict
        The merged, validated metadata from :func:`fwav_ident.io.sidecar.load_sidecar`; this function
        uses ``csv``, ``columns`` and ``encoder.counts_per_rev``.

    Returns
    -------
    ReadResult
        ``table``: float64 columns of ``nomenclature.columns_for_kind(kind)`` that the log holds,
        ``time_s`` first [SI; temperature in degC]; ``encoder_count`` unwrapped (integer-valued),
        ``angle_rad`` derived from it when the log has no angle; ``saturated`` 0/1.
        ``problems``: warnings (samples dropped). ``info``: ``n_samples``, ``duration_s``,
        ``sample_rate_Hz`` (median per column), ``bad_packets`` (0), ``columns`` (canonical ->
        source column), ``rows_read``, ``rows_dropped``.

    Raises
    ------
    LogRejected
        For every defect that rejects the log (codes in docs/qc-codes.md); each problem names the
        file and, where it applies, the line (1-based, counting comment and header lines), column
        and time.

    Notes
    -----
    The dialect is never guessed. Canonical values are ``convert(raw, unit) * scale + offset``; a
    mapped column without ``unit`` is taken to be in the canonical unit. Non-finite values in at most
    1 % of a column, in runs shorter than 1 s, are dropped (the run length is the time from its first
    to its last sample); later duplicates of a timestamp are dropped when at most 1 % of samples.
    """
    if kind not in REQUIRED_SIGNALS:
        raise ValueError(f"read_csv_log: kind {kind!r} is not a CSV kind (expected one of "
                         f"{', '.join(REQUIRED_SIGNALS)})")
    path = Path(path)
    dialect = Dialect.from_sidecar(sidecar)
    rep = _Reporter(path, dialect)
    layout = _layout(path, dialect, _check_head(path, dialect))
    rep.layout = layout
    specs = _column_specs(sidecar, layout)
    problems = _missing_columns(kind, specs, layout, dialect, rep)
    factors, unit_problems = _unit_factors(specs, rep)
    problems += unit_problems
    allowed = set(columns_for_kind(kind))
    specs = {k: s for k, s in specs.items() if s.canonical in allowed}
    counts_per_rev = (sidecar.get("encoder") or {}).get("counts_per_rev")
    if "encoder_count" in specs and counts_per_rev is None:
        problems.append(rep.problem("error", "missing_field", "the log has encoder_count but the sidecar has "
                                    "no encoder.counts_per_rev (expected e.g. encoder: {counts_per_rev: 4096})",
                                    key="encoder.counts_per_rev"))
    if problems:
        raise LogRejected(problems)
    _check_field_counts(path, dialect, layout, rep)
    frame = _parse(path, dialect, layout, specs, rep)
    if frame.empty:
        raise rep.error("header_only", "no data rows after the header (expected at least two samples)",
                        line=layout.header_line)
    cols = _canonical_columns(frame, specs, factors, rep)
    rows_read = len(frame)
    del frame
    if "encoder_count" in cols:
        cols["encoder_count"] = _unwrap(cols["encoder_count"], int(counts_per_rev))
        if "angle_rad" not in cols:
            cols["angle_rad"] = cols["encoder_count"] * (2.0 * np.pi / counts_per_rev)
    required = {CANONICAL_COLUMNS[k] for e in REQUIRED_SIGNALS[kind] for k in (e if isinstance(e, tuple) else (e,))}
    problems = []
    keep = _non_finite(cols, required, rep, problems)
    rows = np.flatnonzero(keep)
    keep2 = _check_time(cols["time_s"][rows], rows, rep, problems)
    rows = rows[keep2]
    if "saturated" in cols:
        _check_flag(cols["saturated"][rows], rows, rep, problems)
    order = [c for c in columns_for_kind(kind) if c in cols]
    table = pd.DataFrame({c: (cols[c] if rows.size == rows_read else cols[c][rows]) for c in order})
    t = table["time_s"].to_numpy()
    info = {"n_samples": int(t.size), "duration_s": float(t[-1] - t[0]), "sample_rate_Hz": _sample_rates(t, order),
            "bad_packets": 0, "columns": {s.canonical: s.source for s in specs.values()},
            "rows_read": int(rows_read), "rows_dropped": int(rows_read - t.size)}
    return ReadResult(table=table, problems=problems, info=info)


def empty_table(kind: str) -> pd.DataFrame:
    """The empty canonical table of ``kind`` (float64 columns, ``time_s`` first), for rejected logs."""
    return pd.DataFrame({c: np.array([], dtype=np.float64) for c in columns_for_kind(kind)})


__all__ = ["empty_table", "Dialect", "ColumnSpec", "read_csv_log", "MAX_DROP_FRACTION", "MAX_NAN_RUN_S"]
