"""Hostile inputs: no file under raw_data/ may stop discovery or ingest of the others.

Each case is generated in ``tmp_path`` and asserts what the pipeline does with it: the run id a
name gets, the inventory row of an entry that is not a regular file, the QC code that rejects a
log (docs/qc-codes.md), and that no reason quotes file content or lets a control character through.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import REPO
from csvlog_helpers import DISCHARGE_META, discharge_columns, ingest, write_csv, write_yaml
from fwav_ident.exceptions import LogRejected, printable
from fwav_ident.io.sidecar import MAX_SIDECAR_BYTES, MAX_YAML_DEPTH, MAX_YAML_NODES, load_sidecar
from fwav_ident.pipeline import ingest as ing
from fwav_ident.pipeline.discover import discover, groups, read_group, sanitize_id
from fwav_ident.pipeline.qc import check_limits
from fwav_ident.signal.segments import SteadyBands, find_steady_segments, moving_mean

WILDCARD = re.compile(r"^[A-Za-z0-9._-]+$")
SIDE = "kind: discharge\nbattery: {type: t, cells_series: 2, capacity_mAh: 370}\n"


def _qc_config() -> dict:
    return yaml.safe_load((REPO / "config" / "config.yaml").read_text())["qc"]


def _discharge(folder: Path, name: str = "log", rng=None, sidecar: str | None = SIDE) -> Path:
    rng = rng or np.random.default_rng(1)
    log = write_csv(folder / f"{name}.csv", discharge_columns(rng, 2000, 100.0))
    if sidecar is not None:
        (folder / f"{name}.yaml").write_text(sidecar)
    return log


def _ingest(tmp_path: Path, log: Path, kind: str = "discharge", limits=None) -> dict:
    out = tmp_path / "out"
    return ing.ingest_log(
        str(log), kind, "x", {}, str(out / "t.parquet"), str(out / "q.json"), limits=limits
    )


def _codes(record: dict) -> list[str]:
    return [p["code"] for p in record["problems"] if p["severity"] == "error"]


# ------------------------------------------------------------------------------------- run ids
@pytest.mark.parametrize(
    "name",
    [
        "电池放电试验数据二〇二六年十二月十七日第一回目.csv",  # sanitises to 24 underscores
        "a" * 240 + ".csv",  # one repeated letter
        "x" * 120 + "y.csv",  # too long
        "fz_wildcard_{run_id}.csv",  # braces
        "-leading dash.csv",
        'it\'s "quoted".csv',
        "tab\there.csv",
        "new\nline.csv",
        "rtl\u202eexe.csv",
        "ab.csv",
    ],
)
def test_every_name_gets_a_safe_unique_run_id(tmp_path, name):
    raw = tmp_path / "raw_data"
    folder = raw / "discharge"
    folder.mkdir(parents=True)
    (folder / name).write_text("time_s,voltage_V,current_A\n0,8,1\n1,8,1\n")
    (entry,) = discover(raw)
    assert entry.status == "log" and WILDCARD.match(entry.run_id), entry
    assert len(entry.run_id) <= 80 and "{" not in entry.run_id
    assert not re.search(r"(.)\1{19,}$", entry.run_id)  # never a periodic suffix (Snakemake)
    assert entry.path == f"raw_data/discharge/{name}"


def test_run_id_rule_of_the_contract():
    assert sanitize_id("pack a (4 Hz)") == "pack_a__4_Hz_"  # unchanged when readable
    long = sanitize_id("电" * 24, "电" * 24 + ".csv")
    assert long.startswith("_" * 24 + "_") and re.fullmatch(r"_{25}[0-9a-f]{8}", long)
    assert sanitize_id("a" * 240) == "a" * 40 + "_" + sanitize_id("a" * 240)[-8:]
    assert sanitize_id("ab") != sanitize_id("ab_")  # the hash of the full name
    assert sanitize_id("x" * 81).startswith("x" * 40 + "_") and len(sanitize_id("x" * 81)) == 49


# --------------------------------------------------------------------------- sidecars at parse time
def _bad_sidecars() -> dict[str, str]:
    laughs = "a0: &a0 [lol, lol, lol, lol, lol, lol, lol, lol, lol]\n"
    for k in range(1, 10):
        laughs += f"a{k}: &a{k} [" + ", ".join([f"*a{k - 1}"] * 9) + "]\n"
    return {
        "deep_list": "kind: discharge\nnotes: " + "[" * 20000 + "]" * 20000 + "\n",
        "deep_map": "kind: discharge\nnotes: " + "{a: " * 5000 + "1" + "}" * 5000 + "\n",
        "billion_laughs": "kind: discharge\n" + laughs,
        "recursive_alias": "kind: discharge\nnotes: &x {a: *x}\n",
        "huge_notes": 'kind: discharge\nnotes: "' + "x" * (20 << 20) + '"\n',
        "python_tag": "kind: !!python/object/apply:os.system [echo hi]\n",
        "not_utf8": "kind: discharge\nnotes: caf\xe9\n",
    }


@pytest.mark.parametrize("case", list(_bad_sidecars()))
def test_discovery_survives_any_sidecar_and_ingest_rejects_it(tmp_path, case):
    raw = tmp_path / "raw_data"
    folder = raw / "discharge"
    folder.mkdir(parents=True)
    log = _discharge(folder, "hostile", sidecar=None)
    text = _bad_sidecars()[case]
    (folder / "hostile.yaml").write_bytes(text.encode("latin-1" if case == "not_utf8" else "utf-8"))
    _discharge(folder, "good")
    entries = discover(raw)
    g = groups(entries, tmp_path, {"discharge": {"battery": {"type": "lab"}}})
    assert g["battery"]["t"] == ["good"]
    hostile = next(e for e in entries if e.run_id == "hostile")
    assert read_group(hostile, tmp_path, None, "battery.type") is None
    with pytest.raises(LogRejected) as exc:
        load_sidecar(log, "discharge", {})
    code = exc.value.problems[0].code
    expected = {
        "deep_list": "yaml_too_deep",
        "deep_map": "yaml_too_deep",
        "billion_laughs": "yaml_alias_limit",
        "recursive_alias": "yaml_alias_limit",
        "huge_notes": "sidecar_too_large",
        "python_tag": "yaml_syntax",
        "not_utf8": "sidecar_unreadable",
    }[case]
    assert code == expected, exc.value.problems
    message = exc.value.problems[0].message
    limit = {
        "yaml_too_deep": str(MAX_YAML_DEPTH),
        "yaml_alias_limit": str(MAX_YAML_NODES),
        "sidecar_too_large": str(MAX_SIDECAR_BYTES // 1024),
    }.get(code)
    if limit:
        assert limit in message and "limit" in message
    assert "lol" not in message and "xxxx" not in message


# ------------------------------------------------------------------------- CSV severities
def _csv_case(tmp_path, body: str, meta: dict | None = None) -> Path:
    folder = tmp_path / "discharge"
    log = folder / "log.csv"
    folder.mkdir(parents=True, exist_ok=True)
    log.write_text(body)
    write_yaml(folder / "log.yaml", meta or DISCHARGE_META)
    return log


def _rows(n=300, bad: dict[int, str] | None = None, extra: str = "") -> str:
    lines = ["time_s,voltage_V,current_A" + extra]
    for k in range(n):
        lines.append((bad or {}).get(k, f"{k * 0.1:.1f},8.0,0.5"))
    return "\n".join(lines) + "\n"


@pytest.mark.parametrize(
    "token,ok",
    [
        ("nan", True),
        ("NaN", True),
        ("inf", True),
        ("-inf", True),
        ("", True),
        ("n/a", False),
        ("NA", False),
        ("-", False),
        ("ERR", False),
        ("null", False),
        ("#N/A", False),
    ],
)
def test_only_the_contract_tokens_are_non_finite(tmp_path, token, ok):
    log = _csv_case(tmp_path, _rows(bad={100: f"10.0,{token},0.5"}))
    if ok:
        *_, problems, result = ingest(log, "discharge")
        assert [p.code for p in problems] == ["nan_run"] and len(result.table) == 299
        return
    with pytest.raises(LogRejected) as exc:
        ingest(log, "discharge")
    p = exc.value.problems[-1]
    assert (
        p.code == "text_in_numeric" and p.where["line"] == 102 and p.where["column"] == "voltage_V"
    )
    assert "line 102" in p.message and "voltage_V" in p.message
    if token:
        assert repr(token) not in p.message  # the cell is described, not quoted


@pytest.mark.parametrize(
    "header", ["time_s,voltage_V,voltage_V,current_A", "time_s,voltage_V,current_A,x,x"]
)
def test_duplicated_column_header_is_rejected(tmp_path, header):
    n = header.count(",") + 1
    body = header + "\n" + "\n".join(",".join(["1"] * n) for _ in range(50)) + "\n"
    with pytest.raises(LogRejected) as exc:
        ingest(_csv_case(tmp_path, body), "discharge")
    p = exc.value.problems[-1]
    assert p.code == "duplicate_column" and p.where["line"] == 1
    assert "'voltage_V'" in p.message or "'x'" in p.message


@pytest.mark.parametrize("row,fields", [("10.0,8.0", 2), ("10.0,8.0,0.5,9", 4)])
def test_ragged_rows_of_either_kind_are_rejected(tmp_path, row, fields):
    with pytest.raises(LogRejected) as exc:
        ingest(_csv_case(tmp_path, _rows(bad={100: row})), "discharge")
    p = exc.value.problems[-1]
    assert p.code == "malformed_row" and p.where["line"] == 102
    assert f"{fields} fields where the file has 3 columns" in p.message


def test_a_short_last_row_without_newline_is_a_cut_off_file(tmp_path):
    log = _csv_case(tmp_path, _rows() + "30.0,8.0")
    *_, problems, result = ingest(log, "discharge")
    assert [p.code for p in problems] == ["nan_run"] and len(result.table) == 300


def test_a_30_MB_single_line_is_line_too_long(tmp_path):
    log = _csv_case(tmp_path, "")
    with open(log, "w") as fh:
        fh.write("time_s," + "9" * (30 << 20))
    with pytest.raises(LogRejected) as exc:
        ingest(log, "discharge")
    assert (
        exc.value.problems[-1].code == "line_too_long" and exc.value.problems[-1].where["line"] == 1
    )


def test_a_long_line_after_the_header_is_line_too_long(tmp_path):
    log = _csv_case(tmp_path, _rows(bad={200: "1," + "8" * 200_000 + ",1"}))
    with pytest.raises(LogRejected) as exc:
        ingest(log, "discharge")
    p = exc.value.problems[-1]
    assert p.code == "line_too_long" and p.where["line"] == 202


@pytest.mark.parametrize("encoding", ["rot13", "base64", "zlib", "hex"])
def test_a_codec_that_is_not_a_text_encoding_is_unknown_dialect(tmp_path, encoding):
    log = _csv_case(tmp_path, _rows(), {**DISCHARGE_META, "csv": {"encoding": encoding}})
    with pytest.raises(LogRejected) as exc:
        ingest(log, "discharge")
    assert exc.value.problems[-1].code == "unknown_dialect"
    assert repr(encoding) in exc.value.problems[-1].message


@pytest.mark.parametrize("value", ["1.0e+308", "2.0", "1e3", "100"])
def test_integers_must_be_integers(tmp_path, value):
    meta = f"kind: discharge\nbattery: {{type: t, cells_series: {value}, capacity_mAh: 370}}\n"
    log = _csv_case(tmp_path, _rows())
    (tmp_path / "discharge" / "log.yaml").write_text(meta)
    with pytest.raises(LogRejected) as exc:
        load_sidecar(log, "discharge", {})
    codes = {p.code for p in exc.value.problems if p.where.get("key") == "battery.cells_series"}
    assert ("bad_value" if value == "100" else "wrong_type") in codes, exc.value.problems


def _ingest_discharge(tmp_path, cols, name="log"):
    """Ingest a discharge log of ``cols`` with the shipped sidecar and the configured ranges."""
    log = write_csv(tmp_path / "raw_data" / "discharge" / f"{name}.csv", cols)
    write_yaml(log.with_suffix(".yaml"), DISCHARGE_META)
    return _ingest(tmp_path, log, limits=_qc_config())


def _implausible_voltage(rec):
    """The rejection's implausible-voltage problem (the only code of the record)."""
    assert rec["status"] == "rejected" and _codes(rec) == ["implausible_value"]
    p = rec["problems"][-1]
    assert p["where"]["column"] == "voltage_V"
    assert "qc.plausible.discharge.voltage_V" in p["message"]
    return p


def test_non_physical_magnitudes_are_rejected_by_the_configured_ranges(tmp_path, rng):
    cols = discharge_columns(rng, 2000, 100.0)
    cols["voltage_V"][::50] = 1e308  # 2 % of the column
    p = _implausible_voltage(_ingest_discharge(tmp_path, cols))
    assert "40 of 2000" in p["message"]


def test_a_negative_pack_voltage_rejects_a_discharge_log_but_not_a_bench_log(tmp_path, rng):
    """Discharge has its own voltage range [0, 60] V (a pack is never negative while discharged);
    the bench kinds keep the bipolar [-60, 60] V of the drive-line rig."""
    ranges = _qc_config()["plausible"]
    assert ranges["discharge"]["voltage_V"] == [0, 60]
    assert ranges["driveline_sweep"]["voltage_V"] == [-60, 60]
    cols = discharge_columns(rng, 2000, 100.0)
    cols["voltage_V"] = -cols["voltage_V"]  # swapped leads: negative throughout
    p = _implausible_voltage(_ingest_discharge(tmp_path, cols))
    assert "2000 of 2000" in p["message"] and "[0, 60]" in p["message"]
    cols["voltage_V"] = -cols["voltage_V"]
    assert _ingest_discharge(tmp_path, cols, "good")["status"] == "accepted"


def test_every_canonical_column_of_every_kind_has_a_plausible_range():
    from fwav_ident.nomenclature import FLIGHT_SIGNALS, columns_for_kind

    ranges = _qc_config()["plausible"]
    for kind in ("dynamometer", "geartrain_sweep", "driveline_sweep", "discharge"):
        assert set(columns_for_kind(kind)) <= set(ranges[kind]), kind
    assert {"time_s", *FLIGHT_SIGNALS} <= set(ranges["flight"])
    for kind, cols in ranges.items():
        assert all(lo < hi for lo, hi in cols.values()), kind


def test_a_log_too_short_for_its_kind_is_rejected_at_ingest(tmp_path):
    folder = tmp_path / "raw_data" / "discharge"
    folder.mkdir(parents=True)
    log = folder / "short.csv"
    log.write_text("time_s,voltage_V,current_A\n" + "".join(f"{k},8.0,0.5\n" for k in range(5)))
    (folder / "short.yaml").write_text(SIDE)
    rec = _ingest(tmp_path, log, limits=_qc_config())
    assert _codes(rec) == ["too_short"]
    assert (
        "5 samples" in rec["problems"][-1]["message"]
        and "4 s of data" in rec["problems"][-1]["message"]
    )


def test_a_one_sample_flight_table_is_too_short():
    table = pd.DataFrame({"time_s": [1.0], "signal": ["voltage_V"], "value": [7.4]})
    problems = check_limits(table, "flight", "raw_data/flight/stub.tlog", _qc_config())
    assert [p.code for p in problems] == ["too_short"]


def test_reader_time_budget(tmp_path, monkeypatch):
    import time

    folder = tmp_path / "raw_data" / "discharge"
    folder.mkdir(parents=True)
    log = _discharge(folder)

    def slow(*args, **kwargs):
        time.sleep(5)

    monkeypatch.setattr(ing, "read_log", slow)
    rec = _ingest(tmp_path, log, limits={"read_budget_s": 0.2})
    assert _codes(rec) == ["read_timeout"] and "0.2 s" in rec["problems"][-1]["message"]


# ---------------------------------------------------------------- symlinks and non-regular entries
def test_links_out_of_raw_data_are_rejected_without_reading(tmp_path):
    raw = tmp_path / "raw_data"
    folder = raw / "discharge"
    folder.mkdir(parents=True)
    secret = tmp_path / "secret.txt"
    secret.write_text("password=hunter2\n")
    outside_csv = _discharge(tmp_path / "elsewhere", "ok")
    (folder / "linked.csv").symlink_to(outside_csv)
    (folder / "linked.yaml").symlink_to(outside_csv.with_suffix(".yaml"))
    (folder / "system.csv").symlink_to(secret)
    _discharge(folder, "side_secret", sidecar=None)
    (folder / "side_secret.yaml").symlink_to(secret)
    _discharge(folder, "inside")
    (folder / "inside_link.csv").symlink_to(folder / "inside.csv")
    (folder / "inside_link.yaml").symlink_to(folder / "inside.yaml")
    entries = {e.run_id: e for e in discover(raw)}
    for rid in ("linked", "system"):
        assert entries[rid].status == "rejected" and "outside raw_data/" in entries[rid].reason
    assert (
        entries["side_secret"].status == "rejected" and "sidecar" in entries["side_secret"].reason
    )
    assert entries["inside_link"].status == "log" and entries["inside"].status == "log"
    inv = tmp_path / "inventory.tsv"
    ing.write_inventory(entries.values(), [], tmp_path, str(inv))
    text = inv.read_text()
    assert "hunter2" not in text and "password" not in text
    rows = {r["run_id"]: r for r in ing.read_inventory(inv)}
    assert rows["system"]["sha256"] == "" and rows["linked"]["sha256"] == ""
    # ingest refuses a link out of raw_data/ on its own, too
    rec = _ingest(tmp_path, folder / "side_secret.csv")
    assert _codes(rec) == ["outside_raw_data"] and "hunter2" not in json.dumps(rec)


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_every_entry_of_a_kind_folder_gets_an_inventory_row(tmp_path):
    raw = tmp_path / "raw_data"
    folder = raw / "discharge"
    folder.mkdir(parents=True)
    _discharge(folder, "good")
    os.mkfifo(folder / "pipe.csv")
    (folder / "x.csv").mkdir()
    (folder / "dangling.csv").symlink_to(folder / "nowhere.csv")
    (folder / "loop1.csv").symlink_to(folder / "loop2.csv")
    (folder / "loop2.csv").symlink_to(folder / "loop1.csv")
    (folder / "null.csv").symlink_to("/dev/null")
    (folder / ".hidden.csv").write_text("skipped silently")
    entries = {e.path.rsplit("/", 1)[-1]: e for e in discover(raw)}
    assert set(entries) == {
        "good.csv",
        "pipe.csv",
        "x.csv",
        "dangling.csv",
        "loop1.csv",
        "loop2.csv",
        "null.csv",
    }
    assert entries["good.csv"].status == "log"
    assert "FIFO" in entries["pipe.csv"].reason and entries["pipe.csv"].status == "ignored"
    assert "folder" in entries["x.csv"].reason and entries["x.csv"].status == "ignored"
    assert "dangling" in entries["dangling.csv"].reason
    assert "loop" in entries["loop1.csv"].reason and "loop" in entries["loop2.csv"].reason
    assert entries["null.csv"].status == "rejected"  # /dev/null is outside raw_data/
    inv = tmp_path / "inventory.tsv"
    ing.write_inventory(entries.values(), [], tmp_path, str(inv))  # must not open the FIFO
    assert len(ing.read_inventory(inv)) == 7


def test_a_character_device_inside_raw_data_is_ignored(tmp_path):
    raw = tmp_path / "raw_data"
    folder = raw / "discharge"
    folder.mkdir(parents=True)
    try:
        os.mknod(folder / "tty.csv", 0o600 | __import__("stat").S_IFCHR, os.makedev(1, 3))
    except (PermissionError, OSError):
        pytest.skip("cannot create a device node here")
    (entry,) = discover(raw)
    assert entry.status == "ignored" and "character device" in entry.reason and not entry.regular


# ----------------------------------------------------------------------------- the inventory
def test_inventory_is_a_true_tsv_and_names_are_shown_escaped(tmp_path):
    raw = tmp_path / "raw_data"
    folder = raw / "discharge"
    folder.mkdir(parents=True)
    names = ['say "hi"', "tab\there", "new\nline", "back\\slash", "rtl\u202eexe"]
    for name in names:
        (folder / f"{name}.txt").write_text("not a log")
    entries = discover(raw)
    inv = tmp_path / "inventory.tsv"
    ing.write_inventory(entries, [], tmp_path, str(inv))
    lines = inv.read_text().split("\n")
    assert lines[-1] == "" and all(line.count("\t") == 5 for line in lines[:-1])
    assert '"' not in lines[0] and all(not line.startswith('"') for line in lines)
    rows = ing.read_inventory(inv)
    # the inventory keeps the exact path (a machine reads it); the report shows it escaped
    from fwav_ident.report.context import load_inventory

    shown = load_inventory(inv)["rows"]
    assert "raw_data/discharge/rtl\\u202eexe.txt" in {r["path"] for r in shown}
    assert not any("\u202e" in v or "\t" in v for r in shown for v in r.values())
    assert sorted(r["path"] for r in rows) == sorted(f"raw_data/discharge/{n}.txt" for n in names)
    assert ing.unescape_tsv(ing.escape_tsv("a\tb\nc\\d\re")) == "a\tb\nc\\d\re"


def test_reasons_name_the_file_as_typed_escaped(tmp_path):
    raw = tmp_path / "raw_data"
    folder = raw / "discharge"
    folder.mkdir(parents=True)
    log = folder / "rtl\u202evsc.csv"
    log.write_text("time_s,voltage_V,current_A\n0,oops,1\n1,8,1\n")
    (folder / "rtl\u202evsc.yaml").write_text(SIDE)
    rec = _ingest(tmp_path, log)
    message = rec["problems"][-1]["message"]
    assert "\u202e" not in message and "rtl\\u202evsc.csv" in message
    assert printable("a\tb\n\u2066") == "a\\tb\\n\\u2066"


# ------------------------------------------------------------------- short flight signals
def test_moving_mean_keeps_the_length_of_a_signal_shorter_than_its_window():
    y = np.array([1.0, 2.0, 3.0, 4.0])
    out = moving_mean(y, 20)
    assert out.shape == y.shape and np.all(np.isnan(out))  # the window never holds half its span
    np.testing.assert_allclose(moving_mean(np.arange(50.0), 5)[2:-2], np.arange(2.0, 48.0))


def test_steady_segments_of_a_0_14_s_stub_do_not_crash():
    t = np.arange(0.0, 0.14, 0.02)
    rows = [(ti, s, 0.0) for ti in t for s in ("roll_rad", "pitch_rad", "heading_rad", "climb_m_s")]
    table = pd.DataFrame(rows, columns=["time_s", "signal", "value"])
    search = find_steady_segments(table, SteadyBands())
    assert search.segments == [] and search.checked == ["roll", "pitch", "heading_rate", "climb"]


# ------------------------------------------------------------- downstream failures are confined
def test_a_failing_flight_analysis_writes_a_failed_result_that_the_report_lists(
    tmp_path, monkeypatch
):
    from fwav_ident.pipeline import flight as fl
    from fwav_ident.report.context import downstream_failures

    table = pd.DataFrame({"time_s": np.arange(0.0, 10.0, 0.1), "signal": "voltage_V", "value": 7.4})
    table.to_parquet(tmp_path / "t.parquet")
    (tmp_path / "q.json").write_text(
        json.dumps(
            {
                "run_id": "f1_tlog",
                "status": "accepted",
                "metadata": {"vehicle": {"wing": "C", "mass_kg": 0.4}},
            }
        )
    )

    def broken(*args, **kwargs):
        raise ValueError("operands could not be broadcast together with shapes (4,) (20,) (4,)")

    monkeypatch.setattr(fl, "analyse_flight", broken)
    out = tmp_path / "flight.json"
    res = fl.analyse_flight_log(tmp_path / "t.parquet", tmp_path / "q.json", {}, out)
    assert res["segments"] == [] and res["failed"]["stage"] == "flight_analyse"
    assert "ValueError" in res["failed"]["reason"]
    val = fl.validate_flight_log(out, None, None, {}, tmp_path / "val.json")
    assert val["status"] == "skipped" and "flight analysis failed" in val["reason"]
    fl.flight_figures(out, tmp_path / "val.json", tmp_path / "a.png", tmp_path / "b.png")
    assert (tmp_path / "a.png").stat().st_size > 0 and (tmp_path / "b.png").stat().st_size > 0
    listed = downstream_failures([out, tmp_path / "val.json"], [])
    assert [(r["run_id"], r["stage"]) for r in listed] == [("f1_tlog", "flight_analyse")]


def test_a_crashing_fit_writes_a_failed_parameter_file_that_the_report_lists(tmp_path, monkeypatch):
    from fwav_ident.pipeline import fit as fit_mod
    from fwav_ident.report.context import downstream_failures

    folder = tmp_path / "raw_data" / "discharge"
    folder.mkdir(parents=True)
    log = _discharge(folder)
    rec = ing.ingest_log(
        str(log), "discharge", "log", {}, str(tmp_path / "t.parquet"), str(tmp_path / "q.json")
    )
    assert rec["status"] == "accepted"

    def broken(runs, options):
        raise ZeroDivisionError("float division by zero")

    monkeypatch.setattr(fit_mod, "fitter", lambda model: broken)
    out = tmp_path / "runs" / "log.json"
    d = fit_mod.fit_run(
        "battery", str(tmp_path / "q.json"), str(tmp_path / "t.parquet"), {"fit": {}}, str(out)
    )
    assert d["statistics"]["success"] is False and d["flags"][0]["code"] == "stage_failed"
    listed = downstream_failures([], [out])
    assert (
        listed
        and listed[0]["stage"] == "fit battery"
        and "ZeroDivisionError" in listed[0]["reason"]
    )


@pytest.mark.slow
def test_every_shipped_log_passes_the_configured_limits(tmp_path):
    """The plausible ranges and minimum sizes reject no log of the shipped lab."""
    cfg = yaml.safe_load((REPO / "config" / "config.yaml").read_text())
    entries = [e for e in discover(REPO / "raw_data", root=REPO) if e.is_log]
    assert len(entries) >= 20
    for e in entries:
        rec = ing.ingest_log(
            str(REPO / e.path),
            e.kind,
            e.run_id,
            (cfg["defaults"] or {}).get(e.kind),
            str(tmp_path / f"{e.run_id}.parquet"),
            str(tmp_path / f"{e.run_id}.json"),
            limits=cfg["qc"],
        )
        assert rec["status"] == "accepted", (e.path, rec["problems"])


def test_a_file_name_that_is_not_utf8_is_rejected_and_shown_escaped(tmp_path):
    folder = tmp_path / "raw_data" / "discharge"
    folder.mkdir(parents=True)
    with open(os.fsencode(folder) + b"/bad\xffname.csv", "w") as fh:
        fh.write("time_s,voltage_V,current_A\n0,8,1\n")
    _discharge(folder, "good")
    entries = {e.run_id: e for e in discover(tmp_path / "raw_data")}
    bad = next(e for e in entries.values() if e.run_id != "good")
    assert (
        bad.status == "rejected"
        and "not UTF-8" in bad.reason
        and bad.path.endswith("bad\\xffname.csv")
    )
    inv = tmp_path / "inventory.tsv"
    ing.write_inventory(entries.values(), [], tmp_path, str(inv))
    assert len(ing.read_inventory(inv)) == 2
