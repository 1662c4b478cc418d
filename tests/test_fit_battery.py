"""Round-trip identification of the battery model on the synthetic 2S 370 mAh lab."""

from __future__ import annotations

import json
from importlib.resources import files

import jsonschema
import numpy as np
import pandas as pd
import pytest
import yaml

from battery_helpers import load_run
from fwav_ident.exceptions import FitError
from fwav_ident.fitting import battery as fb
from fwav_ident.fitting.paramfile import RunData, values
from fwav_ident.models import battery as rk
from fwav_ident.synth import discharge as sd

# one xdist worker runs this module (make test: --dist loadgroup), so its module-scoped
# fixtures are built once per session, not once per worker
pytestmark = pytest.mark.xdist_group("fit_battery")

TOL = {"K1": 0.05, "K2": 0.05, "r0": 0.05, "tau_b": 0.15}


@pytest.fixture(scope="module")
def example_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("discharge")
    sd.write_discharge_examples(out, seed=7)
    return out


@pytest.fixture(scope="module")
def example_runs(example_dir):
    return [load_run(p) for p in sorted(example_dir.glob("*.csv"))]


@pytest.fixture(scope="module")
def fitted(example_runs):
    return fb.fit_battery(example_runs, {})


def test_examples_carry_truth_units_and_defects(example_dir, example_runs):
    csvs = sorted(example_dir.glob("*.csv"))
    assert len(csvs) == 4
    sides = [yaml.safe_load(p.with_suffix(".yaml").read_text()) for p in csvs]
    for side in sides:
        assert side["battery"]["type"] == "example-turnigy-2s-370"
        assert side["battery"]["cells_series"] == 2 and side["battery"]["capacity_mAh"] == 370
        assert side["synthetic"]["truth"]["battery"] == sd.TRUTH
    assert any(s.get("columns", {}).get("current", {}).get("unit") == "mA" for s in sides)
    assert "# " in csvs[0].read_text()[:2]
    for run in example_runs:
        t = run.table["time_s"].to_numpy()
        dt = np.diff(t)
        assert dt.max() > 0.3                                     # dropped samples / stall
        assert np.std(dt) > 1e-3                                   # jitter
        v_cell = run.table["voltage_V"].to_numpy() / 2
        assert v_cell[0] > 4.0 and np.min(v_cell[-40:]) < 3.0      # full charge to cutoff


def test_flapping_logs_have_mean_current_and_ripple(example_runs):
    flap = [r for r in example_runs if "flap" in r.run_id]
    means = sorted(float(r.table["current_A"].mean()) for r in flap)
    assert len(flap) == 3
    assert means[0] > 1.9 and means[-1] < 4.7
    for r in flap:
        i = r.table["current_A"].to_numpy()
        assert np.std(i) > 0.3 * np.mean(i)                        # the flap ripple is there


def test_round_trip_recovers_truth(fitted):
    d = fitted["rate-kernel"]
    assert d["statistics"]["success"]
    got = values(d)
    for name, tol in TOL.items():
        assert got[name] == pytest.approx(sd.TRUTH[name], rel=tol), name
    soc = np.linspace(0.1, 1.0, 50)
    ocv_fit = rk.open_circuit_voltage(soc, **{k: got[k] for k in rk.CHEN_OCV})
    ocv_true = rk.open_circuit_voltage(soc, **{k: sd.TRUTH[k] for k in rk.CHEN_OCV})
    assert np.max(np.abs(ocv_fit - ocv_true)) < 0.01
    stats = d["statistics"]
    assert stats["final_chisqr"] < 1e-3 * stats["initial_chisqr"]  # the cost went down
    assert stats["rmse"] < 0.005                                   # noise is 3 mV per sample


def test_round_trip_time_to_cutoff_and_per_run_rmse(fitted):
    for run_id, st in fitted["rate-kernel"]["statistics"]["per_run"].items():
        assert st["rmse_V"] < 0.006, run_id
        assert abs(st["time_to_cutoff_error"]) < 0.005, run_id


def test_ripple_handled_by_raw_rate_term_not_by_mean_current(example_runs, fitted):
    """Pre-averaging the current (g(<i>)) biases the fit; the fit's raw-sample <g(i)> does not.

    With g(<i>) the model misses the Jensen gap ``<g> - g(<i>)`` of the flap ripple; the linear
    term ``r0*C`` at the flapping C-rate absorbs it, so r0 comes out too high by about
    ``gap*K1*C**(K2-1)/r0`` (about 7 % here).
    """
    averaged = []
    for run in example_runs:
        t = run.table["time_s"].to_numpy()
        df = run.table.groupby(np.floor(t).astype(int)).mean()
        averaged.append(RunData(run.run_id, df.reset_index(drop=True), run.metadata, run.path))
    naive = values(fb.fit_battery(averaged, {"alternative_forms": []})["rate-kernel"])
    good = values(fitted["rate-kernel"])
    t = np.arange(0.0, 1.0, 1e-3)                                  # Jensen gap of the flap ripple
    cyc = sd.flapping_current(t, 3.2)
    c_rate = np.mean(cyc) / 0.37
    gap = (rk.cycle_mean_rate_term(cyc, 0.37, 1.0, sd.TRUTH["K2"])
           / rk.rate_term(np.mean(cyc), 0.37, 1.0, sd.TRUTH["K2"]) - 1)
    assert gap > 0.02                                              # about 2.7 % here
    expected = gap * sd.TRUTH["K1"] * c_rate ** (sd.TRUTH["K2"] - 1) / sd.TRUTH["r0"]
    shift = (naive["r0"] - good["r0"]) / sd.TRUTH["r0"]
    assert shift > 0.5 * expected
    assert abs(naive["r0"] / sd.TRUTH["r0"] - 1) > TOL["r0"]       # would fail the round trip
    assert abs(good["r0"] / sd.TRUTH["r0"] - 1) < TOL["r0"]


def test_both_forms_fitted_on_the_same_points_and_compared(fitted):
    assert list(fitted) == ["rate-kernel", "kibam", "two-rc"]
    n = {f: d["statistics"]["n_points"] for f, d in fitted.items()}
    assert len(set(n.values())) == 1
    for alt_form in ("kibam", "two-rc"):                         # the true form wins
        assert fitted["rate-kernel"]["statistics"]["aic"] < fitted[alt_form]["statistics"]["aic"]
        assert fitted["rate-kernel"]["statistics"]["bic"] < fitted[alt_form]["statistics"]["bic"]
    assert set(fitted["kibam"]["parameters"]) == {"c", "k", "r0", *rk.CHEN_OCV}
    assert set(fitted["two-rc"]["parameters"]) == {"r0", "r_ts", "tau_ts", "r_tl", "tau_tl",
                                                   *rk.CHEN_OCV}


def test_parameter_files_follow_the_contract(fitted):
    schema = json.loads(files("fwav_ident.schemas").joinpath("paramfile.json").read_text())
    for form, d in fitted.items():
        jsonschema.validate(json.loads(json.dumps(d)), schema)
        assert d["model"] == "battery" and d["form"] == form
    d = fitted["rate-kernel"]
    assert d["parameters"]["tau_b"]["unit"] == "s" and d["parameters"]["r0"]["unit"] == "ohm A h"
    assert d["constants"]["n_s"]["value"] == 2
    assert d["constants"]["Q_Ah"]["value"] == pytest.approx(0.37)
    assert d["constants"]["mass_g"]["value"] == pytest.approx(24.0)
    codes = {f["code"] for f in d["flags"]}
    assert "constant_current_only" not in codes                  # the pulse test separates them


def test_constant_current_only_is_flagged(example_runs):
    cc = []
    for run in example_runs[:2]:
        df = run.table.copy()
        df["current_A"] = 2.0
        cc.append(RunData(run.run_id, df, run.metadata, run.path))
    d = fb.fit_battery(cc, {"alternative_forms": [], "max_nfev": 50})["rate-kernel"]
    assert "constant_current_only" in {f["code"] for f in d["flags"]}


def test_fixed_parameters_and_options(example_runs):
    d = fb.fit_battery(example_runs[-1:], {"alternative_forms": [], "fixed": {"K2": 1.25},
                                           "resample_s": 2.0})["rate-kernel"]
    assert d["parameters"]["K2"]["vary"] is False
    assert d["parameters"]["K2"]["value"] == 1.25
    assert d["statistics"]["resample_s"] == 2.0
    assert values(d)["r0"] == pytest.approx(sd.TRUTH["r0"], rel=0.05)


def test_options_validate_against_schema():
    schema = json.loads(files("fwav_ident.schemas").joinpath("fit_battery.json").read_text())
    jsonschema.validate({"alternative_forms": ["kibam", "two-rc"], "resample_s": 1.0,
                         "fixed": {"tau_ts": 30.0}, "bounds": {"K2": [1.0, 2.0]}}, schema)
    jsonschema.validate(fb.DEFAULT_OPTIONS, schema)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"resample": 1.0}, schema)             # misspelt key
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate({"alternative_forms": ["peukert"]}, schema)


def test_bad_input_errors_name_the_log():
    with pytest.raises(FitError, match="no accepted"):
        fb.fit_battery([], {})
    meta = {"battery": {"type": "x", "cells_series": 1, "capacity_mAh": 1000}}
    bad = RunData("r1", pd.DataFrame({"time_s": [0.0, 1.0]}), meta, "raw_data/discharge/r1.csv")
    with pytest.raises(FitError, match=r"r1\.csv.*current_A"):
        fb.fit_battery([bad], {})
    flat = RunData("r2", pd.DataFrame({"time_s": [0.0, 1.0, 2.0], "voltage_V": [2.0] * 3,
                                       "current_A": [1.0] * 3}), meta, "raw_data/discharge/r2.csv")
    with pytest.raises(FitError, match=r"r2\.csv.*cutoff"):
        fb.fit_battery([flat], {})
    with pytest.raises(FitError, match="unknown form"):
        fb.fit_battery([flat], {"alternative_forms": ["peukert"]})
    charge = RunData("r3", pd.DataFrame({"time_s": [0.0, 1.0, 2.0], "voltage_V": [4.0] * 3,
                                         "current_A": [-1.0] * 3}), meta, "raw_data/discharge/r3.csv")
    with pytest.raises(FitError, match=r"r3\.csv.*negative.*scale: -1"):
        fb.fit_battery([charge], {})
    no_pack = RunData("r4", charge.table, {"battery": {"type": "x"}}, "raw_data/discharge/r4.csv")
    with pytest.raises(FitError, match=r"r4\.csv.*capacity_mAh"):
        fb.fit_battery([no_pack], {})


def test_figures_per_log_and_capacity_vs_rate(example_runs, fitted):
    import matplotlib

    matplotlib.use("Agg")
    from fwav_ident.plotting.battery import battery_figures

    figs = battery_figures(example_runs, fitted["rate-kernel"])
    assert set(figs) == {f"voltage_{r.run_id}" for r in example_runs} | {"capacity_vs_rate"}
    for name, fig in figs.items():
        for ax in fig.axes:
            assert "[" in ax.get_ylabel(), (name, ax.get_ylabel())
        assert any("[" in ax.get_xlabel() for ax in fig.axes), name
    volt = figs[f"voltage_{example_runs[0].run_id}"]
    main = volt.axes[0]
    measured, model = main.lines[0].get_ydata(), main.lines[1].get_ydata()
    assert np.median(np.abs(model - measured)) < 0.005            # the model overlays the data
    cap = figs["capacity_vs_rate"].axes[0]
    pts = [ln for ln in cap.lines if ln.get_marker() == "o"]
    assert len(pts) == len(example_runs)
    assert all(0.85 < float(ln.get_ydata()[0]) < 1.0 for ln in pts)


def test_single_rate_log_holds_k2_and_says_so(example_runs):
    flap = [r for r in example_runs if "flap-3.2A" in r.run_id]
    d = fb.fit_battery(flap, {"alternative_forms": ["two-rc"]})
    rk_d = d["rate-kernel"]
    assert rk_d["statistics"]["success"]
    assert rk_d["parameters"]["K2"] == pytest.approx(
        {**rk_d["parameters"]["K2"], "value": 1.0, "vary": False})
    assert "single_rate" in {f["code"] for f in rk_d["flags"]}
    assert d["two-rc"]["parameters"]["r_tl"]["vary"] is False
    assert rk_d["statistics"]["rmse"] < 0.005                       # still reproduces the log
    both = fb.fit_battery(example_runs[:2], {"alternative_forms": []})["rate-kernel"]
    assert both["parameters"]["K2"]["vary"] is True                 # two rates: K2 is fitted


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1, 2, 3, 4])
def test_round_trip_over_seeds(tmp_path, seed):
    runs = [load_run(p) for p in sd.write_discharge_examples(tmp_path, seed=seed)]
    got = values(fb.fit_battery(runs, {"alternative_forms": []})["rate-kernel"])
    for name, tol in TOL.items():
        assert got[name] == pytest.approx(sd.TRUTH[name], rel=tol), (seed, name)


@pytest.mark.slow
def test_round_trip_on_raw_samples_matches_windowed(example_runs, fitted):
    raw = values(fb.fit_battery(example_runs, {"alternative_forms": [], "resample_s": 0})
                 ["rate-kernel"])
    for name, tol in TOL.items():
        assert raw[name] == pytest.approx(sd.TRUTH[name], rel=tol), name
        assert raw[name] == pytest.approx(values(fitted["rate-kernel"])[name], rel=tol / 2), name
