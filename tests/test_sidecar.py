"""io.sidecar: the contract's example sidecars, defaults merging and strict schema errors."""

from __future__ import annotations

import json
from importlib import resources

import pytest

from csvlog_helpers import write_yaml
from fwav_ident.exceptions import LogRejected
from fwav_ident.io.sidecar import load_sidecar, schema_for, sidecar_path, validator_for
from fwav_ident.nomenclature import FLIGHT_SIGNAL_KEYS, KINDS

# The complete examples of docs/data-contract.md section 3, verbatim.
EXAMPLES = {
    "dynamometer": """\
kind: dynamometer
recorded: 2026-03-14T10:22:00Z
rig: ARL-style dynamometer, bench 3
servo: {model: futaba-s9352hv, serial: "A1234"}
columns:
  time: {name: "Time (ms)", unit: ms}
  torque: {name: "Torque [mN*m]", unit: "mN*m"}
  speed: {name: "Speed [rpm]", unit: rpm}
""",
    "geartrain_sweep": """\
kind: geartrain_sweep
servo: {model: futaba-s9352hv}
encoder: {counts_per_rev: 4096}
command: {amplitude_rad: 0.6}          # optional
idle_power_W: 0.9                      # optional; otherwise the first stationary second of the log
""",
    "driveline_sweep": """\
kind: driveline_sweep
load: {type: wing_1dof, name: wing4, inertia_kg_m2: 3.64e-7, length_m: 0.0633, mean_chord_m: 0.020, r3_hat: 0.57, n_wings: 2}
drive: {gear_ratio: 13, spring_Nm_per_rad: 9.815e-3, motor_resistance_ohm: 1.4, torque_constant_Nm_per_A: 8.1e-4}
excitation: {current_amplitude_A: 0.16, dwell_s: 5}     # optional
air: {density_kg_m3: 1.225}                             # optional
""",
    "discharge": """\
kind: discharge
battery: {type: turnigy-2s-370, cells_series: 2, capacity_mAh: 370, mass_g: 24, serial: "P07", initial_soc: 1.0, cutoff_V_per_cell: 3.0}
""",
    "flight": """\
kind: flight
vehicle: {mass_kg: 0.375, wing: C, battery_capacity_mAh: 850}
command: {flap_frequency_Hz: 4.0}
signals:
  airspeed: {source: "VFR_HUD.groundspeed"}
  current: {source: "BAT.Curr", instance: 0, scale: -1}
  plunge_left: {topic: "/wing", field: "l", unit: deg}
""",
}
EXT = {"flight": ".tlog"}


def _problems(log, kind, defaults=None):
    with pytest.raises(LogRejected) as exc:
        load_sidecar(log, kind, defaults or {})
    return exc.value.problems


@pytest.mark.parametrize("kind", sorted(EXAMPLES))
def test_contract_examples_validate(tmp_path, kind):
    write_yaml(tmp_path / "x.yaml", EXAMPLES[kind])
    meta, used, problems = load_sidecar(tmp_path / f"x{EXT.get(kind, '.csv')}", kind, {})
    assert meta["kind"] == kind
    assert problems == []
    json.dumps(meta)  # JSON-compatible for the QC record


def test_examples_values_and_timestamp_normalised(tmp_path):
    write_yaml(tmp_path / "x.yaml", EXAMPLES["dynamometer"])
    meta, _, _ = load_sidecar(tmp_path / "x.csv", "dynamometer", {})
    assert meta["recorded"] == "2026-03-14T10:22:00Z"
    assert meta["servo"] == {"model": "futaba-s9352hv", "serial": "A1234"}
    write_yaml(tmp_path / "y.yaml", EXAMPLES["driveline_sweep"])
    meta, _, _ = load_sidecar(tmp_path / "y.csv", "driveline_sweep", {})
    assert meta["load"]["inertia_kg_m2"] == pytest.approx(3.64e-7)
    assert meta["drive"]["spring_Nm_per_rad"] == pytest.approx(9.815e-3)


def test_yaml12_floats_without_dot_are_numbers(tmp_path):
    write_yaml(tmp_path / "x.yaml", "kind: discharge\nbattery: {type: t, cells_series: 2, capacity_mAh: 1e3}\n")
    meta, _, _ = load_sidecar(tmp_path / "x.csv", "discharge", {})
    assert meta["battery"]["capacity_mAh"] == pytest.approx(1000.0)


def test_recorded_quoted_or_not(tmp_path):
    write_yaml(tmp_path / "a.yaml", 'kind: discharge\nrecorded: "2026-03-14T10:22:00+01:00"\n'
               "battery: {type: t, cells_series: 2, capacity_mAh: 300}\n")
    assert load_sidecar(tmp_path / "a.csv", "discharge", {})[0]["recorded"] == "2026-03-14T10:22:00+01:00"
    write_yaml(tmp_path / "b.yaml", "kind: discharge\nrecorded: last tuesday\n"
               "battery: {type: t, cells_series: 2, capacity_mAh: 300}\n")
    (p,) = _problems(tmp_path / "b.csv", "discharge")
    assert (p.code, p.where["key"], p.where["line"]) == ("wrong_type", "recorded", 2)


def test_defaults_merged_under_sidecar_and_listed(tmp_path):
    write_yaml(tmp_path / "x.yaml", "kind: discharge\nbattery: {type: t, cells_series: 2, capacity_mAh: 300, "
               "cutoff_V_per_cell: 3.3}\n")
    defaults = {"battery": {"cutoff_V_per_cell": 3.1, "mass_g": 24}, "rig": "cycler 2"}
    meta, used, _ = load_sidecar(tmp_path / "x.csv", "discharge", defaults)
    assert meta["battery"]["cutoff_V_per_cell"] == 3.3          # the sidecar wins
    assert meta["battery"]["mass_g"] == 24 and meta["rig"] == "cycler 2"
    assert meta["battery"]["initial_soc"] == 1.0                # the contract's default
    assert sorted(used) == ["battery.initial_soc", "battery.mass_g", "rig"]
    assert defaults == {"battery": {"cutoff_V_per_cell": 3.1, "mass_g": 24}, "rig": "cycler 2"}  # not mutated


def test_contract_cutoff_default_when_config_silent(tmp_path):
    write_yaml(tmp_path / "x.yaml", "kind: discharge\nbattery: {type: t, cells_series: 2, capacity_mAh: 300}\n")
    meta, used, _ = load_sidecar(tmp_path / "x.csv", "discharge", {})
    assert meta["battery"]["cutoff_V_per_cell"] == 3.0
    assert "battery.cutoff_V_per_cell" in used


def test_flight_logs_share_one_sidecar(tmp_path):
    write_yaml(tmp_path / "f3.yaml", EXAMPLES["flight"])
    assert sidecar_path(tmp_path / "f3.tlog") == sidecar_path(tmp_path / "f3.bin") == tmp_path / "f3.yaml"
    assert sidecar_path(tmp_path / "2023-04-18 11-03-34.BIN").name == "2023-04-18 11-03-34.yaml"
    for ext in (".tlog", ".bin", ".mcap"):
        assert load_sidecar(tmp_path / f"f3{ext}", "flight", {})[0]["signals"]["current"]["scale"] == -1


def test_all_schema_errors_collected_each_with_line(tmp_path):
    write_yaml(tmp_path / "x.yaml", """\
kind: discharge
battery:
  type: t
  cells_series: two
  capcity_mAh: 370
colour: red
""")
    problems = _problems(tmp_path / "x.csv", "discharge")
    got = {(p.code, p.where["key"]) for p in problems}
    assert got == {("wrong_type", "battery.cells_series"), ("unknown_key", "battery.capcity_mAh"),
                   ("missing_field", "battery.capacity_mAh"), ("unknown_key", "colour")}
    lines = {p.where["key"]: p.where.get("line") for p in problems}
    assert lines["battery.cells_series"] == 4 and lines["battery.capcity_mAh"] == 5 and lines["colour"] == 6
    typo = next(p for p in problems if p.where["key"] == "battery.capcity_mAh")
    assert "did you mean capacity_mAh" in typo.message and "allowed keys under battery" in typo.message


def test_wing_load_needs_geometry(tmp_path):
    write_yaml(tmp_path / "x.yaml", "kind: driveline_sweep\nload: {type: wing_2dof, name: w, inertia_kg_m2: 1e-7}\n"
               "drive: {gear_ratio: 13, spring_Nm_per_rad: 0.01, motor_resistance_ohm: 1.4, "
               "torque_constant_Nm_per_A: 8e-4}\n")
    keys = {p.where["key"] for p in _problems(tmp_path / "x.csv", "driveline_sweep")}
    assert keys == {"load.length_m", "load.mean_chord_m", "load.r3_hat", "load.n_wings"}
    write_yaml(tmp_path / "y.yaml", (tmp_path / "x.yaml").read_text().replace("wing_2dof", "inertia_beam"))
    assert load_sidecar(tmp_path / "y.csv", "driveline_sweep", {})[0]["load"]["type"] == "inertia_beam"


def test_bad_enum_and_duplicate_key(tmp_path):
    write_yaml(tmp_path / "x.yaml", EXAMPLES["driveline_sweep"].replace("wing_1dof", "wing_3dof"))
    (p,) = _problems(tmp_path / "x.csv", "driveline_sweep")
    assert p.code == "bad_value" and "inertia_beam" in p.message
    write_yaml(tmp_path / "y.yaml", "kind: discharge\nkind: discharge\nbattery: {type: t, cells_series: 2, capacity_mAh: 1}\n")
    (p,) = _problems(tmp_path / "y.csv", "discharge")
    assert (p.code, p.where["line"]) == ("duplicate_key", 2)


def test_unknown_flight_signal_key(tmp_path):
    write_yaml(tmp_path / "x.yaml", EXAMPLES["flight"] + "  airspeedd: {source: ARSP.Airspeed}\n")
    (p,) = _problems(tmp_path / "x.tlog", "flight")
    assert p.code == "unknown_key" and p.where["key"] == "signals.airspeedd"


def test_synthetic_truth_is_free_form(tmp_path):
    write_yaml(tmp_path / "x.yaml", EXAMPLES["discharge"] + "synthetic:\n  generator: fwav_ident.synth\n  seed: 7\n"
               "  truth: {battery: {K1: 0.041, ocv: [3.0, 0.5, -0.1], form: rate-kernel}}\n")
    meta, _, _ = load_sidecar(tmp_path / "x.csv", "discharge", {})
    assert meta["synthetic"]["truth"]["battery"]["ocv"] == [3.0, 0.5, -0.1]


def _walk(schema, where=""):
    if isinstance(schema, dict):
        if schema.get("type") == "object" and "properties" in schema:
            yield where, schema
        for k, v in schema.items():
            yield from _walk(v, f"{where}/{k}")
    elif isinstance(schema, list):
        for i, v in enumerate(schema):
            yield from _walk(v, f"{where}/{i}")


@pytest.mark.parametrize("name", ["common", *KINDS])
def test_schemas_are_strict_draft_2020_12(name):
    from jsonschema import Draft202012Validator

    text = resources.files("fwav_ident.schemas").joinpath(f"sidecar_{name}.json").read_text(encoding="utf-8")
    schema = json.loads(text)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    Draft202012Validator.check_schema(schema)
    objects = list(_walk(schema))
    assert objects
    for where, obj in objects:
        if "/if" in where:
            continue  # a condition, not a container
        assert obj.get("additionalProperties") is False, where
    if name != "common":
        validator_for(name)  # references resolve


def test_flight_signal_keys_match_nomenclature():
    common = json.loads(resources.files("fwav_ident.schemas").joinpath("sidecar_common.json").read_text())
    assert set(common["$defs"]["signals"]["properties"]) == set(FLIGHT_SIGNAL_KEYS)
    assert set(schema_for("flight")["properties"]["signals"]) == {"$ref"}


def test_error_in_a_default_says_so(tmp_path):
    write_yaml(tmp_path / "x.yaml", "kind: discharge\nbattery: {type: t, cells_series: 2}\n")
    (p,) = _problems(tmp_path / "x.csv", "discharge", {"battery": {"capacity_mAh": "lots"}})
    assert (p.code, p.where["key"]) == ("wrong_type", "battery.capacity_mAh")
    assert "from config defaults.discharge" in p.message


def test_use_exclude_and_columns_keys(tmp_path):
    write_yaml(tmp_path / "x.yaml", EXAMPLES["discharge"] + "use: {start_s: 10, end_s: 3000}\n"
               "exclude: {reason: connector fell off}\ncolumns:\n  current: {name: Ibatt, unit: mA, scale: -1}\n"
               "csv: {delimiter: \"\\t\", header: false, names: [t, Ibatt], skip_rows: 2}\n")
    meta, _, _ = load_sidecar(tmp_path / "x.csv", "discharge", {})
    assert meta["use"] == {"start_s": 10, "end_s": 3000} and meta["csv"]["delimiter"] == "\t"
    write_yaml(tmp_path / "y.yaml", EXAMPLES["discharge"] + "exclude: {}\ncolumns: {volt: {name: V}}\n")
    got = {(p.code, p.where["key"]) for p in _problems(tmp_path / "y.csv", "discharge")}
    assert got == {("missing_field", "exclude.reason"), ("unknown_key", "columns.volt")}
