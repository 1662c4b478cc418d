"""Known-answer tests of the servo fit on synthetic dynamometer logs read back through the reader.

The logs are generated into a temporary folder by ``synth.dynamometer`` at the issue's sensor
noise (torque 5 mN m, speed 0.05 rad/s, current 10 mA, voltage 5 mV, jitter, dropped samples)
and read with ``io.csvlog.read_csv_log``; the truth comes from each sidecar's ``synthetic.truth``.
"""

from __future__ import annotations

import hashlib
import json
from importlib import resources

import jsonschema
import numpy as np
import pytest

from fwav_ident.exceptions import ConfigError, FitError
from fwav_ident.fitting.paramfile import RunData, values
from fwav_ident.fitting.servo import detect_boundary, fit_servo, voltage_clusters
from fwav_ident.io.csvlog import read_csv_log
from fwav_ident.io.sidecar import load_sidecar
from fwav_ident.models import servo
from fwav_ident.synth.dynamometer import write_dynamometer_examples

SEED = 20261213


def load_runs(paths, kind="dynamometer"):
    runs = []
    for p in paths:
        meta, _, _ = load_sidecar(p, kind, {})
        res = read_csv_log(p, kind, meta)
        runs.append(RunData(p.stem, res.table, meta, str(p), hashlib.sha256(p.read_bytes()).hexdigest()))
    return runs


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    out = tmp_path_factory.mktemp("dynamometer")
    return load_runs(write_dynamometer_examples(out, SEED))


@pytest.fixture(scope="module")
def fitted(runs):
    return fit_servo(runs, {})


@pytest.fixture(scope="module")
def truth(runs):
    t = [r.metadata["synthetic"]["truth"]["servo"] for r in runs]
    assert all(x == t[0] for x in t)
    return t[0]


def voltages_of(runs):
    return [float(np.mean(r.table["voltage_V"])) for r in runs]


def check_bandwidth(d, truth, voltages, rtol=0.02):
    p = values(d)
    for v in voltages:
        ts = servo.stall_torque(v, p["a0"], p["a1"])
        w0 = servo.free_speed(v, p["b0"], p["b1"])
        assert ts == pytest.approx(servo.stall_torque(v, truth["a0"], truth["a1"]), rel=rtol), v
        assert w0 == pytest.approx(servo.free_speed(v, truth["b0"], truth["b1"]), rel=rtol), v


def test_both_forms_returned(fitted):
    assert list(fitted) == ["linear-bandwidth", "linear-bandwidth-i0v"]
    assert set(fitted["linear-bandwidth"]["parameters"]) == set(servo.PARAMETER_UNITS["linear-bandwidth"])
    assert fitted["linear-bandwidth"]["statistics"]["success"]


def test_bandwidth_recovered_at_each_voltage(fitted, runs, truth):
    check_bandwidth(fitted["linear-bandwidth"], truth, voltages_of(runs))


def test_current_model_recovered(fitted, truth):
    p = values(fitted["linear-bandwidth"])
    assert p["i0"] == pytest.approx(truth["i0"], rel=0.03)
    assert p["k_tau"] == pytest.approx(truth["k_tau"], rel=0.03)


def test_i0v_form_recovers_constant_truth(fitted, runs, truth):
    d = fitted["linear-bandwidth-i0v"]
    p = values(d)
    check_bandwidth(d, truth, voltages_of(runs))
    for v in voltages_of(runs):
        i0 = servo.no_load_current(v, p["i0"], p["i0_v"], d["constants"]["v_ref"]["value"])
        assert i0 == pytest.approx(truth["i0"], rel=0.03)
    assert p["k_tau"] == pytest.approx(truth["k_tau"], rel=0.03)
    # the truth has no voltage dependence: i0_v within 4 standard errors of zero
    assert abs(p["i0_v"]) < 4 * d["parameters"]["i0_v"]["stderr"]


def test_cost_went_down(fitted):
    for d in fitted.values():
        s = d["statistics"]
        assert s["cost_final"] < 0.9 * s["cost_initial"]


def test_optimum_speeds_recovered(fitted, truth):
    for row in fitted["linear-bandwidth"]["at_voltages"]:
        w_p, w_e = servo.optimum_speeds(row["voltage_V"], truth["a0"], truth["a1"], truth["b0"],
                                        truth["b1"], truth["i0"], truth["k_tau"])
        assert row["omega_power_rad_s"] == pytest.approx(w_p, rel=0.02)
        assert row["omega_efficiency_rad_s"] == pytest.approx(w_e, rel=0.02)


def test_paramfile_matches_contract_schema(fitted):
    text = resources.files("fwav_ident.schemas").joinpath("paramfile.json").read_text("utf-8")
    schema = json.loads(text)
    for d in fitted.values():
        d = {**d, "group": "example-futaba-s9352hv"}
        jsonschema.validate(json.loads(json.dumps(d)), schema)


def test_detected_boundary_agrees_with_saturated(runs):
    for r in runs:
        t = r.table
        sat = t["saturated"].to_numpy() > 0.5
        det = detect_boundary(t["torque_Nm"].to_numpy(), t["speed_rad_s"].to_numpy())
        assert np.mean(det == sat) > 0.97, r.run_id


def test_fit_without_saturated_column(runs, truth):
    stripped = [RunData(r.run_id, r.table.drop(columns="saturated"), r.metadata, r.path, r.sha256)
                for r in runs]
    d = fit_servo(stripped, {})["linear-bandwidth"]
    check_bandwidth(d, truth, voltages_of(runs))
    assert any(f["code"] == "boundary_detected" for f in d["flags"])


def test_single_voltage_fixes_slopes(runs, truth):
    d = fit_servo(runs[:1], {})["linear-bandwidth"]
    assert d["parameters"]["a1"]["vary"] is False and d["parameters"]["a1"]["value"] == 0.0
    assert any(f["code"] == "single_voltage" for f in d["flags"])
    # a0, b0 are the free speed and stall torque at that (sagging) voltage: free speed is measured
    # at the unloaded voltage, so it matches the truth there
    v_free = float(runs[0].table["voltage_V"].iloc[:100].mean())
    assert d["parameters"]["b0"]["value"] == pytest.approx(
        servo.free_speed(v_free, truth["b0"], truth["b1"]), rel=0.02)


def test_voltage_clusters_split_at_gaps():
    labels = voltage_clusters([6.0, 6.05, 7.4, 7.35, 6.02], gap=0.3)
    assert labels.tolist() == [0, 0, 1, 1, 0]


def test_missing_column_is_named(runs):
    bad = RunData("x", runs[0].table.drop(columns="torque_Nm"), runs[0].metadata, "raw/x.csv")
    with pytest.raises(FitError, match=r"raw/x.csv.*torque_Nm"):
        fit_servo([bad], {})


def test_unknown_option_rejected(runs):
    with pytest.raises(ConfigError, match="boundary_tol"):
        fit_servo(runs, {"boundary_tol": 0.1})


def test_figures_have_units(runs, fitted):
    import matplotlib

    matplotlib.use("Agg")
    from fwav_ident.plotting.servo import servo_figures

    for d in fitted.values():
        figs = servo_figures(runs, d)
        assert set(figs) == {"torque_speed", "power_efficiency", "current"}
        for fig in figs.values():
            for ax in fig.axes:
                assert "[" in ax.get_ylabel()
                assert ax.get_xlabel() == "" or "[" in ax.get_xlabel()  # twin axes share x
            assert all("[" in ax.get_xlabel() for ax in fig.axes[:1])


def test_i0v_form_recovers_voltage_dependent_no_load_current(tmp_path):
    """A truth with i0(V) = i0 + i0_v (V - 7.4): the i0v form recovers it and wins on AIC."""
    from fwav_ident.synth.dynamometer import TRUTH

    truth = {**TRUTH, "i0": 0.30, "i0_v": 0.08}
    runs = load_runs(write_dynamometer_examples(tmp_path, SEED + 1, truth=truth))
    assert runs[0].metadata["synthetic"]["truth"]["servo"]["i0_v"] == 0.08
    out = fit_servo(runs, {})
    alt, default = out["linear-bandwidth-i0v"], out["linear-bandwidth"]
    p = values(alt)
    assert p["i0"] == pytest.approx(truth["i0"], rel=0.03)
    assert p["i0_v"] == pytest.approx(truth["i0_v"], rel=0.05)
    assert p["k_tau"] == pytest.approx(truth["k_tau"], rel=0.03)
    assert alt["statistics"]["aic"] < default["statistics"]["aic"] - 10
    check_bandwidth(default, truth, voltages_of(runs))


def test_residuals_match_the_sensor_noise(fitted):
    """Weighted residuals have unit variance when the fit is right and the noise model matches."""
    s = fitted["linear-bandwidth"]["statistics"]
    assert 0.9 < s["rmse"] < 1.1
    assert 0.005 < s["rmse_torque_Nm"] < 0.010  # 5 mN m torque, 0.05 rad/s speed noise combined


def test_csvwrite_comments_and_sidecar_order(tmp_path):
    import pandas as pd
    import yaml

    from fwav_ident.synth.csvwrite import write_log

    df = pd.DataFrame({"Time (ms)": np.arange(3) * 5.0, "Torque [mN*m]": [1.0, np.nan, 2.5]})
    side = {"synthetic": {"seed": np.int64(3), "truth": {"servo": {"a0": np.float64(-1.0)}}},
            "servo": {"model": "example-x"}, "kind": "dynamometer"}
    csv_path, yaml_path = write_log(tmp_path / "a.csv", df, side, ["rig: bench 3", "units: ms"])
    lines = csv_path.read_text().splitlines()
    assert lines[:3] == ["# rig: bench 3", "# units: ms", "Time (ms),Torque [mN*m]"]
    assert lines[4] == "5,"  # NaN as an empty field
    meta = yaml.safe_load(yaml_path.read_text())
    assert list(meta) == ["kind", "servo", "synthetic"]
    assert meta["synthetic"]["seed"] == 3 and isinstance(meta["synthetic"]["truth"]["servo"]["a0"], float)
    with pytest.raises(ValueError, match="newline"):
        write_log(tmp_path / "b.csv", df, side, ["two\nlines"])
