"""The ``wing_bench`` log kind end to end: sidecar, discovery, grouping, ingest, inventory."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from csvlog_helpers import write_csv, write_yaml
from fwav_ident.io.sidecar import load_sidecar
from fwav_ident.nomenclature import CANONICAL_UNITS, columns_for_kind, group_key_of
from fwav_ident.pipeline import ingest as ing
from fwav_ident.pipeline.discover import discover, groups
from wing_bench_helpers import META, wing_bench_columns

# The complete example of docs/data-contract.md section 6, verbatim.
CONTRACT_EXAMPLE = """\
kind: wing_bench
wing: {name: C}                         # a wing of config/vehicle.yaml
servo: {model: futaba-s9352hv}
stand: {airspeed_m_s: 5.0, mount_angle_rad: 0.35, load_cell: "ATI Nano17", tare: rests}
excitation: {dwell_s: 8}                # optional; dwells are found from the plunge signal
columns:
  lift: {name: "Fz", unit: N, scale: -1}
"""


def test_contract_example_validates(tmp_path):
    write_yaml(tmp_path / "x.yaml", CONTRACT_EXAMPLE)
    meta, used, problems = load_sidecar(tmp_path / "x.csv", "wing_bench", {})
    assert problems == [] and used == []
    assert meta["wing"]["name"] == "C" and meta["stand"]["tare"] == "rests"
    assert meta["columns"]["lift"] == {"name": "Fz", "unit": "N", "scale": -1}


def test_canonical_columns_of_the_kind():
    assert columns_for_kind("wing_bench") == [
        "time_s",
        "lift_N",
        "thrust_N",
        "angle_rad",
        "encoder_count",
        "voltage_V",
        "current_A",
        "airspeed_m_s",
        "drive_frequency_Hz",
    ]
    assert CANONICAL_UNITS["lift_N"] == CANONICAL_UNITS["thrust_N"] == "N"
    assert CANONICAL_UNITS["airspeed_m_s"] == "m/s"
    assert group_key_of("wing") == ("wing_bench", "wing.name")
    assert group_key_of("battery") == ("discharge", "battery.type")


def _lab(tmp_path, rng):
    raw = tmp_path / "raw_data" / "wing_bench"
    cols, _ = wing_bench_columns(rng)
    for name, wing in (("wingC_5ms", "C"), ("wingC_still", "C"), ("wing A tunnel", "A")):
        meta = {**META, "wing": {"name": wing}}
        write_yaml(raw / f"{name}.yaml", meta)
        write_csv(raw / f"{name}.csv", cols)
    (raw / "README.txt").write_text("bench notes")
    return raw


def test_discovery_and_grouping_by_wing_name(tmp_path, rng):
    _lab(tmp_path, rng)
    entries = discover(tmp_path / "raw_data", root=tmp_path)
    logs = {e.run_id: e for e in entries if e.is_log}
    assert set(logs) == {"wingC_5ms", "wingC_still", "wing_A_tunnel"}
    assert all(e.kind == "wing_bench" and e.sidecar for e in logs.values())
    ignored = [e for e in entries if e.status == "ignored"]
    assert [e.path for e in ignored] == ["raw_data/wing_bench/README.txt"]
    g = groups(entries, tmp_path, {})
    assert g["wing"] == {"A": ["wing_A_tunnel"], "C": ["wingC_5ms", "wingC_still"]}
    assert {"servo", "geartrain", "battery", "driveline"} <= set(g)


def test_ingest_writes_table_record_and_inventory_row(tmp_path, rng):
    _lab(tmp_path, rng)
    entries = discover(tmp_path / "raw_data", root=tmp_path)
    qcs = []
    for e in entries:
        if e.is_log:
            qc = tmp_path / "results" / "qc" / e.kind / f"{e.run_id}.json"
            table = tmp_path / "results" / "ingest" / e.kind / f"{e.run_id}.parquet"
            rec = ing.ingest_log(str(tmp_path / e.path), e.kind, e.run_id, {}, str(table), str(qc))
            assert rec["status"] == "accepted", rec["problems"]
            qcs.append(str(qc))
    rec = json.loads((tmp_path / "results/qc/wing_bench/wingC_5ms.json").read_text())
    assert rec["kind"] == "wing_bench" and [round(d["frequency_Hz"]) for d in rec["dwells"]] == [
        4,
        3,
    ]
    assert rec["metadata"]["stand"]["mount_angle_rad"] == 0.35
    table = pd.read_parquet(tmp_path / "results/ingest/wing_bench/wingC_5ms.parquet")
    assert list(table.columns) == ["time_s", "lift_N", "thrust_N", "angle_rad"]
    inv = ing.write_inventory(entries, qcs, tmp_path, str(tmp_path / "inventory.tsv"))
    rows = inv.set_index("run_id")
    assert (
        rows.loc["wingC_5ms", "kind"] == "wing_bench"
        and rows.loc["wingC_5ms", "status"] == "accepted"
    )
    assert rows.loc["wingC_5ms", "reason"] == ""
    assert rows.loc["README.txt", "status"] == "ignored"


def test_a_rejected_wing_bench_log_keeps_its_columns_and_says_why_in_the_inventory(tmp_path, rng):
    raw = tmp_path / "raw_data" / "wing_bench"
    cols, _ = wing_bench_columns(rng)
    cols["angle_rad"] = cols["angle_rad"] * 0.0  # the wing never moved
    write_yaml(raw / "stuck.yaml", META)
    write_csv(raw / "stuck.csv", cols)
    entries = discover(tmp_path / "raw_data", root=tmp_path)
    qc = tmp_path / "qc.json"
    rec = ing.ingest_log(
        str(raw / "stuck.csv"), "wing_bench", "stuck", {}, str(tmp_path / "t.parquet"), str(qc)
    )
    assert rec["status"] == "rejected" and rec["dwells"] == []
    assert list(pd.read_parquet(tmp_path / "t.parquet").columns) == columns_for_kind("wing_bench")
    inv = ing.write_inventory(entries, [str(qc)], tmp_path, str(tmp_path / "inventory.tsv"))
    reason = inv.set_index("run_id").loc["stuck", "reason"]
    assert "no dwell found in angle_rad" in reason and "never flaps" in reason


@pytest.mark.parametrize("kind", ["dynamometer", "discharge"])
def test_other_kinds_do_not_accept_wing_columns(tmp_path, kind):
    write_yaml(
        tmp_path / "x.yaml",
        {
            "kind": kind,
            "servo": {"model": "s"},
            "battery": {"type": "t", "cells_series": 2, "capacity_mAh": 1},
            "columns": {"lift": {"name": "Fz"}},
        },
    )
    from fwav_ident.exceptions import LogRejected

    with pytest.raises(LogRejected) as exc:
        load_sidecar(tmp_path / "x.csv", kind, {})
    assert any(
        p.code == "unknown_key" and p.where["key"] == "columns.lift" for p in exc.value.problems
    )


@pytest.mark.parametrize(
    ("unit", "factor"),
    [("mN", 1e-3), ("gf", 9.80665e-3), ("lbf", 4.4482216152605), ("kgf", 9.80665)],
)
def test_force_units_convert_to_newton(tmp_path, rng, unit, factor):
    from fwav_ident.io.csvlog import read_csv_log

    cols, _ = wing_bench_columns(rng)
    raw = {
        **cols,
        "Fz": cols["lift_N"] / factor,
        "Fx": cols["thrust_N"] / factor,
        "U": cols["time_s"] * 0 + 18.0,
    }
    del raw["lift_N"], raw["thrust_N"]
    meta = {
        **META,
        "columns": {
            "lift": {"name": "Fz", "unit": unit},
            "thrust": {"name": "Fx", "unit": unit},
            "airspeed": {"name": "U", "unit": "km/h"},
        },
    }
    write_yaml(tmp_path / "x.yaml", meta)
    write_csv(tmp_path / "x.csv", raw)
    meta, _, _ = load_sidecar(tmp_path / "x.csv", "wing_bench", {})
    table = read_csv_log(tmp_path / "x.csv", "wing_bench", meta).table
    np.testing.assert_allclose(table["lift_N"], cols["lift_N"], rtol=1e-9)
    np.testing.assert_allclose(table["thrust_N"], cols["thrust_N"], rtol=1e-9)
    np.testing.assert_allclose(table["airspeed_m_s"], 5.0, rtol=1e-12)
