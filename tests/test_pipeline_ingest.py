"""The ingest stage function and the inventory (failure policy, exclude, use window)."""

from __future__ import annotations

import json

import jsonschema
import pandas as pd
import pytest

from fwav_ident.exceptions import ConfigError
from fwav_ident.pipeline import ingest as ing
from fwav_ident.pipeline.config import coerce_flags, load_schema, validate_config
from fwav_ident.pipeline.discover import discover
from fwav_ident.pipeline.fit import fit_group

SIDECAR = "kind: discharge\nbattery: {type: p, cells_series: 2, capacity_mAh: 370}\n"


def _log(folder, name, rows=50, sidecar=SIDECAR, extra=""):
    folder.mkdir(parents=True, exist_ok=True)
    lines = ["time_s,voltage_V,current_A"] + [f"{i * 0.5},{8.2 - 0.001 * i},1.5" for i in range(rows)]
    (folder / f"{name}.csv").write_text("\n".join(lines) + "\n")
    (folder / f"{name}.yaml").write_text(sidecar + extra)
    return folder / f"{name}.csv"


def _ingest(tmp_path, log, run_id):
    qc = tmp_path / "results" / "qc" / f"{run_id}.json"
    table = tmp_path / "results" / "ingest" / f"{run_id}.parquet"
    rec = ing.ingest_log(str(log), "discharge", run_id, {}, str(table), str(qc))
    assert json.loads(qc.read_text())["status"] == rec["status"]
    return rec, pd.read_parquet(table)


def test_accepted_log_gets_its_table_and_record(tmp_path):
    rec, table = _ingest(tmp_path, _log(tmp_path / "raw", "a"), "a")
    assert rec["status"] == "accepted" and rec["problems"] == []
    assert rec["n_samples"] == len(table) == 50
    assert rec["duration_s"] == pytest.approx(24.5)
    assert rec["sample_rate_Hz"]["voltage_V"] == pytest.approx(2.0)
    assert rec["metadata"]["battery"]["capacity_mAh"] == 370
    assert list(table.columns[:3]) == ["time_s", "voltage_V", "current_A"]


def test_use_window_and_exclude(tmp_path):
    rec, table = _ingest(tmp_path, _log(tmp_path / "raw", "w", extra="use: {start_s: 5, end_s: 10}\n"), "w")
    assert rec["status"] == "accepted"
    assert table["time_s"].min() >= 5 and table["time_s"].max() <= 10 and len(table) == 11
    rec, table = _ingest(tmp_path, _log(tmp_path / "raw", "x", extra="exclude: {reason: cell swollen}\n"), "x")
    assert rec["status"] == "excluded" and len(table) == 0
    assert "cell swollen" in ing.reason_of(rec)


def test_an_empty_use_window_rejects_with_the_span_named(tmp_path):
    rec, table = _ingest(tmp_path, _log(tmp_path / "raw", "e", extra="use: {start_s: 100, end_s: 200}\n"), "e")
    assert rec["status"] == "rejected" and len(table) == 0
    assert any(p["code"] == "empty_use_window" and "0.000..24.500" in p["message"] for p in rec["problems"])


def test_a_reader_crash_is_a_rejection_not_a_failed_job(tmp_path, monkeypatch):
    def boom(*_a, **_k):
        raise ZeroDivisionError("synthetic defect")

    monkeypatch.setattr(ing, "read_log", boom)
    rec, table = _ingest(tmp_path, _log(tmp_path / "raw", "c"), "c")
    assert rec["status"] == "rejected"
    assert rec["problems"][0]["code"] == "reader_crash" and "ZeroDivisionError" in rec["problems"][0]["message"]
    assert list(table.columns) == ["time_s", "voltage_V", "current_A", "temperature_C"]


def test_inventory_lists_logs_and_other_files_without_tabs(tmp_path):
    raw = tmp_path / "raw_data" / "discharge"
    _log(raw, "good")
    (raw / "bad.csv").write_text("time_s,voltage_V,current_A\n0,8,1\n1,x\ty,1\n")
    (raw / "bad.yaml").write_text(SIDECAR)
    (raw / "NOTES.txt").write_text("hello")
    entries = discover(tmp_path / "raw_data", root=tmp_path)
    qcs = []
    for e in entries:
        if e.is_log:
            qc = tmp_path / "qc" / f"{e.run_id}.json"
            ing.ingest_log(str(tmp_path / e.path), e.kind, e.run_id, {}, str(tmp_path / f"{e.run_id}.parquet"), str(qc))
            qcs.append(str(qc))
    inv = ing.write_inventory(entries, qcs, tmp_path, str(tmp_path / "inventory.tsv"))
    back = pd.read_csv(tmp_path / "inventory.tsv", sep="\t", dtype=str, keep_default_na=False)
    assert back.shape == inv.shape == (3, 6)
    status = dict(zip(back["run_id"], back["status"], strict=True))
    assert status == {"bad": "rejected", "good": "accepted", "NOTES.txt": "ignored"}
    assert back.loc[back["run_id"] == "good", "reason"].item() == ""
    assert all(len(line.split("\t")) == 6 for line in (tmp_path / "inventory.tsv").read_text().splitlines())
    assert ing.rejection_summary(tmp_path / "inventory.tsv")[:2] == (1, 2)


def test_a_group_without_accepted_logs_writes_a_failed_file_that_validates(tmp_path):
    log = tmp_path / "raw" / "r.csv"
    log.parent.mkdir()
    log.write_text("")
    (tmp_path / "raw" / "r.yaml").write_text(SIDECAR)
    qc, table = tmp_path / "r.json", tmp_path / "r.parquet"
    ing.ingest_log(str(log), "discharge", "r", {}, str(table), str(qc))
    out = fit_group("battery", "p", [str(qc)], [str(table)], {"fit": {}}, str(tmp_path / "p.json"))
    d = json.loads((tmp_path / "p.json").read_text())
    jsonschema.validate(d, load_schema("paramfile.json"))
    assert d["statistics"]["success"] is False and d["flags"][0]["code"] == "no_data"
    assert "r rejected" in d["statistics"]["message"]
    assert set(d["parameters"]) >= {"K1", "K2", "tau_b", "r0"}
    assert out["rate-kernel"]["group"] == "p"


def test_config_validation_names_every_bad_key():
    with pytest.raises(ConfigError) as err:
        validate_config({"models": {"servo": "x", "batery": "y"}, "defaults": {}, "fit": {}, "strictt": True})
    assert "batery" in str(err.value) and "strictt" in str(err.value)


def test_a_configuration_that_passed_is_not_validated_again_and_a_bad_one_always_is(
        tmp_path, monkeypatch):
    import fwav_ident.pipeline.config as cfgmod

    cache = tmp_path / ".snakemake" / "valid.txt"
    good = {"models": {}, "defaults": {}, "fit": {}}
    cfgmod.validate_config_cached(good, cache)
    assert cache.read_text().strip() == cfgmod._config_key(good)
    calls = []
    real = cfgmod.validate_config
    monkeypatch.setattr(cfgmod, "validate_config", lambda c, **kw: (calls.append(c), real(c, **kw)))
    cfgmod.validate_config_cached(dict(good), cache)
    assert calls == []                                  # the same configuration: skipped
    bad = {**good, "strictt": True}
    for _ in range(2):                                  # a failing one is never recorded
        with pytest.raises(ConfigError, match="strictt"):
            cfgmod.validate_config_cached(bad, cache)
    assert len(calls) == 2 and cache.read_text().strip() == cfgmod._config_key(good)
    cfgmod.validate_config_cached({**good, "strict": True}, cache)   # another valid one: checked
    assert len(calls) == 3
    assert cfgmod._config_key({"x": {1, 2}}) is None    # not JSON: validated every time


def test_command_line_flags_become_booleans_and_nonsense_is_still_rejected():
    cfg = {"models": {}, "defaults": {}, "fit": {}, "strict": "true", "allow_failed_fits": "No"}
    coerce_flags(cfg)
    assert cfg["strict"] is True and cfg["allow_failed_fits"] is False
    validate_config(cfg)
    cfg["strict"] = "maybe"
    coerce_flags(cfg)
    with pytest.raises(ConfigError, match="strict"):
        validate_config(cfg)
