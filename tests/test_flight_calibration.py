"""Calibration / prediction split of the flight validation (validation/flight_calibration.py)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fwav_ident.pipeline.flight import validate_flight_log
from fwav_ident.validation import flight_calibration as fc

GJ_TRUE = 0.15


def _model_lift(gj, cond):
    """Stand-in coupled model: lift rises with GJ and with airspeed, current with lift."""
    lift = 3.7 * (gj / GJ_TRUE) ** 0.4 * (cond["airspeed_m_s"] / 5.0) ** 2
    return lift, 2.0 + 0.4 * lift


def _flight(tmp_path, n=3):
    rng = np.random.default_rng(3)
    segs = []
    for i in range(n):
        u = 5.0 + 0.1 * i
        cond = {"airspeed_m_s": u}
        lift, cur = _model_lift(GJ_TRUE, cond)
        segs.append({"t_start_s": 10.0 * i, "t_end_s": 10.0 * i + 8, "voltage_V": 7.8,
                     "flap_frequency_Hz": 4.0, "airspeed_m_s": u, "pitch_rad": 0.3,
                     "plunge_amplitude_rad": 0.4,
                     "lift_N": lift * (1 + 0.002 * rng.standard_normal()),
                     "current_A": cur, "power_W": 7.8 * cur})
    path = tmp_path / "flight.json"
    path.write_text(json.dumps({"run_id": "f", "wing": "X", "segments": segs, "cycles": {}}))
    return path


def _stand_in(calls):
    def simulate(conditions, *, wing_params=None, **_kw):
        gj = (wing_params or {}).get("GJ_Nm2", 0.05)          # 0.05: the "config" value
        calls.append(gj)
        lift, cur = _model_lift(gj, conditions)
        ph = np.arange(32) / 32
        return {"lift_N": lift, "current_A": cur, "power_W": 7.8 * cur, "phase": ph.tolist(),
                "plunge_rad": (0.4 * np.sin(2 * np.pi * ph)).tolist()}
    return simulate


def _params(tmp_path):
    servo, gear = tmp_path / "servo.json", tmp_path / "gear.json"
    for p, m in ((servo, "servo"), (gear, "geartrain")):
        p.write_text(json.dumps({"model": m, "parameters": {"a0": {"value": 0.1, "unit": "-"}},
                                 "statistics": {"success": True}}))
    return servo, gear


def test_segment_used_to_calibrate_is_absent_from_that_wings_validation(tmp_path):
    flight = _flight(tmp_path)
    servo, gear = _params(tmp_path)
    calls = []
    v = validate_flight_log(flight, servo, gear, {}, tmp_path / "v.json", vehicle_cfg={"v": 1},
                            simulate=_stand_in(calls))
    assert v["wing_basis"] == "flight_calibrated"
    assert [r["role"] for r in v["segments"]] == ["calibration", "prediction", "prediction"]
    assert v["calibration"]["segments"] == [0]
    # GJ recovered from the calibration segment's lift and current
    assert v["calibration"]["GJ_Nm2"] == pytest.approx(GJ_TRUE, rel=0.03)
    assert v["wing_params"]["GJ_Nm2"] == v["calibration"]["GJ_Nm2"]
    # the validation (metrics, verdicts, plunge cycle) uses the prediction segments only
    assert v["lift_metrics"]["n"] == 2
    assert v["verdict"]["n_calibration"] == 1 and v["verdict"]["n_prediction"] == 2
    assert v["verdict"]["lift"]["pass"] + v["verdict"]["lift"]["fail"] == 2
    assert v["segments"][0]["verdict"]["lift"] == "calibration"
    assert "lift_error_rel" not in v["segments"][0] or v["segments"][0]["role"] == "calibration"
    assert v["segments"][1]["verdict"]["lift"] == "pass"
    assert v["cycle"] is None or v["cycle"]["segment"] != 0
    # a bench-identified wing: no calibration, every segment a prediction
    wingfile = tmp_path / "X.json"
    wingfile.write_text(json.dumps({"model": "wing", "group": "X", "statistics": {"success": True},
                                    "parameters": {"GJ_Nm2": {"value": 0.2, "unit": "N m^2"},
                                                   "gk_k2": {"value": 2.5, "unit": "-"}}}))
    calls.clear()
    v = validate_flight_log(flight, servo, gear, {}, tmp_path / "v.json", vehicle_cfg={"v": 1},
                            simulate=_stand_in(calls), wing_paths=[wingfile])
    assert v["wing_basis"] == "identified" and v["calibration"] is None
    assert {r["role"] for r in v["segments"]} == {"prediction"} and v["lift_metrics"]["n"] == 3
    assert set(calls) == {0.2}
    # neither: config values, flagged
    nocal = {"validation": {"calibration": {"enabled": False}}}
    v = validate_flight_log(flight, servo, gear, nocal, tmp_path / "v.json", vehicle_cfg={"v": 1},
                            simulate=_stand_in(calls))
    assert v["wing_basis"] == "wing_not_identified"
    assert v["verdict"]["lift"]["fail"] == 3        # GJ 0.05 against a 0.15 wing: lift too low


def test_roles_and_verdicts_pure():
    assert fc.segment_roles(3, "flight_calibrated", {"segments": 2}) == [
        "calibration", "calibration", "prediction"]
    assert fc.segment_roles(2, "identified") == ["prediction"] * 2
    with pytest.raises(ValueError, match="wing basis"):
        fc.segment_roles(2, "chosen")
    row = {"role": "prediction", "lift_measured_N": 3.7, "lift_predicted_N": 4.2,
           "current_measured_A": 3.0, "current_predicted_A": 3.1,
           "plunge_amplitude_measured_rad": 0.4, "plunge_amplitude_simulated_rad": None}
    v = fc.verdicts(row, {"lift_rel": 0.1})
    assert v == {"lift": "fail", "current": "pass", "plunge_amplitude": "not_compared"}
    assert row["lift_error_rel"] == pytest.approx(0.5 / 3.7)


def test_calibration_without_a_measured_lift_is_refused():
    with pytest.raises(ValueError, match="measured lift"):
        fc.calibrate_gj([None], [3.0], lambda gj: [(1.0, 1.0)])


def test_report_flight_section_marks_roles_and_verdicts(tmp_path):
    from fwav_ident.pipeline.report import build_report
    from test_report import FIXED_INFO, fabricate_results, section, tables_of

    inputs = fabricate_results(tmp_path)
    flight = json.loads(Path(inputs.flight[0]).read_text())
    servo, gear = _params(tmp_path)
    segs = [{**s, "voltage_V": 7.8, "pitch_rad": 0.3, "current_A": 3.5, "airspeed_m_s": 5.0,
             "plunge_amplitude_rad": 0.4} for s in flight["segments"]]
    for s in segs:
        s["lift_N"] = _model_lift(GJ_TRUE, s)[0]
    fpath = tmp_path / "flight_in.json"
    fpath.write_text(json.dumps({**flight, "segments": segs * 2}))
    validate_flight_log(fpath, servo, gear, {}, inputs.flight_validation[0],
                        vehicle_cfg={"v": 1}, simulate=_stand_in([]))
    index = build_report(inputs, tmp_path / "reports" / "validation", info=FIXED_INFO)
    html = section(index.read_text(encoding="utf-8"), "flight")
    table = next(t for t in tables_of(html) if t["attrs"].get("data-model-run") == "f1_tlog")
    header, *rows = table["rows"]
    col = {h: i for i, h in enumerate(header)}
    assert [r[col["role"]] for r in rows] == ["calibration"] + ["prediction"] * (len(rows) - 1)
    assert rows[0][col["verdict"]] == "calibration"
    assert {r[col["verdict"]] for r in rows[1:]} <= {"pass", "fail"}
    assert "Tolerances: lift 10 %" in html and "calibrated on this log" in html
