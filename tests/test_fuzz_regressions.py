"""Minimal inputs that broke, or were wrongly accepted by, a reader: one regression test each.

Found by the hostile-lab corpus (tests/malformed_corpus.py), the property tests and the fuzz targets
(tests/fuzz/). Reader-level cases call the reader the ingest job calls; the limits that live at
ingest (plausible ranges, minimum samples and duration: config ``qc``, docs/qc-codes.md "Limits")
are checked through :func:`fwav_ident.pipeline.ingest.ingest_log` with the shipped config.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fuzz_harness import DISCHARGE_SIDECAR, _write, check, ingest, prepare_environment

prepare_environment()


def _csv_rows(n: int = 300, dt: float = 0.5) -> list[str]:
    return [f"{dt * k!r},{8.2 - 0.002 * k!r},0.37" for k in range(n)]


def _read(tmp_path: Path, csv_text: str | bytes, sidecar: str = DISCHARGE_SIDECAR):
    from fwav_ident.io.csvlog import read_csv_log
    from fwav_ident.io.sidecar import load_sidecar

    data = csv_text.encode() if isinstance(csv_text, str) else csv_text
    log = _write(tmp_path, "discharge", "r.csv", data, sidecar)
    meta, _, problems = load_sidecar(log, "discharge", {})
    res = read_csv_log(log, "discharge", meta)
    return [*problems, *res.problems], res


# ---------------------------------------------------------------------------------- sidecar
def test_a_sidecar_nested_20000_lists_deep_is_rejected_not_a_recursion_error(tmp_path):
    text = DISCHARGE_SIDECAR + "notes: " + "[" * 20000 + "]" * 20000 + "\n"
    assert check("sidecar", bytes([3]) + text.encode(), tmp_path, budget_s=15) == "rejected"


def test_a_sidecar_nested_5000_mappings_deep_is_rejected_not_a_recursion_error(tmp_path):
    text = DISCHARGE_SIDECAR + "notes: " + "{a: " * 5000 + "1" + "}" * 5000 + "\n"
    assert check("sidecar", bytes([3]) + text.encode(), tmp_path, budget_s=15) == "rejected"


def test_moderate_sidecar_nesting_is_read_or_rejected_within_the_contract(tmp_path):
    text = DISCHARGE_SIDECAR + "notes: " + "[" * 60 + "]" * 60 + "\n"
    assert check("sidecar", bytes([3]) + text.encode(), tmp_path) in ("accepted", "rejected")


@pytest.mark.slow
def test_a_billion_laughs_sidecar_is_rejected_within_the_budget(tmp_path):
    lines = ['a0: &a0 "lol"']
    for k in range(1, 10):
        refs = ", ".join([f"*a{k - 1}"] * 9)
        lines.append(f"a{k}: &a{k} [{refs}]")
    text = DISCHARGE_SIDECAR + "notes:\n" + "\n".join("  " + s for s in lines) + "\n"
    assert check("sidecar", bytes([3]) + text.encode(), tmp_path, budget_s=10) == "rejected"


@pytest.mark.slow
def test_a_20_mb_notes_string_is_rejected_by_the_size_limit_within_the_budget(tmp_path):
    text = DISCHARGE_SIDECAR + "notes: " + "x" * 20_000_000 + "\n"
    assert check("sidecar", bytes([3]) + text.encode(), tmp_path, budget_s=10) == "rejected"


def test_cells_series_1e308_is_rejected(tmp_path):
    side = "kind: discharge\nbattery: {type: fz, cells_series: 1.0e+308, capacity_mAh: 370}\n"
    assert check("sidecar", bytes([3]) + side.encode(), tmp_path) == "rejected"


# --------------------------------------------------------------------------------------- CSV
def test_a_non_text_encoding_is_a_rejection_not_a_crash(tmp_path):
    side = DISCHARGE_SIDECAR + "csv: {encoding: rot13}\n"
    data = ("time_s,voltage_V,current_A\n" + "\n".join(_csv_rows()) + "\n").encode()
    assert check("csv_sidecar", side.encode() + b"\n%%LOG%%\n" + data, tmp_path) == "rejected"


@pytest.mark.slow
def test_a_30_mb_single_line_is_rejected_by_the_line_length_limit(tmp_path):
    data = b"time_s,voltage_V,current_A," + b"x" * 30_000_000  # one line, no newline
    assert check("csv", data, tmp_path, budget_s=60) == "rejected"


def test_a_30_mb_numeric_field_or_open_quote_is_a_plain_rejection(tmp_path):
    rows = b"\n".join(b"%d,8.0,0.37" % k for k in range(300))
    digits = b"time_s,voltage_V,current_A\n0.0," + b"9" * 3_000_000 + b",0.37\n"
    quote = b"time_s,voltage_V,current_A\n" + rows + b'\n1,"8.0,0.37\n' + b"x" * 3_000_000 + b"\n"
    assert check("csv", digits, tmp_path / "d") == "rejected"
    assert check("csv", quote, tmp_path / "q") == "rejected"


def test_n_a_in_a_numeric_column_rejects_naming_line_and_column(tmp_path):
    from fwav_ident.exceptions import LogRejected

    rows = _csv_rows()
    rows[10] = "5.0,n/a,0.37"
    with pytest.raises(LogRejected, match=r"line 12.*voltage_V"):
        _read(tmp_path, "time_s,voltage_V,current_A\n" + "\n".join(rows) + "\n")


def test_0x1a_in_a_numeric_column_rejects_naming_line_and_column(tmp_path):
    from fwav_ident.exceptions import LogRejected

    rows = _csv_rows()
    rows[10] = "5.0,0x1A,0.37"
    with pytest.raises(LogRejected, match=r"line 12.*voltage_V"):
        _read(tmp_path, "time_s,voltage_V,current_A\n" + "\n".join(rows) + "\n")


def test_a_duplicated_column_header_is_not_accepted_silently(tmp_path):
    from fwav_ident.exceptions import LogRejected

    rows = [r + ",8.0" for r in _csv_rows()]
    with pytest.raises(LogRejected, match="voltage_V"):
        _read(tmp_path, "time_s,voltage_V,current_A,voltage_V\n" + "\n".join(rows) + "\n")


def test_ragged_rows_of_either_kind_get_the_same_status(tmp_path):
    outcomes = []
    for k, bad in enumerate(("5.0,8.1", "5.0,8.1,0.37,1")):
        rows = _csv_rows()
        rows[10] = bad
        data = ("time_s,voltage_V,current_A\n" + "\n".join(rows) + "\n").encode()
        outcomes.append(check("csv", data, tmp_path / str(k)))
    assert outcomes[0] == outcomes[1], outcomes


def test_non_physical_voltages_are_rejected_at_ingest_naming_the_column(tmp_path):
    """1e308 V in 2 % of a voltage column: outside the shipped plausible range
    (implausible_value)."""
    rng = np.random.default_rng(20261217)
    rows = _csv_rows()
    picked = sorted(int(r) for r in rng.choice(len(rows), size=6, replace=False))
    for r in picked:
        rows[r] = f"{0.5 * r!r},1e308,0.37"
    data = ("time_s,voltage_V,current_A\n" + "\n".join(rows) + "\n").encode()
    record = ingest(tmp_path, "discharge", "r.csv", data, DISCHARGE_SIDECAR)
    assert record["status"] == "rejected"
    bad = [p for p in record["problems"] if p["code"] == "implausible_value"]
    assert len(bad) == 1 and bad[0]["severity"] == "error"
    assert "voltage_V" in bad[0]["message"] and f"t = {0.5 * picked[0]:g} s" in bad[0]["message"]
    assert "6 of 300 samples" in bad[0]["message"]


# ------------------------------------------------------------------------------------ flight
@pytest.mark.parametrize("size", [2, 3000])
def test_a_stub_tlog_is_rejected_at_ingest(tmp_path, size):
    """``size`` < 100: that many packets; else that many bytes, cut at a packet boundary."""
    import malformed_corpus as mc

    data = mc._tlog_head((mc.SHIPPED / "flight" / "rr2_example_f1.tlog").read_bytes(), size)
    assert check("tlog", data, tmp_path / "reader") in (
        "accepted",
        "rejected",
    )  # the reader's contract
    side = (mc.SHIPPED / "flight" / "rr2_example_f1.yaml").read_text(encoding="utf-8")
    record = ingest(tmp_path / "ingest", "flight", "stub.tlog", data, side)
    assert record["status"] == "rejected"
    assert "too_short" in {p["code"] for p in record["problems"]}, record["problems"]


@pytest.mark.parametrize("cut", [0, 1, 7, 8, 9, 20, 63, 100, 1000, 3000])
def test_a_tlog_truncated_anywhere_stays_within_the_contract(tmp_path, cut, realdata):
    data = (realdata / "flight" / "ardusub-small.tlog").read_bytes()[: cut + 8]
    assert check("tlog", data, tmp_path) in ("accepted", "rejected")


@pytest.mark.parametrize("tail", [b"\xfe", b"\xfd", b"\xfd\x10"])
def test_a_tlog_ending_on_a_packet_marker_is_truncated_not_an_index_error(tmp_path, tail):
    """Found by the tlog fuzz target (an IndexError in ``scan_framing``): the file ends on a
    MAVLink 1 marker (0xFE) right after a timestamp, before the payload-length byte. The framing
    scan must report the tail as truncated, as it does for a MAVLink 2 marker."""
    import malformed_corpus as mc
    from fwav_ident.io.mavlink import scan_framing

    head = mc._tlog_head((mc.SHIPPED / "flight" / "rr2_example_f1.tlog").read_bytes(), 3000)
    data = head + bytes(8) + tail
    framing = scan_framing(data)
    assert framing["truncated"] and framing["end"] == len(head)
    assert check("tlog", data, tmp_path) in ("accepted", "rejected")


@pytest.mark.parametrize("cut", [0, 1, 4, 89, 90, 200, 4000])
def test_a_dataflash_log_truncated_anywhere_stays_within_the_contract(tmp_path, cut, realdata):
    data = (realdata / "flight" / "pymavlink-test.BIN").read_bytes()[:cut]
    assert check("bin", data, tmp_path) in ("accepted", "rejected")


@pytest.mark.parametrize("cut", [0, 8, 30, 200, 800, 1500])
def test_an_mcap_truncated_anywhere_stays_within_the_contract(tmp_path, cut, realdata):
    data = (realdata / "mcap" / "rosbag2-test_bag_for_seek_0.mcap").read_bytes()[:cut]
    assert check("mcap", data, tmp_path) in ("accepted", "rejected")


def test_a_tlog_that_trips_the_indexer_leaves_no_file_open(tmp_path, realdata):
    """Found by the mutated-tlog property test (a ResourceWarning of an unclosed tlog): pymavlink's
    mmap reader opens the file, then its indexer raises on a corrupt packet; the reader falls
    back to the sequential reader and must close the half-built one itself."""
    from pymavlink import mavutil

    from fwav_ident.io import mavlink

    log = tmp_path / "x.tlog"
    log.write_bytes((realdata / "flight" / "pymavlink-battery_status.tlog").read_bytes())
    opened = []

    class Tripping(mavutil.mavmmaplog):
        def init_arrays(self, progress_callback=None):
            opened.append(self.f)
            raise AttributeError("'NoneType' object has no attribute '_instance_field'")

    class Fake:
        mavmmaplog = Tripping
        mavlogfile = mavutil.mavlogfile

    reader, kind = mavlink._open(Fake, log)
    reader.close()
    assert kind == "mavlogfile" and opened and opened[0].closed
