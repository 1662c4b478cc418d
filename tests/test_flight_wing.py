"""A wing without bench logs calibrated on its flight logs (pipeline/flight_wing.py): the file, the
flight validation that reads it, and the vehicle context built from it."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml

from fwav_ident.pipeline.config import load_schema
from fwav_ident.pipeline.flight import validate_flight_log
from fwav_ident.pipeline.flight_wing import calibrate_wing_from_flights
from test_flight_calibration import GJ_TRUE, _model_lift, _params, _stand_in

ROOT = Path(__file__).resolve().parents[1]
VEHICLE = yaml.safe_load((ROOT / "config" / "vehicle.yaml").read_text())["vehicle"]
WING = "C"
CONFIG_GJ = float(VEHICLE["wings"][WING]["GJ_Nm2"])


def _log(tmp_path, run_id, n, noise, seed, status="accepted"):
    """A segments file and QC record of one flight of wing C (stand-in model's lift/current)."""
    rng = np.random.default_rng(seed)
    segs = []
    for i in range(n):
        u = 5.0 + 0.1 * i
        lift, cur = _model_lift(GJ_TRUE, {"airspeed_m_s": u})
        segs.append({"t_start_s": 10.0 * i, "t_end_s": 10.0 * i + 8, "voltage_V": 7.8,
                     "flap_frequency_Hz": 4.0, "airspeed_m_s": u, "pitch_rad": 0.3,
                     "plunge_amplitude_rad": 0.4,
                     "lift_N": lift * (1 + noise * rng.standard_normal()),
                     "current_A": cur * (1 + noise * rng.standard_normal()),
                     "power_W": 7.8 * cur})
    f = tmp_path / f"{run_id}.json"
    f.write_text(json.dumps({"run_id": run_id, "wing": WING, "segments": segs, "cycles": {}}))
    q = tmp_path / f"{run_id}.qc.json"
    q.write_text(json.dumps({"run_id": run_id, "status": status,
                             "path": f"raw_data/flight/{run_id}.tlog", "sha256": "0" * 64}))
    return str(f), str(q)


def test_joint_flight_calibration_file_feeds_validation_and_vehicle_context(tmp_path):
    a, b = _log(tmp_path, "f1", 3, 0.01, 1), _log(tmp_path, "f2", 2, 0.01, 2)
    servo, gear = _params(tmp_path)
    out = tmp_path / "params" / f"{WING}.json"
    calls = []
    d = calibrate_wing_from_flights(WING, [a[0], b[0]], [a[1], b[1]], servo, gear, {}, VEHICLE,
                                    out, simulate=_stand_in(calls))
    saved = json.loads(out.read_text())
    jsonschema.validate(saved, load_schema("paramfile.json"))
    assert saved == json.loads(json.dumps(d))
    assert saved["basis"] == "flight_calibrated" and saved["group"] == WING
    assert saved["runs"] == ["f1", "f2"] and saved["statistics"]["success"] is True
    # one calibration segment per log (config default), fitted jointly: 2 segments, 4 residuals
    segs = saved["calibration"]["segments"]
    assert [(s["run_id"], s["index"]) for s in segs] == [("f1", 0), ("f2", 0)]
    assert saved["calibration"]["combine"] == "joint"
    gj = saved["parameters"]["GJ_Nm2"]
    assert gj["value"] == pytest.approx(GJ_TRUE, rel=0.1)
    # 1 % noise on lift and current: the standard error is small but not zero, and the truth is
    # within a few of them
    assert 0 < gj["stderr"] < 0.1 * gj["value"]
    assert abs(gj["value"] - GJ_TRUE) < 4 * gj["stderr"]
    gk = saved["parameters"]["gk_k2"]
    assert gk["vary"] is False and gk["value"] == VEHICLE["aero"]["gk_k2"]
    assert any(f["parameter"] == "gk_k2" and f["code"] == "flat_profile" for f in saved["flags"])
    # the validation of f1 reads the file: its segment 0 is calibration, 1 and 2 predictions, all
    # at the file's GJ (never the config value, never re-calibrated per log)
    calls.clear()
    v = validate_flight_log(a[0], servo, gear, {}, tmp_path / "v1.json", vehicle_cfg=VEHICLE,
                            simulate=_stand_in(calls), wing_paths=[out])
    assert v["wing_basis"] == "flight_calibrated" and v["wing_params_file"] == str(out)
    assert [r["role"] for r in v["segments"]] == ["calibration", "prediction", "prediction"]
    assert v["calibration"]["segments"] == [0] and v["calibration"]["logs"] == ["f1", "f2"]
    assert v["lift_metrics"]["n"] == 2 and v["verdict"]["n_calibration"] == 1
    assert set(calls) == {gj["value"]}
    # the vehicle context built from the file: the calibrated GJ, basis flight_calibrated
    from fwav_ident.pipeline.vehicle import wing_files
    from fwav_ident.simulation import tradespace

    params, bases = wing_files([out])
    assert bases == {WING: "flight_calibrated"} and params[WING]["GJ_Nm2"] == gj["value"]
    ctx = tradespace.Context(servo={}, geartrain={}, battery={}, n_s=2, vehicle=VEHICLE,
                             mission={}, wing_params=params, wing_bases=bases)
    assert ctx.wing(WING).GJ_Nm2 == gj["value"] != CONFIG_GJ
    assert ctx.wing_basis(WING) == "flight_calibrated" and ctx.wing_basis("A") == (
        "wing_not_identified")
    # the report's view of the file and the published comparison's wording say so
    from fwav_ident.report.params import param_view
    from fwav_ident.validation import published

    view = param_view(out, {})
    assert view["basis"] == "flight_calibrated"
    assert view["basis_text"].startswith("flight_calibrated: no wing-bench logs")
    assert "f1, f2" in view["basis_text"]
    assert published._twist(params, WING, bases).startswith("flight_calibrated")
    assert published._twist(params, WING).startswith(f"wing {WING} identified")
    import pandas as pd

    ts = pd.DataFrame({"wing": [WING, "A"], "wing_basis": ["flight_calibrated",
                                                           "wing_not_identified"]})
    assert published._wing_note(ts, WING) == f"; wing {WING}: flight_calibrated"
    assert published._wing_note(ts, "A") == "; wing A: wing_not_identified"


def test_a_wing_whose_flights_give_no_calibration_keeps_config_values(tmp_path):
    a = _log(tmp_path, "f1", 2, 0.0, 1, status="rejected")
    servo, gear = _params(tmp_path)
    out = tmp_path / f"{WING}.json"
    d = calibrate_wing_from_flights(WING, [a[0]], [a[1]], servo, gear, {}, VEHICLE, out,
                                    simulate=_stand_in([]))
    jsonschema.validate(json.loads(out.read_text()), load_schema("paramfile.json"))
    assert d["statistics"]["success"] is False and d["basis"] == "flight_calibrated"
    assert "no usable calibration segment" in d["statistics"]["message"]
    from fwav_ident.pipeline.vehicle import wing_files

    assert wing_files([out]) == ({}, {})
    # its validation: config values, every segment a prediction, and the reason
    good = _log(tmp_path, "f2", 2, 0.0, 1)
    v = validate_flight_log(good[0], servo, gear, {}, tmp_path / "v.json", vehicle_cfg=VEHICLE,
                            simulate=_stand_in([]), wing_paths=[out])
    assert v["wing_basis"] == "wing_not_identified"
    assert {r["role"] for r in v["segments"]} == {"prediction"}
    assert "no usable calibration segment" in v["calibration"]["failed"]


# ---- the reduced workflow: wing C flown, no wing-bench logs ----------------------------------

#: Targets of the reduced run: the trade space (wing C, 2 cases), both flight validations and the
#: published comparison (its sensitivity included); not the report or the uncertainty stage.
FLIGHT_TARGETS = ["results/sim/tradespace.csv",
                  "results/validation/flight/rr2_example_f1_tlog.json",
                  "results/validation/flight/rr2_example_f2_mcap.json",
                  "results/validation/published_comparison.csv"]


@pytest.fixture(scope="module")
def flown_project(tmp_path_factory):
    """The reduced project (tests/reduced_project.py) with the shipped flight logs of wing C and
    no wing-bench log, run once per session (niced) to the targets above."""
    import shutil
    import subprocess

    import reduced_project as rp

    def build(folder: Path) -> dict:
        proj = rp.make(folder, kinds=("discharge", "dynamometer", "geartrain_sweep", "flight"))
        for src in sorted((ROOT / "raw_data" / "flight").iterdir()):
            shutil.copy(src, proj / "raw_data" / "flight" / src.name)
        res = subprocess.run(["nice", "-n", "10", *rp.command(targets=FLIGHT_TARGETS)],
                             cwd=proj, capture_output=True, text=True, timeout=1800,
                             env=rp.env())
        return {"returncode": res.returncode, "output": (res.stdout + res.stderr)[-6000:]}

    shared, out = rp.run_once(tmp_path_factory, "flight-wing-workflow", build)
    assert out["returncode"] == 0, out["output"]
    return shared / "proj"


@pytest.mark.slow
@pytest.mark.xdist_group("flight_wing_workflow")
def test_reduced_workflow_trade_space_uses_the_flight_calibrated_wing(flown_project):
    import pandas as pd

    proj = flown_project
    assert not (proj / "raw_data" / "wing_bench").exists()
    wing = json.loads((proj / "results/params/wing/C.json").read_text())
    jsonschema.validate(wing, load_schema("paramfile.json"))
    assert wing["basis"] == "flight_calibrated" and wing["statistics"]["success"] is True
    assert wing["runs"] == ["rr2_example_f1_tlog", "rr2_example_f2_mcap"]
    gj = wing["parameters"]["GJ_Nm2"]["value"]
    assert gj != pytest.approx(CONFIG_GJ, rel=0.05)
    # the trade space: wing C's rows say flight_calibrated
    ts = pd.read_csv(proj / "results/sim/tradespace.csv")
    assert set(ts.loc[ts["wing"] == "C", "wing_basis"]) == {"flight_calibrated"}
    # its cycle table was solved with the calibrated GJ, not the config value
    with np.load(proj / "results/sim/tables/C.npz") as z:
        names = [str(n) for n in z["wing_param_names"]]
        used = dict(zip(names, z["wing_params"].tolist(), strict=True))
        assert str(z["wing_basis"]) == "flight_calibrated"
    assert used["GJ_Nm2"] == pytest.approx(gj, rel=1e-12)
    assert used["gk_k2"] == pytest.approx(wing["parameters"]["gk_k2"]["value"])
    # the published comparison names the basis
    comp = pd.read_csv(proj / "results/validation/published_comparison.csv")
    assert comp["assumption"].str.contains("wing C: flight_calibrated").any()
    assert comp["assumption"].str.contains("calibrated on the lift and pack current").any()
    # each log's calibration segments are the file's, and absent from its validation
    for run_id in wing["runs"]:
        v = json.loads((proj / f"results/validation/flight/{run_id}.json").read_text())
        cal = sorted(s["index"] for s in wing["calibration"]["segments"]
                     if s["run_id"] == run_id)
        assert cal, run_id
        assert v["wing_basis"] == "flight_calibrated" and v["calibration"]["segments"] == cal
        assert v["wing_params"]["GJ_Nm2"] == gj
        roles = {r["index"]: r["role"] for r in v["segments"]}
        assert [i for i, r in roles.items() if r == "calibration"] == cal
        pred = [r for r in v["segments"] if r["role"] == "prediction"
                and r["status"] == "compared" and r["lift_measured_N"] is not None]
        assert v["lift_metrics"]["n"] == len(pred) >= 1
        assert v["verdict"]["n_calibration"] == len(cal)
        for r in v["segments"]:
            if r["index"] in cal:
                assert set(r["verdict"].values()) == {"calibration"} and "band" not in r


@pytest.mark.slow
@pytest.mark.xdist_group("flight_wing_workflow")
def test_reduced_workflow_rule_graph_is_acyclic_calibration_before_validation(flown_project):
    """flight_analyse -> flight_calibrate_wing_C -> {flight_validate, vehicle_cycle_table}, and no
    path from a validation back to the calibration."""
    import re
    import subprocess

    import reduced_project as rp

    res = subprocess.run(["nice", "-n", "10", *rp.command("--rulegraph", targets=FLIGHT_TARGETS)],
                         cwd=flown_project, capture_output=True, text=True, timeout=600,
                         env=rp.env())
    assert res.returncode == 0, res.stderr[-3000:]
    names = dict(re.findall(r"^\s*(\d+)\[label = \"([\w.-]+)\"", res.stdout, flags=re.M))
    edges = {(names[a], names[b]) for a, b in re.findall(r"^\s*(\d+) -> (\d+)$", res.stdout,
                                                         flags=re.M)}
    cal = "flight_calibrate_wing_C"
    assert {("flight_analyse", cal), (cal, "flight_validate"),
            (cal, "vehicle_cycle_table")} <= edges

    def upstream(rule, seen=None):
        seen = set() if seen is None else seen
        for a, b in edges:
            if b == rule and a not in seen:
                seen.add(a)
                upstream(a, seen)
        return seen

    assert "flight_validate" not in upstream(cal) and cal not in upstream(cal)


def test_report_shows_the_flight_calibrated_wing_and_its_trade_space_basis(tmp_path):
    import dataclasses

    from fwav_ident.pipeline.report import build_report
    from test_report import FIXED_INFO, fabricate_results

    a, b = _log(tmp_path, "f1", 2, 0.01, 1), _log(tmp_path, "f2", 2, 0.01, 2)
    servo, gear = _params(tmp_path)
    inputs = fabricate_results(tmp_path / "proj")
    wing = tmp_path / "proj" / "results" / "params" / "wing" / f"{WING}.json"
    calibrate_wing_from_flights(WING, [a[0], b[0]], [a[1], b[1]], servo, gear, {}, VEHICLE,
                                wing, simulate=_stand_in([]))
    ts = tmp_path / "proj" / "results" / "sim" / "tradespace.csv"
    ts.parent.mkdir(parents=True, exist_ok=True)
    ts.write_text("wing,capacity_mAh,objective,max_net_lift_N,discharge_time_s,endurance_s,"
                  "strouhal_min,strouhal_max,wing_basis\n"
                  f"{WING},800,max_lift,1.5,760,700,0.3,0.3,flight_calibrated\n")
    inputs = dataclasses.replace(inputs, params=[*inputs.params, str(wing)],
                                 vehicle_tables=[str(ts), *inputs.vehicle_tables])
    html = build_report(inputs, tmp_path / "reports", info=FIXED_INFO).read_text()
    assert 'data-basis="flight_calibrated"' in html
    assert "flight_calibrated: no wing-bench logs; GJ_Nm2 calibrated jointly on 2 cruise" in html
    assert "<td>flight_calibrated</td>" in html.replace(" ", "")
