"""Bad-input corpus for CSV logs and sidecars (docs/data-contract.md section 5, QC defect table).

Every case is generated in ``tmp_path`` under ``<kind>/`` and run the way the pipeline runs a CSV
log (sidecar, then reader). Each asserts the status (rejected = LogRejected, or accepted with
warnings), the Problem code and what the message names (file, line, column, found vs expected).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from csvlog_helpers import BATTERY, DISCHARGE_META, discharge_columns, ingest, write_csv, write_yaml
from fwav_ident.exceptions import LogRejected, Problem

N = 2000          # samples per generated log; 1 % = 20 samples
RATE = 100.0      # Hz


@dataclass
class Case:
    """A generated log and what ingesting it must give."""

    log: object
    kind: str = "discharge"
    defaults: dict = field(default_factory=dict)
    status: str = "rejected"             # or "accepted"
    code: str | None = None              # code of the (first) error, or of the expected warning
    words: tuple[str, ...] = ()          # substrings of that problem's message
    where: dict = field(default_factory=dict)
    check: object = None                 # optional callable(result) for accepted logs


def _log(tmp, name="log", kind="discharge", meta=None, cols=None, rng=None, **csv_kw):
    folder = tmp / kind
    if meta is not False:
        write_yaml(folder / f"{name}.yaml", DISCHARGE_META if meta is None else meta)
    return write_csv(folder / f"{name}.csv", cols if cols is not None else discharge_columns(rng, N, RATE), **csv_kw)


def _with(rng, column, rows, value):
    cols = discharge_columns(rng, N, RATE)
    cols[column] = cols[column].astype(object)
    for r in rows:
        cols[column][r] = value
    return cols


# --------------------------------------------------------------------------------------- cases
def empty_file(tmp, rng):
    log = _log(tmp, cols={"x": []}, rng=rng)
    log.write_bytes(b"")
    return Case(log, code="empty_file", words=("log.csv", "empty"))


def header_only(tmp, rng):
    log = _log(tmp, rng=rng)
    log.write_text("time_s,voltage_V,current_A\n")
    return Case(log, code="header_only", words=("log.csv line 1", "no data rows"), where={"line": 1})


def missing_required_column(tmp, rng):
    cols = discharge_columns(rng, N, RATE)
    del cols["current_A"]
    return Case(_log(tmp, cols=cols), code="missing_column",
                words=("current_A", "found columns ['time_s', 'voltage_V']", "columns:"), where={"column": "current_A"})


def unknown_unit(tmp, rng):
    meta = {**DISCHARGE_META, "columns": {"voltage": {"name": "voltage_V", "unit": "bananas"}}}
    return Case(_log(tmp, meta=meta, rng=rng), code="unknown_unit", words=("voltage_V", "'bananas'", "V"),
                where={"column": "voltage_V"})


def wrong_dimension(tmp, rng):
    meta = {**DISCHARGE_META, "columns": {"voltage": {"name": "voltage_V", "unit": "mA"}}}
    return Case(_log(tmp, meta=meta, rng=rng), code="wrong_dimension", words=("voltage_V", "'mA'", "'V'"),
                where={"column": "voltage_V"})


def backwards_time(tmp, rng):
    cols = discharge_columns(rng, N, RATE)
    cols["time_s"][700] = cols["time_s"][699] - 0.05
    return Case(_log(tmp, cols=cols), code="time_backwards",
                words=("log.csv line 702", "backwards", "6.94 s after 6.99 s"), where={"line": 702, "column": "time_s"})


def duplicates_below_1pct(tmp, rng):
    cols = discharge_columns(rng, N, RATE)
    dup = [100, 500, 900, 1300, 1700]
    cols["time_s"][dup] = cols["time_s"][[d - 1 for d in dup]]
    cols["voltage_V"][dup] = -1.0  # the later duplicate must be the one dropped

    def check(res):
        assert len(res.table) == N - len(dup)
        assert (res.table["voltage_V"] > 0).all()
        assert res.info["rows_dropped"] == len(dup)
    return Case(_log(tmp, cols=cols), status="accepted", code="duplicate_time",
                words=("5 duplicated timestamps dropped",), where={"line": 102, "time_s": pytest.approx(0.99)},
                check=check)


def duplicates_above_1pct(tmp, rng):
    cols = discharge_columns(rng, N, RATE)
    dup = np.arange(50, 1950, 40)        # 48 duplicates = 2.4 %
    cols["time_s"][dup] = cols["time_s"][dup - 1]
    return Case(_log(tmp, cols=cols), code="duplicate_time_excess", words=("48 duplicated timestamps", "2.40 %", "1 %"))


def nan_run_below_threshold(tmp, rng):
    cols = _with(rng, "voltage_V", range(1200, 1212), "nan")   # 12 samples, 0.11 s

    def check(res):
        assert len(res.table) == N - 12 and np.isfinite(res.table["voltage_V"]).all()
    return Case(_log(tmp, cols=cols), status="accepted", code="nan_run",
                words=("voltage_V: 12 non-finite samples dropped (longest run 0.11 s)",),
                where={"column": "voltage_V", "line": 1202, "time_s": pytest.approx(12.0)}, check=check)


def nan_too_many(tmp, rng):
    cols = _with(rng, "current_A", range(10, 1900, 60), "inf")   # 32 isolated samples = 1.6 %
    return Case(_log(tmp, cols=cols), code="nan_excess", words=("current_A: 32 non-finite samples", "1.60 %", "1 %"),
                where={"column": "current_A"})


def nan_run_too_long(tmp, rng):
    cols = _with(rng, "voltage_V", range(1000, 1015), "")   # 15 samples (0.75 %) but 1.4 s at 10 Hz
    cols["time_s"] = np.arange(N) / 10.0
    return Case(_log(tmp, cols=cols), code="nan_excess", words=("voltage_V: 15 non-finite", "longest 1.4 s"),
                where={"column": "voltage_V", "line": 1002, "time_s": pytest.approx(100.0)})


def text_in_numeric_column(tmp, rng):
    cols = _with(rng, "current_A", [1233], "0.37A")
    return Case(_log(tmp, cols=cols), code="text_in_numeric", words=("log.csv line 1235", "current_A", "5 characters: letters, digits, symbols"),
                where={"line": 1235, "column": "current_A"})


def semicolon_undeclared(tmp, rng):
    return Case(_log(tmp, rng=rng, delimiter=";"), code="missing_column",
                words=("time_s, voltage_V, current_A", "found columns ['time_s;voltage_V;current_A']",
                       "delimiter: ';'"))


def semicolon_declared(tmp, rng):
    cols = discharge_columns(rng, N, RATE)
    meta = {**DISCHARGE_META, "csv": {"delimiter": ";", "decimal": ","}}

    def check(res):
        np.testing.assert_allclose(res.table["voltage_V"], cols["voltage_V"], rtol=1e-12)
    return Case(_log(tmp, meta=meta, cols=cols, delimiter=";", decimal=","), status="accepted", check=check)


def tab_headerless_with_names(tmp, rng):
    cols = discharge_columns(rng, N, RATE)
    meta = {**DISCHARGE_META, "csv": {"delimiter": "\t", "header": False, "names": ["t", "U", "I"]},
            "columns": {"time": {"name": "t"}, "voltage": {"name": "U"}, "current": {"name": "I", "unit": "mA"}}}
    raw = {"t": cols["time_s"], "U": cols["voltage_V"], "I": 1000 * cols["current_A"]}

    def check(res):
        np.testing.assert_allclose(res.table["current_A"], cols["current_A"], rtol=1e-12)
        assert len(res.table) == N
    return Case(_log(tmp, meta=meta, cols=raw, header=False, delimiter="\t"), status="accepted", check=check)


def headerless_without_names(tmp, rng):
    meta = {**DISCHARGE_META, "csv": {"delimiter": "\t", "header": False}}
    return Case(_log(tmp, meta=meta, rng=rng, header=False, delimiter="\t"), code="missing_field",
                words=("csv.names",))


def sidecar_missing_insufficient(tmp, rng):
    return Case(_log(tmp, meta=False, rng=rng), defaults={"battery": {"cells_series": 2}}, code="sidecar_missing",
                words=("no sidecar log.yaml", "battery.type", "battery.capacity_mAh"))


def sidecar_missing_defaults_suffice(tmp, rng):
    def check(res):
        assert len(res.table) == N
    return Case(_log(tmp, meta=False, rng=rng), defaults={"battery": dict(BATTERY)}, status="accepted",
                code="sidecar_missing", words=("all metadata taken from config defaults.discharge",), check=check)


def yaml_syntax_error(tmp, rng):
    log = _log(tmp, rng=rng)
    (tmp / "discharge" / "log.yaml").write_text("kind: discharge\nbattery:\n  type: [t\n  cells_series: 2\n")
    return Case(log, code="yaml_syntax", words=("log.yaml line", "YAML syntax error"))


def kind_not_matching_folder(tmp, rng):
    meta = {**DISCHARGE_META, "kind": "dynamometer"}
    return Case(_log(tmp, meta=meta, rng=rng), code="kind_mismatch", words=("log.yaml line 1", "'dynamometer'",
                                                                             "discharge/ folder"))


def unknown_nested_key(tmp, rng):
    meta = {"kind": "discharge", "battery": {"type": "t", "cells_series": 2, "capacity_mAh": 370, "capcity_mAh": 3}}
    return Case(_log(tmp, meta=meta, rng=rng), code="unknown_key",
                words=("battery.capcity_mAh", "did you mean capacity_mAh", "allowed keys under battery"),
                where={"key": "battery.capcity_mAh", "line": 6})


def required_field_missing(tmp, rng):
    meta = {"kind": "discharge", "battery": {"type": "t", "capacity_mAh": 370}}
    return Case(_log(tmp, meta=meta, rng=rng), code="missing_field", words=("battery.cells_series", "required"),
                where={"key": "battery.cells_series"})


def field_wrong_type(tmp, rng):
    log = _log(tmp, rng=rng)
    write_yaml(tmp / "discharge" / "log.yaml", 'kind: discharge\nbattery: {type: t, cells_series: 2, '
               'capacity_mAh: "450 mAh"}\n')
    return Case(log, code="wrong_type", words=("battery.capacity_mAh", "'450 mAh'", "bare number"),
                where={"key": "battery.capacity_mAh", "line": 2, "found": "str"})


def binary_garbage(tmp, rng):
    log = _log(tmp, rng=rng)
    log.write_bytes(rng.bytes(8192))
    return Case(log, code="binary_file", words=("log.csv", "binary data", "expected utf-8 text"))


def iso_timestamps(tmp, rng):
    cols = discharge_columns(rng, N, RATE)
    base = np.datetime64("2026-05-02T10:00:00.000")
    stamps = [f"{base + np.timedelta64(10 * k, 'ms')}+02:00" for k in range(N)]
    raw = {"timestamp": stamps, "voltage_V": cols["voltage_V"], "current_A": cols["current_A"]}

    def check(res):
        np.testing.assert_allclose(res.table["time_s"], cols["time_s"], atol=1e-9)
    return Case(_log(tmp, cols=raw), status="accepted", check=check)


def bad_iso_timestamp(tmp, rng):
    stamps = [f"2026-05-02T10:00:{k / 100:05.2f}Z" for k in range(N)]
    stamps[77] = "half past ten"
    cols = discharge_columns(rng, N, RATE)
    raw = {"timestamp": stamps, "voltage_V": cols["voltage_V"], "current_A": cols["current_A"]}
    return Case(_log(tmp, cols=raw), code="bad_timestamp", words=("line 79", "13 characters: letters", "ISO-8601"),
                where={"line": 79})


def ms_rpm_mNm_mapping(tmp, rng):
    n = 500
    raw = {"Time (ms)": np.arange(n) * 5.0, "V": np.full(n, 7.4), "I": np.full(n, 1.1),
           "Torque [mN*m]": np.linspace(0, 300, n), "Speed [rpm]": np.linspace(60, 0, n)}
    meta = {"kind": "dynamometer", "servo": {"model": "futaba-s9352hv"},
            "columns": {"time": {"name": "Time (ms)", "unit": "ms"}, "voltage": {"name": "V"},
                        "current": {"name": "I"}, "torque": {"name": "Torque [mN*m]", "unit": "mN*m"},
                        "speed": {"name": "Speed [rpm]", "unit": "rpm"}}}

    def check(res):
        assert res.table["time_s"].iloc[-1] == pytest.approx(2.495)
        assert res.table["torque_Nm"].iloc[-1] == pytest.approx(0.3)
        assert res.table["speed_rad_s"].iloc[0] == pytest.approx(2 * np.pi)
        assert res.info["sample_rate_Hz"]["torque_Nm"] == pytest.approx(200.0)
    return Case(_log(tmp, kind="dynamometer", meta=meta, cols=raw), kind="dynamometer", status="accepted",
                check=check)


def scale_minus_one(tmp, rng):
    cols = discharge_columns(rng, N, RATE)
    raw = {"time_s": cols["time_s"], "voltage_V": cols["voltage_V"], "Ibatt": -cols["current_A"]}
    meta = {**DISCHARGE_META, "columns": {"current": {"name": "Ibatt", "unit": "A", "scale": -1}}}

    def check(res):
        np.testing.assert_allclose(res.table["current_A"], cols["current_A"], rtol=1e-12)
        assert (res.table["current_A"] > 0).all()
    return Case(_log(tmp, meta=meta, cols=raw), status="accepted", check=check)


def encoder_wrap(tmp, rng):
    t = np.arange(N) / RATE
    counts = np.round(1500 * t)                      # 1.5 turns per second: wraps every 2.7 s
    raw = {"time_s": t, "voltage_V": np.full(N, 7.4), "current_A": np.full(N, 0.4), "Pos": np.mod(counts, 4096)}
    meta = {"kind": "geartrain_sweep", "servo": {"model": "s"}, "encoder": {"counts_per_rev": 4096},
            "columns": {"encoder_count": {"name": "Pos"}}}

    def check(res):
        np.testing.assert_array_equal(res.table["encoder_count"].to_numpy(), counts)
        np.testing.assert_allclose(res.table["angle_rad"].iloc[-1], counts[-1] * 2 * np.pi / 4096, rtol=1e-12)
    return Case(_log(tmp, kind="geartrain_sweep", meta=meta, cols=raw), kind="geartrain_sweep", status="accepted",
                check=check)


def bom_and_comments(tmp, rng):
    def check(res):
        assert list(res.table.columns) == ["time_s", "voltage_V", "current_A"] and len(res.table) == N
    return Case(_log(tmp, rng=rng, bom=True, comments=("cycler export 4.2", "channel 3")), status="accepted",
                check=check)


def malformed_row(tmp, rng):
    log = _log(tmp, rng=rng)
    lines = log.read_text().splitlines()
    lines[300] += ",7,8"
    log.write_text("\n".join(lines) + "\n")
    return Case(log, code="malformed_row", words=("line 301", "5 fields", "3 columns"), where={"line": 301})


def truncated_last_row(tmp, rng):
    log = _log(tmp, rng=rng)
    log.write_bytes(log.read_bytes() + b"20.0,8.1")            # cut off mid-write: no current, no newline

    def check(res):
        assert len(res.table) == N
    return Case(log, status="accepted", code="nan_run", words=("current_A: 1 non-finite samples dropped",),
                where={"line": N + 2, "column": "current_A"}, check=check)


def latin1_undeclared(tmp, rng):
    cols = discharge_columns(rng, N, RATE)
    raw = {"time_s": cols["time_s"], "voltage_V": cols["voltage_V"], "current_A": cols["current_A"],
           "Prüfer": ["Jörg"] * N}
    return Case(_log(tmp, cols=raw, encoding="latin-1"), code="encoding_error",
                words=("log.csv line 1", "not utf-8", "csv: {encoding: latin-1}"), where={"line": 1})


def unknown_encoding(tmp, rng):
    meta = {**DISCHARGE_META, "csv": {"encoding": "klingon-8"}}
    return Case(_log(tmp, meta=meta, rng=rng), code="unknown_dialect", words=("'klingon-8'",))


def mapped_column_absent(tmp, rng):
    meta = {**DISCHARGE_META, "columns": {"current": {"name": "Ibatt", "unit": "mA"}}}
    return Case(_log(tmp, meta=meta, rng=rng), code="missing_column",
                words=("columns.current names column 'Ibatt'", "found columns ['time_s', 'voltage_V', 'current_A']"))


CASES = {f.__name__: f for f in (
    empty_file, header_only, missing_required_column, unknown_unit, wrong_dimension, backwards_time,
    duplicates_below_1pct, duplicates_above_1pct, nan_run_below_threshold, nan_too_many, nan_run_too_long,
    text_in_numeric_column, semicolon_undeclared, semicolon_declared, tab_headerless_with_names,
    headerless_without_names, sidecar_missing_insufficient, sidecar_missing_defaults_suffice, yaml_syntax_error,
    kind_not_matching_folder, unknown_nested_key, required_field_missing, field_wrong_type, binary_garbage,
    iso_timestamps, bad_iso_timestamp, ms_rpm_mNm_mapping, scale_minus_one, encoder_wrap, bom_and_comments,
    malformed_row, truncated_last_row, latin1_undeclared, unknown_encoding, mapped_column_absent,
)}


def _assert_problem(problem: Problem, case: Case) -> None:
    for word in case.words:
        assert word in problem.message, (word, problem.message)
    for key, value in case.where.items():
        assert problem.where.get(key) == value, (key, problem.where)
    assert "\n" not in problem.message and "\t" not in problem.message
    assert problem.where.get("file", "").endswith((".csv", ".yaml"))


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input(tmp_path, rng, name):
    case = CASES[name](tmp_path, rng)
    if case.status == "rejected":
        with pytest.raises(LogRejected) as exc:
            ingest(case.log, case.kind, case.defaults)
        errors = [p for p in exc.value.problems if p.severity == "error"]
        assert errors, exc.value.problems
        assert errors[0].code == case.code, errors
        _assert_problem(errors[0], case)
        return
    _, _, problems, result = ingest(case.log, case.kind, case.defaults)
    assert all(p.severity != "error" for p in problems)
    if case.code is None:
        assert problems == []
    else:
        assert [p.code for p in problems] == [case.code]
        assert problems[0].severity == "warning"
        _assert_problem(problems[0], case)
    assert list(result.table.columns)[0] == "time_s"
    if case.check is not None:
        case.check(result)
