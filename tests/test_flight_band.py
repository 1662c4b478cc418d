"""Predicted band of each flight-validation segment (validation/flight_band.py,
pipeline/flight_band.py): zero covariance, seeded reproducibility, the truth inside the band."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest

from fwav_ident.pipeline.flight import validate_flight_log
from fwav_ident.pipeline.flight_band import band_options
from fwav_ident.validation import flight_band as fb

GJ0 = 0.15


def _stand_in(conditions, *, wing_params=None, servo=None, **_kw):
    """Lift rises with GJ and the servo's k_tau, current with lift (a smooth stand-in model)."""
    gj = (wing_params or {}).get("GJ_Nm2", 0.05)
    k = servo["parameters"]["k_tau"]["value"]
    lift = 3.7 * (gj / GJ0) ** 0.4 * (k / 0.45) ** 0.2 * (conditions["airspeed_m_s"] / 5.0) ** 2
    ph = np.arange(32) / 32
    return {"lift_N": lift, "current_A": 2.0 + 0.4 * lift, "power_W": 7.8 * (2.0 + 0.4 * lift),
            "phase": ph.tolist(), "plunge_rad": (0.4 * np.sin(2 * np.pi * ph)).tolist()}


def _flight(tmp_path, n=2):
    segs = [{"t_start_s": 10.0 * i, "t_end_s": 10.0 * i + 8, "voltage_V": 7.8,
             "flap_frequency_Hz": 4.0, "airspeed_m_s": 5.0 + 0.1 * i, "pitch_rad": 0.3,
             "plunge_amplitude_rad": 0.4, "lift_N": 3.7 * ((5.0 + 0.1 * i) / 5.0) ** 2,
             "current_A": 2.0 + 0.4 * 3.7 * ((5.0 + 0.1 * i) / 5.0) ** 2, "power_W": 25.0}
            for i in range(n)]
    path = tmp_path / "flight.json"
    path.write_text(json.dumps({"run_id": "f", "wing": "X", "segments": segs, "cycles": {}}))
    return path


def _file(path, model, params, group="g"):
    """A parameter file: ``params`` is ``{name: (value, stderr)}``."""
    path.write_text(json.dumps({
        "model": model, "group": group, "form": "f", "statistics": {"success": True},
        "parameters": {n: {"value": v, "stderr": s, "vary": True, "min": 0.0, "max": 100.0}
                       for n, (v, s) in params.items()}}))
    return path


def _files(tmp_path, rel_sd):
    servo = _file(tmp_path / "servo.json", "servo", {"k_tau": (0.45, 0.45 * rel_sd)})
    gear = _file(tmp_path / "gear.json", "geartrain", {"p0": (0.6, 0.6 * rel_sd)})
    wing = _file(tmp_path / "X.json", "wing", {"GJ_Nm2": (GJ0, GJ0 * rel_sd),
                                                "gk_k2": (2.5, 2.5 * rel_sd)}, group="X")
    return servo, gear, wing


def _validate(tmp_path, rel_sd, *, seed=7, draws=16, name="v"):
    servo, gear, wing = _files(tmp_path, rel_sd)
    opts = band_options({"validation": {"band": {"draws": draws}}}, {"seed": seed})
    return validate_flight_log(_flight(tmp_path), servo, gear, {}, tmp_path / f"{name}.json",
                               vehicle_cfg={"v": 1}, simulate=_stand_in, wing_paths=[wing],
                               band=opts, bands_csv=tmp_path / f"{name}.csv")


def test_zero_covariance_gives_a_zero_width_band(tmp_path):
    v = _validate(tmp_path, 0.0)
    assert v["band"]["drawn_blocks"] == []            # every parameter held (zero variance)
    for r in v["segments"]:
        b = r["band"]["lift"]
        assert b["std"] == 0.0 and b["band_lo"] == b["band_hi"] == r["lift_predicted_N"]
        assert b["n"] == 16
    # the same files with a spread give a band of positive width around the same prediction
    w = _validate(tmp_path, 0.05)
    b = w["segments"][0]["band"]["lift"]
    assert b["band_hi"] - b["band_lo"] > 1e-3 and b["std"] > 0
    assert b["band_lo"] < w["segments"][0]["lift_predicted_N"] < b["band_hi"]
    assert set(w["band"]["drawn_blocks"]) == {"servo", "geartrain", "wing/X"}


def test_seeded_draws_are_reproducible(tmp_path):
    _validate(tmp_path, 0.05, seed=3, name="a")
    _validate(tmp_path, 0.05, seed=3, name="b")
    _validate(tmp_path, 0.05, seed=4, name="c")
    a, b, c = (pd.read_csv(tmp_path / f"{n}.csv") for n in "abc")
    assert list(a.columns) == list(fb.COLUMNS) and len(a) == 2 * len(fb.QUANTITIES)
    pd.testing.assert_frame_equal(a, b)
    assert not np.allclose(a["band_lo"], c["band_lo"])


def test_no_band_writes_a_header_only_csv_and_a_failed_band_is_confined(tmp_path):
    servo, gear, wing = _files(tmp_path, 0.05)
    v = validate_flight_log(_flight(tmp_path), servo, gear, {}, tmp_path / "v.json",
                            vehicle_cfg={"v": 1}, simulate=_stand_in, wing_paths=[wing],
                            bands_csv=tmp_path / "v.csv")
    assert v["band"] is None and pd.read_csv(tmp_path / "v.csv").empty
    assert band_options({"validation": {"band": {"enabled": False}}}, {}) is None

    def fails_in_draws(conditions, **kw):
        if kw["servo"]["parameters"]["k_tau"]["value"] != 0.45:
            raise RuntimeError("no cycle")
        return _stand_in(conditions, **kw)

    opts = band_options({}, {"seed": 1})
    v = validate_flight_log(_flight(tmp_path), servo, gear, {}, tmp_path / "w.json",
                            vehicle_cfg={"v": 1}, simulate=fails_in_draws, wing_paths=[wing],
                            band=opts, bands_csv=tmp_path / "w.csv")
    assert v["status"] == "compared" and v["band"]["n_failed"] == opts["draws"]
    assert v["segments"][0]["band"]["lift"]["n"] == 0


def test_statistics_and_inside():
    s = fb.band_statistics(np.linspace(0.0, 1.0, 101), 0.90)
    assert s["band_lo"] == pytest.approx(0.05) and s["band_hi"] == pytest.approx(0.95)
    assert fb.inside(0.5, s["band_lo"], s["band_hi"]) is True
    assert fb.inside(0.99, s["band_lo"], s["band_hi"]) is False
    assert fb.inside(None, 0.0, 1.0) is None


def test_calibrated_wing_is_recalibrated_in_every_draw(tmp_path):
    """A flight-calibrated wing: GJ re-fitted per draw with that draw's servo (conditioned on
    it), gk_k2 from the prior over the fit.wing bounds."""
    servo, gear, _ = _files(tmp_path, 0.05)
    seen = []

    def model(conditions, **kw):
        seen.append((kw["servo"]["parameters"]["k_tau"]["value"],
                     (kw.get("wing_params") or {}).get("GJ_Nm2")))
        return _stand_in(conditions, **kw)

    opts = band_options({"validation": {"band": {"draws": 4}}}, {"seed": 1})
    v = validate_flight_log(_flight(tmp_path, n=3), servo, gear, {}, tmp_path / "v.json",
                            vehicle_cfg={"v": 1}, simulate=model, band=opts)
    assert v["wing_basis"] == "flight_calibrated"
    assert v["band"]["drawn_blocks"] == ["servo", "geartrain", "wing/X"]
    assert any("re-calibrated" in n for n in v["band"]["notes"])
    # the stand-in's lift depends on GJ^0.4 k_tau^0.2: a calibration that holds the calibration
    # segment's lift makes GJ k_tau^0.5 constant over the draws
    finals = {}
    for k, gj in seen:
        finals.setdefault(k, []).append(gj)
    ks = [k for k in finals if k != 0.45]
    assert len(ks) >= 3
    products = [finals[k][-1] * k ** 0.5 for k in ks]
    assert np.ptp(products) / np.mean(products) < 0.01
    assert "band" not in v["segments"][0] and "band" in v["segments"][1]


@pytest.mark.slow
def test_band_of_a_synthetic_segment_contains_the_truth_prediction(tmp_path, repo):
    """The real coupled model: files 'fitted' one standard error away from the truth in GJ give a
    band that contains the truth model's prediction; six standard errors away, it does not."""
    import yaml

    from fwav_ident.simulation.flight_conditions import run_vehicle_model
    from fwav_ident.synth.flight_trim import truths

    vcfg = yaml.safe_load((repo / "config" / "vehicle.yaml").read_text())
    t = truths()
    seg = {"t_start_s": 0.0, "t_end_s": 10.0, "voltage_V": 7.83, "flap_frequency_Hz": 4.0,
           "airspeed_m_s": 5.48, "pitch_rad": 0.355, "plunge_amplitude_rad": 0.397,
           "plunge_mean_rad": 0.05, "climb_m_s": 0.0, "lift_N": 3.675, "current_A": 3.575}
    flight = tmp_path / "flight.json"
    flight.write_text(json.dumps({"run_id": "s", "wing": "C", "segments": [seg], "cycles": {}}))
    wing_truth = {k: t["wing"][k] for k in ("GJ_Nm2", "gk_k2", "EI_Nm2")}

    def file(name, model, truth, rel, shift=None, group="g"):
        shift = shift or {}
        return _file(tmp_path / name, model, {
            k: (v + shift.get(k, 0.0) * rel.get(k, 0.005) * abs(v), rel.get(k, 0.005) * abs(v))
            for k, v in truth.items() if k != "p_idle" and v != 0}, group=group)

    servo = file("servo.json", "servo", t["servo"], {})
    gear = file("gear.json", "geartrain", t["geartrain"], {})
    truth_sim = run_vehicle_model({k: seg[k] for k in (
        "voltage_V", "flap_frequency_Hz", "airspeed_m_s", "pitch_rad", "plunge_amplitude_rad",
        "plunge_mean_rad", "climb_m_s")}, wing="C", servo=json.loads(servo.read_text()),
        geartrain=json.loads(gear.read_text()), vehicle_cfg=vcfg, options={},
        wing_params=wing_truth)
    wing_rel = {"GJ_Nm2": 0.03, "gk_k2": 0.005}
    opts = band_options({"validation": {"band": {"draws": 8}}}, {"seed": 11})
    for shift, expect_inside in ((1.0, True), (6.0, False)):
        wing = file("C.json", "wing", {"GJ_Nm2": wing_truth["GJ_Nm2"], "gk_k2": 2.5}, wing_rel,
                    {"GJ_Nm2": shift}, group="C")
        d = json.loads(wing.read_text())
        d["parameters"]["EI_Nm2"] = {"value": wing_truth["EI_Nm2"], "vary": False}
        wing.write_text(json.dumps(d))
        v = validate_flight_log(flight, servo, gear, {"max_segments": 1}, tmp_path / "v.json",
                                vehicle_cfg=vcfg, wing_paths=[wing], band=opts)
        b = v["segments"][0]["band"]["lift"]
        assert v["band"]["n_failed"] == 0 and b["n"] == 8
        assert (b["band_lo"] <= truth_sim["lift_N"] <= b["band_hi"]) is expect_inside, (
            shift, b, truth_sim["lift_N"])


def test_lift_figure_draws_the_band_beside_each_measured_point(tmp_path):
    from fwav_ident.plotting.flight_figures import lift_figure

    v = _validate(tmp_path, 0.05)
    flight = json.loads((tmp_path / "flight.json").read_text())
    fig = lift_figure(v, flight)
    lift_ax, current_ax = fig.axes[:2]
    for ax, q in ((lift_ax, "lift"), (current_ax, "current")):
        bars = [c for c in ax.containers if type(c).__name__ == "ErrorbarContainer"]
        assert len(bars) == 1
        x, y = bars[0].lines[0].get_data()
        assert list(x) == pytest.approx([0.18, 1.18])      # beside segments 0 and 1
        assert list(y) == pytest.approx([r["band"][q]["mean"] for r in v["segments"]])
    # without a band (a validation written before bands): no error bars, the points remain
    for r in v["segments"]:
        r.pop("band")
    fig = lift_figure(v, flight)
    assert not [c for c in fig.axes[0].containers if type(c).__name__ == "ErrorbarContainer"]
    assert len(fig.axes[0].lines) >= 2
