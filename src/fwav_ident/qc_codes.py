"""The registry of QC problem codes: one entry per code the readers, sidecar loader and ingest record.

A ``Problem(severity, code, message, where)`` (`fwav_ident.exceptions`) names its code by a plain
string; this module is the one list of those strings, with the severity each can have, the stage
that records it and a one-line meaning. `docs/data-contract.md` section 5 shows the list as a table
generated from :data:`CODES` (``python -m fwav_ident.docs_gen``), and ``fwav-ident check`` uses
:func:`describe` to explain a code.

To add a code, add one :func:`_code` line in the group of the module that records it; a code that
is recorded but not registered still works (:func:`describe` says so), and the documentation test
names it.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class QCCode:
    """One problem code.

    Attributes
    ----------
    code : str
        The string recorded in ``Problem.code``.
    severity : str
        ``error``, ``warning`` or ``info``, or several joined by `` / `` when the reader decides
        by amount (``warning / error``).
    source : str
        Where it is recorded: ``sidecar``, ``csv``, ``flight`` (all flight readers unless the
        meaning names one), ``ingest`` or ``discover``.
    meaning : str
        One line: what was found.
    """

    code: str
    severity: str
    source: str
    meaning: str


CODES: dict[str, QCCode] = {}


def _code(code: str, severity: str, source: str, meaning: str) -> None:
    key = f"{source}:{code}"
    CODES[key] = QCCode(code, severity, source, meaning)


# ---- sidecar loader (io.sidecar) ----
_code("sidecar_missing", "error / warning", "sidecar",
      "no `<stem>.yaml` beside the log; an error unless config `defaults.<kind>` supply every "
      "required field")
_code("sidecar_unreadable", "error", "sidecar", "the sidecar cannot be read as UTF-8 text")
_code("yaml_syntax", "error", "sidecar", "YAML syntax error (line from the YAML mark)")
_code("duplicate_key", "error", "sidecar", "a key appears twice in one mapping")
_code("unknown_key", "error", "sidecar",
      "a key the schema does not allow, at any depth (allowed keys and a close match listed)")
_code("wrong_type", "error", "sidecar",
      "a value of the wrong type, a `recorded` that is not ISO-8601, or a sidecar that is not a "
      "mapping")
_code("kind_mismatch", "error", "sidecar", "`kind` differs from the folder the log is in")
_code("missing_field", "error", "sidecar", "a required field is missing after merging defaults")
_code("bad_value", "error", "sidecar", "a value outside its enumeration or range")
_code("schema_violation", "error", "sidecar", "any other schema rule")

# ---- CSV logs (io.csvlog) ----
_code("unreadable_file", "error", "csv", "the file cannot be opened or parsed")
_code("empty_file", "error", "csv", "zero bytes, only whitespace, or only comment/skipped lines")
_code("header_only", "error", "csv", "a header line but no data rows")
_code("binary_file", "error", "csv", "a NUL byte or more than 1 % control bytes in the first MiB")
_code("encoding_error", "error", "csv", "bytes that are not text in the declared encoding")
_code("unknown_dialect", "error", "csv", "`csv.encoding` names no known text encoding")
_code("malformed_row", "error", "csv", "a data row with more fields than the header")
_code("missing_field", "error", "csv",
      "`csv.header: false` without `csv.names`, or `encoder_count` without "
      "`encoder.counts_per_rev`")
_code("missing_column", "error", "csv", "a required column is neither canonically named nor mapped")
_code("unknown_unit", "error", "csv", "`columns.<key>.unit` is not known to the units library")
_code("wrong_dimension", "error", "csv", "the unit has another dimension than the canonical column")
_code("text_in_numeric", "error", "csv", "a numeric column holds text (cell and count shown)")
_code("bad_timestamp", "error", "csv", "an ISO-8601 time column holds something else")
_code("nan_run", "warning", "csv",
      "non-finite values in at most 1 % of a column, in runs shorter than 1 s: samples dropped")
_code("nan_excess", "error", "csv", "more non-finite values than that in a required column")
_code("optional_column_dropped", "warning", "csv",
      "more non-finite values than that in an optional column: the column is left out")
_code("time_backwards", "error", "csv", "time decreases")
_code("duplicate_time", "warning", "csv",
      "duplicated timestamps in at most 1 % of samples: later duplicates dropped")
_code("duplicate_time_excess", "error", "csv", "duplicated timestamps in more than 1 % of samples")
_code("too_few_samples", "error", "csv", "fewer than two usable samples remain")
_code("bad_flag", "error", "csv", "`saturated` holds a value other than 0 or 1")
_code("duplicate_column", "error", "csv", "two columns of the file have the same header")
_code("line_too_long", "error", "csv", "a line longer than the reader's line-length limit (64 KiB)")

# ---- flight readers (io.mavlink, io.dataflash, io.mcap_reader, io.flight_common) ----
_code("empty_file", "error", "flight", "a flight log of zero bytes")
_code("unreadable", "error", "flight", "the file cannot be opened or is not of its format")
_code("no_flight_signals", "error", "flight",
      "none of the canonical flight signals found (channels present listed)")
_code("bad_signal_override", "error", "flight", "a sidecar `signals:` entry that cannot be used")
_code("unknown_field", "error", "flight", "an override names a field its message lacks "
      "(tlog, DataFlash)")
_code("unknown_unit", "error", "flight", "an override `unit` unknown to the units library")
_code("wrong_dimension", "error", "flight", "an override `unit` of the wrong dimension")
_code("time_backwards", "error", "flight", "the vehicle clock runs backwards")
_code("duplicate_timestamps", "warning / error", "flight",
      "duplicated timestamps (warning up to 1 % of samples)")
_code("undecodable_messages", "warning / error", "flight",
      "MCAP messages that do not decode (error when nothing decodes)")
_code("truncated", "warning / error", "flight",
      "the file is cut off mid-write (error when nothing usable remains)")
_code("bad_packets", "warning", "flight", "corrupt packets or records, counted (tlog, DataFlash)")
_code("missing_signals", "warning", "flight", "some canonical flight signals are missing")
_code("override_source_missing", "warning", "flight",
      "an override's source is not in this file: the default source is used")
_code("nan_run", "warning", "flight", "non-finite samples dropped")
_code("non_numeric_values", "warning", "flight", "non-numeric values in an MCAP JSON field")
_code("no_vehicle_clock", "warning", "flight", "no vehicle clock: the host clock is used (tlog)")
_code("no_time_field", "warning", "flight", "a DataFlash message without a time field")
_code("host_clock_bursts", "info", "flight",
      "messages stamped only by the host clock arrive in bursts (tlog)")

# ---- ingest (pipeline.ingest) and discovery (pipeline.discover) ----
_code("unknown_format", "error", "ingest", "the file extension is not a log of its kind")
_code("bad_use_window", "error", "ingest", "`use.end_s` is not after `use.start_s`")
_code("empty_use_window", "error", "ingest", "the `use` window keeps no samples")
_code("use_window", "info", "ingest", "the `use` window kept part of the log")
_code("excluded", "info", "ingest", "the sidecar's `exclude` leaves the log out")
_code("outside_raw_data", "error", "ingest",
      "the log or its sidecar is a link that resolves outside raw_data/ (not read)")
_code("read_timeout", "error", "ingest",
      "reading the log took longer than the per-file budget (config `qc.read_budget_s`)")
_code("reader_crash", "error", "ingest",
      "the reader failed unexpectedly (a bug: the exception is quoted)")


def codes() -> list[QCCode]:
    """Every registered code, grouped by source in registration order."""
    return list(CODES.values())


def describe(code: str, source: str | None = None) -> QCCode | None:
    """The registry entry of a code, preferring ``source`` when several stages use the code.

    Parameters
    ----------
    code : str
        The problem code.
    source : str, optional
        ``sidecar``, ``csv``, ``flight``, ``ingest`` or ``discover``.

    Returns
    -------
    QCCode or None
        None when the code is not registered.
    """
    if source is not None and f"{source}:{code}" in CODES:
        return CODES[f"{source}:{code}"]
    for entry in CODES.values():
        if entry.code == code:
            return entry
    return None


def registered(code: str) -> bool:
    """True when any stage registers ``code``."""
    return describe(code) is not None
