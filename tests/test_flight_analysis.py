"""Flight-recorder analysis: steady segments, plunge frequency/amplitude, Strouhal, lift, power;
the vehicle-model comparison; real third-party logs."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from conftest import REALDATA
from fwav_ident.models.kinematics import strouhal_number
from fwav_ident.pipeline.flight import analyse_flight_log, validate_flight_log
from fwav_ident.signal.segments import SteadyBands, find_steady_segments, fit_periodic
from fwav_ident.validation.flight import (
    PlungeOptions,
    analyse_flight,
    compare_cycle,
    lift_from_climb,
)

TRUTH = {"f": 4.0, "amp_l": 0.40, "amp_r": 0.38, "mean": 0.05, "U": 5.0, "V": 7.4, "I": 3.4, "pitch": 0.35}
TURN = (25.0, 31.0)  # s: a coordinated turn (bank 0.4 rad, heading rate 0.6 rad/s)
MASS = 0.375
SPAN = 0.58


def _long(signals: dict) -> pd.DataFrame:
    return pd.concat([pd.DataFrame({"time_s": t, "signal": name, "value": v}) for name, (t, v) in signals.items()],
                     ignore_index=True)


def synthetic_flight(rng, duration=60.0, climb_accel=0.0) -> pd.DataFrame:
    """Long-format log: plunge at 200 Hz, states at 10 Hz, noise on every signal, one turn."""
    tp = np.arange(0.0, duration, 0.005)
    ts = np.arange(0.0, duration, 0.1)
    in_turn = (ts >= TURN[0]) & (ts < TURN[1])
    heading = 0.5 + 0.6 * np.clip(ts - TURN[0], 0.0, TURN[1] - TURN[0])
    w = 2 * np.pi * TRUTH["f"]
    # a slightly non-sinusoidal stroke (second harmonic) like a saturated servo
    left = TRUTH["mean"] + TRUTH["amp_l"] * np.sin(w * tp)
    right = TRUTH["mean"] + TRUTH["amp_r"] * np.sin(w * tp + 0.2)
    noise = lambda n, s: s * rng.standard_normal(n)  # noqa: E731
    return _long({
        "plunge_left_rad": (tp, left + noise(tp.size, 0.01)),
        "plunge_right_rad": (tp, right + noise(tp.size, 0.01)),
        "airspeed_m_s": (ts, TRUTH["U"] + noise(ts.size, 0.15)),
        "heading_rad": (ts, np.mod(heading + noise(ts.size, 0.005), 2 * np.pi)),
        "roll_rad": (ts, np.where(in_turn, 0.4, 0.0) + noise(ts.size, 0.02)),
        "pitch_rad": (ts, TRUTH["pitch"] + 0.03 * np.sin(w * ts) + noise(ts.size, 0.01)),
        "climb_m_s": (ts, climb_accel * (ts - ts[0]) + noise(ts.size, 0.05)),
        "voltage_V": (ts, TRUTH["V"] + noise(ts.size, 0.02)),
        "current_A": (ts, TRUTH["I"] + noise(ts.size, 0.05)),
    })


def test_turn_splits_the_log_and_segments_avoid_it(rng):
    search = find_steady_segments(synthetic_flight(rng), SteadyBands())
    assert len(search.segments) == 2
    (a0, a1), (b0, b1) = search.segments
    assert a1 <= TURN[0] and b0 >= TURN[1]
    assert a1 - a0 > 20 and b1 - b0 > 25  # the steady stretches are kept almost whole
    assert search.unchecked == []


def test_measured_values_within_two_percent(rng):
    result, cycles = analyse_flight(synthetic_flight(rng), run_id="synthetic", mass_kg=MASS, semi_span_m=SPAN,
                                    bands=SteadyBands(), options=PlungeOptions())
    assert len(result["segments"]) == 2 and set(cycles) == {"0", "1"}
    for seg in result["segments"]:
        assert seg["flap_frequency_Hz"] == pytest.approx(TRUTH["f"], rel=0.02)
        assert seg["plunge_amplitude_left_rad"] == pytest.approx(TRUTH["amp_l"], rel=0.02)
        assert seg["plunge_amplitude_right_rad"] == pytest.approx(TRUTH["amp_r"], rel=0.02)
        assert seg["plunge_amplitude_rad"] == pytest.approx(0.5 * (TRUTH["amp_l"] + TRUTH["amp_r"]), rel=0.02)
        assert seg["airspeed_m_s"] == pytest.approx(TRUTH["U"], rel=0.02)
        st = TRUTH["f"] * 2 * SPAN * np.cos(TRUTH["mean"]) * np.sin(0.5 * (TRUTH["amp_l"] + TRUTH["amp_r"])) / TRUTH["U"]
        assert seg["strouhal"] == pytest.approx(st, rel=0.02)
        assert seg["power_W"] == pytest.approx(TRUTH["V"] * TRUTH["I"], rel=0.02)
        assert seg["pitch_rad"] == pytest.approx(TRUTH["pitch"], rel=0.02)
        assert seg["lift_N"] == pytest.approx(MASS * 9.80665, rel=0.02)
    assert result["missing"] == ["yaw_rad", "altitude_m"]


def test_plunge_fit_is_exact_for_a_clean_sine_and_unbiased_by_noise(rng):
    t = np.sort(rng.uniform(0.0, 10.0, 3000))  # irregular clock
    y = 0.1 + 0.45 * np.sin(2 * np.pi * 3.7 * t + 1.0)
    clean = fit_periodic(t, y)
    assert clean.frequency_Hz == pytest.approx(3.7, rel=1e-5)
    assert clean.amplitude == pytest.approx(0.45, rel=1e-4)
    assert clean.mean == pytest.approx(0.1, abs=1e-4)
    noisy = fit_periodic(t, y + 0.05 * rng.standard_normal(t.size))
    assert noisy.amplitude == pytest.approx(0.45, rel=0.01)
    assert 0.5 * np.ptp(y + 0.05 * rng.standard_normal(t.size)) > 0.45 * 1.1  # raw half p-p is biased


def test_lift_model_follows_the_climb_acceleration(rng):
    accel = 0.2  # m/s^2 over the segment
    result, _ = analyse_flight(synthetic_flight(rng, climb_accel=accel), run_id="x", mass_kg=MASS,
                               semi_span_m=SPAN, bands=SteadyBands(max_abs_climb_m_s=20.0), options=PlungeOptions())
    seg = result["segments"][0]
    assert seg["climb_acceleration_m_s2"] == pytest.approx(accel, rel=0.05)
    assert seg["lift_N"] == pytest.approx(MASS * (9.80665 + seg["climb_acceleration_m_s2"])
                                          / np.cos(seg["roll_rad"]), rel=1e-12)
    assert seg["lift_N"] == pytest.approx(MASS * (9.80665 + accel), rel=0.005)
    assert lift_from_climb(1.0, 0.0, np.pi / 3) == pytest.approx(2 * 9.80665)


def test_strouhal_number_of_the_seed_flight():
    # docs/equations.md section 8.2: f = 4 Hz, U = 5 m/s, A = 0.40-0.50 m gives St = 0.32-0.40
    assert strouhal_number(4.0, SPAN, np.arcsin(0.2 / SPAN), 0.0, 5.0) == pytest.approx(0.32)


def _write_inputs(tmp_path, table: pd.DataFrame, status="accepted", run_id="f1_tlog"):
    table_path = tmp_path / f"{run_id}.parquet"
    table.to_parquet(table_path)
    qc = {"run_id": run_id, "kind": "flight", "status": status, "problems": [],
          "metadata": {"kind": "flight", "vehicle": {"mass_kg": MASS, "wing": "C"},
                       "command": {"flap_frequency_Hz": 4.0}}}
    if status == "rejected":
        qc["problems"] = [{"severity": "error", "code": "no_flight_signals", "message": "no flight signals found"}]
    qc_path = tmp_path / f"{run_id}.qc.json"
    qc_path.write_text(json.dumps(qc))
    return table_path, qc_path


def test_pipeline_writes_the_contract_shape(tmp_path, rng):
    table_path, qc_path = _write_inputs(tmp_path, synthetic_flight(rng))
    out = tmp_path / "results" / "flight" / "f1_tlog.json"
    analyse_flight_log(table_path, qc_path, {"wings": {"C": {"semi_span_m": SPAN}}}, out)
    d = json.loads(out.read_text())
    assert d["run_id"] == "f1_tlog" and d["missing"] == ["yaw_rad", "altitude_m"]
    contract = {"t_start_s", "t_end_s", "flap_frequency_Hz", "plunge_amplitude_rad", "plunge_amplitude_left_rad",
                "plunge_amplitude_right_rad", "airspeed_m_s", "strouhal", "lift_N", "power_W", "voltage_V",
                "current_A", "pitch_rad"}
    assert all(contract <= set(s) for s in d["segments"]) and len(d["segments"]) == 2
    # semi-span from the vehicle model's geometry when the flight config does not set it
    analyse_flight_log(table_path, qc_path, {}, out, vehicle_cfg={"vehicle": {"wings": {"C": {"semispan_m": SPAN}}}})
    assert json.loads(out.read_text())["segments"][0]["strouhal"] == pytest.approx(d["segments"][0]["strouhal"])


def test_rejected_log_still_writes_its_outputs(tmp_path):
    table_path, qc_path = _write_inputs(tmp_path, pd.DataFrame({"time_s": [], "signal": [], "value": []}),
                                        status="rejected")
    out, val = tmp_path / "f.json", tmp_path / "v.json"
    analyse_flight_log(table_path, qc_path, {}, out)
    d = json.loads(out.read_text())
    assert d["segments"] == [] and "no flight signals found" in d["skipped"]
    validate_flight_log(out, None, None, {}, val, vehicle_cfg={"vehicle": {}})
    v = json.loads(val.read_text())
    assert v["status"] == "skipped" and "no flight signals found" in v["reason"]


def _param(model, params, success=True):
    return {"model": model, "parameters": {k: {"value": v, "unit": "-"} for k, v in params.items()},
            "statistics": {"success": success}}


def test_validation_with_a_stand_in_model(tmp_path, rng):
    table_path, qc_path = _write_inputs(tmp_path, synthetic_flight(rng))
    flight = tmp_path / "flight.json"
    analyse_flight_log(table_path, qc_path, {"wings": {"C": {"semi_span_m": SPAN}}}, flight)
    servo, gear = tmp_path / "servo.json", tmp_path / "geartrain.json"
    servo.write_text(json.dumps(_param("servo", {"a0": 0.1})))
    gear.write_text(json.dumps(_param("geartrain", {"p0": 0.0})))
    seen = []

    def stand_in(conditions, **kw):
        seen.append(conditions)
        ph = np.arange(64) / 64
        return {"lift_N": 3.5, "power_W": 24.0, "phase": ph.tolist(),
                "plunge_rad": (TRUTH["mean"] + conditions["plunge_amplitude_rad"] * np.sin(2 * np.pi * (ph - 0.3))).tolist()}

    out = tmp_path / "val.json"
    # no bench fit of the wing and no flight calibration: config values, every segment predicted
    nocal = {"validation": {"calibration": {"enabled": False}}}
    v = validate_flight_log(flight, servo, gear, nocal, out, vehicle_cfg={"vehicle": {}},
                            simulate=stand_in)
    assert v["status"] == "compared" and len(v["segments"]) == 2 and len(seen) == 2
    assert v["wing_basis"] == "wing_not_identified"
    assert {r["role"] for r in v["segments"]} == {"prediction"}
    assert seen[0]["voltage_V"] == pytest.approx(TRUTH["V"], rel=0.02)
    assert v["segments"][0]["lift_predicted_N"] == 3.5
    assert v["segments"][0]["lift_error_rel"] == pytest.approx((3.5 - v["segments"][0]["lift_measured_N"])
                                                             / v["segments"][0]["lift_measured_N"])
    # the phase origin is removed before comparing the cycle shapes (Fig. 19)
    assert v["cycle"]["metrics"]["rmse"] < 0.02
    assert v["lift_metrics"]["n"] == 2
    # a failed fit is refused unless config allows it
    servo.write_text(json.dumps(_param("servo", {"a0": 0.1}, success=False)))
    v = validate_flight_log(flight, servo, gear, nocal, out, vehicle_cfg={"vehicle": {}},
                            simulate=stand_in)
    assert v["status"] == "skipped" and "did not succeed" in v["reason"]


def test_compare_cycle_detects_an_amplitude_error():
    ph = np.arange(100) / 100
    measured = {"plunge_rad": (0.4 * np.sin(2 * np.pi * ph)).tolist()}
    sim = {"phase": ph.tolist(), "plunge_rad": (0.3 * np.sin(2 * np.pi * ph)).tolist()}
    c = compare_cycle(measured, sim)
    assert c["amplitude_simulated_rad"] == pytest.approx(0.3, rel=1e-3)
    assert c["metrics"]["rmse"] == pytest.approx(0.1 / np.sqrt(2), rel=1e-2)


@pytest.mark.parametrize("name, reader", [("ardusub-small.tlog", "fwav_ident.io.mavlink:read_tlog"),
                                          ("ardusub-small.BIN", "fwav_ident.io.dataflash:read_dataflash")])
def test_real_logs_list_missing_signals(tmp_path, name, reader):
    import importlib

    module, func = reader.split(":")
    table = getattr(importlib.import_module(module), func)(REALDATA / "flight" / name).table
    table_path, qc_path = _write_inputs(tmp_path, table, run_id=name.replace(".", "_"))
    out = tmp_path / "f.json"
    d = analyse_flight_log(table_path, qc_path, {}, out)
    assert {"plunge_left_rad", "plunge_right_rad"} <= set(d["missing"])
    assert set(d["missing"]).isdisjoint(set(table["signal"].unique()))
    assert any("plunge_left_rad missing" in n for n in d["notes"])
    for seg in d["segments"]:
        assert seg["plunge_amplitude_rad"] is None and seg["strouhal"] is None
        # battery and attitude are still measured (the ArduSub BIN logs its current as negative)
        assert np.isfinite(seg["power_W"]) and np.isfinite(seg["voltage_V"]) and np.isfinite(seg["pitch_rad"])
    v = validate_flight_log(out, None, None, {}, tmp_path / "v.json", vehicle_cfg={"vehicle": {}})
    assert v["status"] == "skipped" and v["reason"]


def test_coupled_model_at_measured_conditions(tmp_path, rng, repo):
    """The real vehicle model (models.cycle.solve_cycle) at a synthetic flight's conditions."""
    pytest.importorskip("fwav_ident.models.cycle")
    vehicle_yaml = repo / "config" / "vehicle.yaml"
    if not vehicle_yaml.is_file():
        pytest.skip("config/vehicle.yaml not present")
    import yaml

    vcfg = yaml.safe_load(vehicle_yaml.read_text())
    table_path, qc_path = _write_inputs(tmp_path, synthetic_flight(rng))
    flight = tmp_path / "flight.json"
    analyse_flight_log(table_path, qc_path, {}, flight, vehicle_cfg=vcfg)
    servo, gear = tmp_path / "servo.json", tmp_path / "geartrain.json"
    servo.write_text(json.dumps(_param("servo", {"a0": -1.02, "a1": 0.42, "b0": -18.3, "b1": 5.25,
                                                 "i0": 0.35, "k_tau": 0.45})))
    gear.write_text(json.dumps(_param("geartrain", {"p0": 0.1, "p1": 0.01, "p2": 1e-4})))
    v = validate_flight_log(flight, servo, gear, {"max_segments": 1}, tmp_path / "v.json", vehicle_cfg=vcfg)
    assert v["status"] == "compared", v["reason"]
    row = v["segments"][0]
    assert 0.0 < row["lift_predicted_N"] < 20.0
    # the servo can only cut the commanded (= measured) amplitude, never exceed it
    assert row["plunge_amplitude_simulated_rad"] <= row["plunge_amplitude_measured_rad"] * (1 + 1e-6)
    assert len(v["cycle"]["simulated_rad"]) == len(v["cycle"]["measured_rad"])


@pytest.mark.parametrize("name", ["rr2_example_f1.tlog", "rr2_example_f2.mcap"])
def test_synthetic_lab_flights_recover_the_truth(tmp_path, name):
    """The synthetic lab's flights (written as .tlog/.mcap and read back by the readers)."""
    synth = pytest.importorskip("fwav_ident.synth.flight")
    import yaml

    from fwav_ident.io.mavlink import read_tlog
    from fwav_ident.io.mcap_reader import read_mcap

    logs = {p.name: p for p in synth.write_flight_examples(tmp_path / "raw", seed=2026)}
    path = logs[name]
    truth = yaml.safe_load(path.with_suffix(".yaml").read_text())["synthetic"]["truth"]["flight"]
    table = (read_tlog if path.suffix == ".tlog" else read_mcap)(path).table
    result, _ = analyse_flight(table, run_id=path.stem, mass_kg=0.375, semi_span_m=SPAN, bands=SteadyBands(),
                               options=PlungeOptions())
    segs = result["segments"]
    windows = truth["segments"]
    assert len(segs) == len(windows) == 2  # the turn splits the cruise
    for seg, (w0, w1) in zip(segs, windows, strict=True):
        overlap = min(seg["t_end_s"], w1) - max(seg["t_start_s"], w0)
        assert overlap > 0.8 * (w1 - w0)
        for key in ("flap_frequency_Hz", "plunge_amplitude_rad", "plunge_amplitude_left_rad",
                    "plunge_amplitude_right_rad", "airspeed_m_s"):
            assert seg[key] == pytest.approx(truth[key], rel=0.02), key
    assert result["missing"] == []


def test_metrics_known_values():
    from fwav_ident.validation import metrics

    ref = np.sin(2 * np.pi * np.arange(50) / 50)
    shifted, shift = metrics.align_cycle(ref, np.roll(ref, 7))
    assert shift == 43 and np.allclose(shifted, ref)
    e = metrics.error_summary([2.0, 4.0], [3.0, 3.0])
    assert e == {"n": 2, "bias": 0.0, "rmse": 1.0, "mean_relative_error": pytest.approx(0.125)}
    s = metrics.summary([1.0, 2.0, 3.0, np.nan], [1.0, 2.0, 4.0, 5.0])
    assert s["n"] == 3 and s["r2"] == pytest.approx(0.5) and s["nrmse"] == pytest.approx(np.sqrt(1 / 3) / 2)


def test_sparse_plunge_is_a_missing_measurement_not_a_crash(rng):
    table = synthetic_flight(rng, duration=20.0)
    keep = (table["signal"] != "plunge_left_rad") | (table["time_s"] < 0.1)  # 20 samples of one wing
    result, cycles = analyse_flight(table[keep], run_id="x", mass_kg=MASS, semi_span_m=SPAN,
                                    bands=SteadyBands(), options=PlungeOptions())
    seg = result["segments"][0]
    assert seg["plunge_amplitude_left_rad"] is None
    assert seg["plunge_amplitude_right_rad"] == pytest.approx(TRUTH["amp_r"], rel=0.02)
    assert set(cycles["0"]) == {"right"}
