"""io.csvlog: dialects, column mapping, units, time axes and encoder unwrapping on good logs."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from csvlog_helpers import DISCHARGE_META, discharge_columns, write_csv
from fwav_ident.exceptions import LogRejected
from fwav_ident.io.csvlog import empty_table, read_csv_log
from fwav_ident.nomenclature import columns_for_kind

SERVO = {"kind": "dynamometer", "servo": {"model": "futaba-s9352hv"}}


def test_canonical_discharge_log_is_read_as_is(tmp_path, rng):
    cols = discharge_columns(rng, n=500, rate_hz=20.0)
    cols["temperature_C"] = np.full(500, 24.5)
    cols["Comment"] = ["ok"] * 500  # a vendor column that is not canonical is left out
    log = write_csv(tmp_path / "a.csv", cols)
    res = read_csv_log(log, "discharge", DISCHARGE_META)
    assert list(res.table.columns) == ["time_s", "voltage_V", "current_A", "temperature_C"]
    assert all(res.table[c].dtype == np.float64 for c in res.table.columns)
    np.testing.assert_allclose(res.table["voltage_V"], cols["voltage_V"], rtol=1e-12)
    assert res.problems == []
    assert res.info["n_samples"] == 500
    assert res.info["duration_s"] == pytest.approx(499 / 20.0)
    assert res.info["sample_rate_Hz"] == {"voltage_V": pytest.approx(20.0), "current_A": pytest.approx(20.0),
                                          "temperature_C": pytest.approx(20.0)}
    assert res.info["bad_packets"] == 0


def test_ms_time_rpm_and_mNm_mapping(tmp_path, rng):
    n = 300
    t_ms = np.arange(n) * 2.0
    rpm = rng.uniform(0, 60, n)
    mnm = rng.uniform(0, 500, n)
    log = write_csv(tmp_path / "dyn.csv", {"Time (ms)": t_ms, "Torque [mN*m]": mnm, "Speed [rpm]": rpm,
                                           "voltage_V": np.full(n, 7.4), "current_A": np.full(n, 1.2)})
    meta = {**SERVO, "columns": {"time": {"name": "Time (ms)", "unit": "ms"},
                                 "torque": {"name": "Torque [mN*m]", "unit": "mN*m"},
                                 "speed": {"name": "Speed [rpm]", "unit": "rpm"}}}
    tab = read_csv_log(log, "dynamometer", meta).table
    assert list(tab.columns) == ["time_s", "voltage_V", "current_A", "torque_Nm", "speed_rad_s"]
    np.testing.assert_allclose(tab["time_s"], t_ms / 1000.0, rtol=1e-12)
    np.testing.assert_allclose(tab["torque_Nm"], mnm / 1000.0, rtol=1e-12)
    np.testing.assert_allclose(tab["speed_rad_s"], rpm * 2 * np.pi / 60.0, rtol=1e-12)


def test_scale_and_offset_calibration_after_unit_conversion(tmp_path, rng):
    cols = discharge_columns(rng, n=200)
    log = write_csv(tmp_path / "c.csv", {"time_s": cols["time_s"], "voltage_V": cols["voltage_V"],
                                         "Ibatt": -1000.0 * cols["current_A"], "T": np.full(200, 298.15)})
    meta = {**DISCHARGE_META, "columns": {"current": {"name": "Ibatt", "unit": "mA", "scale": -1},
                                          "temperature": {"name": "T", "unit": "K", "offset": 0.5}}}
    tab = read_csv_log(log, "discharge", meta).table
    np.testing.assert_allclose(tab["current_A"], cols["current_A"], rtol=1e-12)
    np.testing.assert_allclose(tab["temperature_C"], 25.5, atol=1e-9)


def test_iso_timestamps_become_seconds_from_first_sample(tmp_path, rng):
    n = 100
    start = pd.Timestamp("2026-03-14T10:22:00Z")
    stamps = [(start + pd.Timedelta(milliseconds=250 * k)).isoformat().replace("+00:00", "Z") for k in range(n)]
    cols = discharge_columns(rng, n=n)
    log = write_csv(tmp_path / "iso.csv", {"timestamp": stamps, "voltage_V": cols["voltage_V"],
                                           "current_A": cols["current_A"]})
    tab = read_csv_log(log, "discharge", DISCHARGE_META).table
    np.testing.assert_allclose(tab["time_s"], 0.25 * np.arange(n), atol=1e-9)
    # the same through an explicit mapping with unit iso8601
    log2 = write_csv(tmp_path / "iso2.csv", {"When": stamps, "voltage_V": cols["voltage_V"],
                                             "current_A": cols["current_A"]})
    meta = {**DISCHARGE_META, "columns": {"time": {"name": "When", "unit": "iso8601"}}}
    np.testing.assert_allclose(read_csv_log(log2, "discharge", meta).table["time_s"], 0.25 * np.arange(n), atol=1e-9)


def test_encoder_counts_unwrapped_and_angle_derived(tmp_path):
    n = 4000
    t = np.arange(n) / 1000.0
    true_counts = np.round(3000 * np.sin(2 * np.pi * 1.5 * t) + 5000)   # +-0.73 turn around 1.2 turns
    wrapped = np.mod(true_counts, 4096)
    assert (np.abs(np.diff(wrapped)) > 2048).any()  # the raw log does wrap
    log = write_csv(tmp_path / "g.csv", {"time_s": t, "voltage_V": np.full(n, 7.4), "current_A": np.full(n, 0.3),
                                         "encoder_count": wrapped})
    meta = {"kind": "geartrain_sweep", "servo": {"model": "s"}, "encoder": {"counts_per_rev": 4096}}
    tab = read_csv_log(log, "geartrain_sweep", meta).table
    assert list(tab.columns) == ["time_s", "voltage_V", "current_A", "angle_rad", "encoder_count"]
    expected = true_counts - true_counts[0] + wrapped[0]
    np.testing.assert_array_equal(tab["encoder_count"].to_numpy(), expected)
    np.testing.assert_allclose(tab["angle_rad"], expected * 2 * np.pi / 4096, rtol=1e-12)


def test_encoder_without_counts_per_rev_is_rejected(tmp_path):
    log = write_csv(tmp_path / "g.csv", {"time_s": [0.0, 0.1, 0.2], "voltage_V": [7.0] * 3, "current_A": [0.2] * 3,
                                         "encoder_count": [1, 2, 3]})
    with pytest.raises(LogRejected) as exc:
        read_csv_log(log, "geartrain_sweep", {"kind": "geartrain_sweep", "servo": {"model": "s"}})
    assert [p.code for p in exc.value.problems] == ["missing_field"]
    assert "encoder.counts_per_rev" in str(exc.value)


def test_bom_comments_and_blank_line_keep_line_numbers(tmp_path, rng):
    cols = discharge_columns(rng, n=50)
    cols["voltage_V"] = cols["voltage_V"].astype(object)
    cols["voltage_V"][40] = "n/a?"
    log = write_csv(tmp_path / "b.csv", cols, bom=True, comments=("exported by cycler", "operator: jk"),
                    blank_after=(10,))
    with pytest.raises(LogRejected) as exc:
        read_csv_log(log, "discharge", DISCHARGE_META)
    # lines: 2 comments, header on line 3, row 0 on line 4, a blank line after row 10 -> row 40 on line 45
    assert exc.value.problems[0].where["line"] == 45
    assert "line 45" in exc.value.problems[0].message


def test_bom_and_comment_lines_are_accepted(tmp_path, rng):
    cols = discharge_columns(rng, n=50)
    log = write_csv(tmp_path / "b.csv", cols, bom=True, comments=("exported by cycler",))
    tab = read_csv_log(log, "discharge", DISCHARGE_META).table
    assert list(tab.columns) == ["time_s", "voltage_V", "current_A"]
    assert len(tab) == 50


def test_declared_dialect_semicolon_decimal_comma_latin1_skip_rows(tmp_path, rng):
    cols = discharge_columns(rng, n=120)
    log = tmp_path / "eu.csv"
    write_csv(log, {"Zeit": cols["time_s"], "Spannung °V": cols["voltage_V"], "Strom": cols["current_A"]},
              delimiter=";", decimal=",", encoding="latin-1")
    log.write_bytes("Prüfstand 3\nexport v2\n".encode("latin-1") + log.read_bytes())
    meta = {**DISCHARGE_META, "csv": {"delimiter": ";", "decimal": ",", "encoding": "latin-1", "skip_rows": 2},
            "columns": {"time": {"name": "Zeit"}, "voltage": {"name": "Spannung °V"}, "current": {"name": "Strom"}}}
    tab = read_csv_log(log, "discharge", meta).table
    np.testing.assert_allclose(tab["voltage_V"], cols["voltage_V"], rtol=1e-12)
    np.testing.assert_allclose(tab["time_s"], cols["time_s"], rtol=1e-12)


def test_tab_separated_headerless_with_names(tmp_path, rng):
    cols = discharge_columns(rng, n=80)
    log = write_csv(tmp_path / "t.csv", {"t": cols["time_s"], "u": 1000 * cols["voltage_V"],
                                         "i": cols["current_A"]}, header=False, delimiter="\t")
    meta = {**DISCHARGE_META, "csv": {"delimiter": "\t", "header": False, "names": ["t", "u", "i"]},
            "columns": {"time": {"name": "t"}, "voltage": {"name": "u", "unit": "mV"}, "current": {"name": "i"}}}
    res = read_csv_log(log, "discharge", meta)
    assert len(res.table) == 80
    np.testing.assert_allclose(res.table["voltage_V"], cols["voltage_V"], rtol=1e-12)
    assert res.info["columns"] == {"time_s": "t", "voltage_V": "u", "current_A": "i"}


def test_saturated_flag_and_optional_columns(tmp_path, rng):
    n = 200
    sat = (rng.uniform(size=n) > 0.8).astype(int)
    log = write_csv(tmp_path / "d.csv", {"time_s": np.arange(n) * 0.01, "voltage_V": np.full(n, 7.4),
                                         "current_A": np.full(n, 1.0), "torque_Nm": np.full(n, 0.1),
                                         "speed_rad_s": np.full(n, 2.0), "saturated": sat})
    tab = read_csv_log(log, "dynamometer", SERVO).table
    np.testing.assert_array_equal(tab["saturated"].to_numpy(), sat.astype(float))
    assert set(tab.columns) <= set(columns_for_kind("dynamometer"))
    sat_bad = sat.copy()
    sat_bad[17] = 2
    log2 = write_csv(tmp_path / "e.csv", {"time_s": np.arange(n) * 0.01, "voltage_V": np.full(n, 7.4),
                                          "current_A": np.full(n, 1.0), "torque_Nm": np.full(n, 0.1),
                                          "speed_rad_s": np.full(n, 2.0), "saturated": sat_bad})
    with pytest.raises(LogRejected) as exc:
        read_csv_log(log2, "dynamometer", SERVO)
    assert exc.value.problems[-1].code == "bad_flag"
    assert exc.value.problems[-1].where["line"] == 19


def test_optional_column_full_of_nan_is_left_out_with_warning(tmp_path, rng):
    cols = discharge_columns(rng, n=300)
    cols["temperature_C"] = np.full(300, np.nan)
    res = read_csv_log(write_csv(tmp_path / "x.csv", cols), "discharge", DISCHARGE_META)
    assert "temperature_C" not in res.table.columns
    assert [p.code for p in res.problems] == ["optional_column_dropped"]
    assert len(res.table) == 300


def test_empty_table_and_non_csv_kind(tmp_path):
    tab = empty_table("geartrain_sweep")
    assert list(tab.columns) == columns_for_kind("geartrain_sweep") and len(tab) == 0
    assert all(tab[c].dtype == np.float64 for c in tab.columns)
    with pytest.raises(ValueError, match="not a CSV kind"):
        read_csv_log(tmp_path / "x.tlog", "flight", {})


def test_declared_utf16_is_text_not_binary(tmp_path, rng):
    cols = discharge_columns(rng, n=60)
    log = write_csv(tmp_path / "w.csv", cols, encoding="utf-16")
    tab = read_csv_log(log, "discharge", {**DISCHARGE_META, "csv": {"encoding": "utf-16"}}).table
    np.testing.assert_allclose(tab["current_A"], cols["current_A"], rtol=1e-12)
    with pytest.raises(LogRejected) as exc:
        read_csv_log(log, "discharge", DISCHARGE_META)   # undeclared: NUL bytes
    assert exc.value.problems[0].code == "binary_file"
