"""Real data: the Enertech 2.28 A h pouch cell at 1 C and 2 C (PyBaMM; Ai et al. 2020)."""

from __future__ import annotations

import numpy as np
import pytest
import yaml

from battery_helpers import load_run
from conftest import REALDATA, REPO
from fwav_ident.fitting import battery as fb
from fwav_ident.fitting.paramfile import constants, values
from fwav_ident.models import battery as rk
from fwav_ident.synth import enertech as en
from fwav_ident.validation.battery import per_run_table

SRC = REALDATA / "battery"
RAW = REPO / "raw_data" / "discharge"


@pytest.fixture(scope="module")
def converted(tmp_path_factory):
    out = tmp_path_factory.mktemp("enertech")
    return out, en.convert_enertech(SRC, out)


@pytest.fixture(scope="module")
def fitted(converted):
    _, csvs = converted
    runs = [load_run(p) for p in csvs]
    return runs, fb.fit_battery(runs, {})


def test_conversion_keeps_the_measurement_and_states_the_current(converted):
    out, csvs = converted
    assert [p.name for p in csvs] == ["enertech-pouch-2280_1C.csv", "enertech-pouch-2280_2C.csv"]
    assert (out / "LICENSE.pybamm").read_text() == (SRC / "LICENSE.pybamm").read_text()
    readme = (out / "README.enertech.md").read_text()
    assert "2.28 A" in readme and "4.56 A" in readme and "10.1149/2.0122001JES" in readme
    for csv, (name, c_rate) in zip(csvs, en.SOURCES, strict=True):
        side = yaml.safe_load(csv.with_suffix(".yaml").read_text())
        bat = side["battery"]
        assert bat["type"].startswith("enertech")
        assert bat["cells_series"] == 1 and bat["capacity_mAh"] == 2280
        assert f"{c_rate * 2.28:g} A" in side["notes"]
        assert "synthetic" not in side
        run = load_run(csv)
        t_src, v_src = en.read_enertech(SRC / name)
        np.testing.assert_allclose(run.table["time_s"], t_src)
        np.testing.assert_allclose(run.table["voltage_V"], v_src, atol=1e-9)
        i = run.table["current_A"].to_numpy()
        assert i[0] == 0.0
        np.testing.assert_allclose(i[1:], c_rate * 2.28)


def test_committed_raw_data_equal_a_fresh_conversion(converted):
    _, csvs = converted
    for csv in csvs:
        committed = load_run(RAW / csv.name)
        fresh = load_run(csv)
        np.testing.assert_allclose(committed.table.to_numpy(), fresh.table.to_numpy())
        assert committed.metadata["battery"] == fresh.metadata["battery"]
    assert (RAW / "LICENSE.pybamm").exists() and (RAW / "README.enertech.md").exists()


def test_reader_error_names_file_and_line(tmp_path):
    bad = tmp_path / "bad.txt"
    bad.write_text("0\t4.18\n1\tfour\n")
    with pytest.raises(ValueError, match=r"bad\.txt, line 2"):
        en.read_enertech(bad)


def test_joint_fit_reproduces_both_curves(fitted):
    runs, forms = fitted
    d = forms["rate-kernel"]
    assert d["statistics"]["success"]
    p, c = values(d), constants(d)
    ocv = {k: p[k] for k in rk.CHEN_OCV}
    for run in runs:                                 # independent of the fit's own statistics
        t = run.table["time_s"].to_numpy()
        i = run.table["current_A"].to_numpy()
        v = run.table["voltage_V"].to_numpy()
        sim = rk.simulate_discharge(t, i, c["Q_Ah"], c["n_s"], 1.0, p["K1"], p["K2"],
                                    p["tau_b"], p["r0"], **ocv)
        above = np.arange(t.size) < np.flatnonzero(v <= 3.0)[0]
        rmse = np.sqrt(np.mean((sim["v_cell_V"][above] - v[above]) ** 2))
        assert rmse <= 0.015, run.run_id
        st = d["statistics"]["per_run"][run.run_id]
        assert st["rmse_V"] == pytest.approx(rmse, rel=0.05)
        t_meas = rk.time_to_cutoff(t, v, 3.0)
        assert st["time_to_cutoff_measured_s"] == pytest.approx(t_meas, abs=1.0)
        assert abs(st["time_to_cutoff_error"]) <= 0.01, run.run_id


def test_model_time_to_cutoff_from_constant_current_helper(fitted):
    runs, forms = fitted
    p = values(forms["rate-kernel"])
    for run, c_rate in zip(runs, (1.0, 2.0), strict=True):
        t_meas = rk.time_to_cutoff(run.table["time_s"], run.table["voltage_V"], 3.0)
        t_model = rk.constant_current_time_to_cutoff(c_rate * 2.28, 2.28, 1.0, **p)
        assert t_model == pytest.approx(t_meas, rel=0.01)


def test_identifiability_is_flagged_not_hidden(fitted):
    _, forms = fitted
    for form, d in forms.items():
        codes = {f["code"] for f in d["flags"]}
        assert "constant_current_only" in codes, form
    flagged = {f["parameter"] for f in forms["rate-kernel"]["flags"]
               if f["code"] in ("at_bound", "large_stderr", "high_correlation", "no_stderr")}
    touched = {name for entry in flagged for name in str(entry).split(",")}
    assert touched & {"K1", "K2", "tau_b", "r0"}
    for f in forms["rate-kernel"]["flags"]:                     # a flagged bound is really near
        if f["code"] == "at_bound":
            p = forms["rate-kernel"]["parameters"][f["parameter"]]
            assert min(abs(p["value"] - p["min"]), abs(p["max"] - p["value"])) <= (
                1e-3 * (p["max"] - p["min"]))


def test_near_bound_flag_catches_a_value_just_inside():
    import lmfit

    params = lmfit.Parameters()
    params.add("tau_b", value=1999.95, min=1.0, max=2000.0)
    params.add("K2", value=1.2, min=0.5, max=3.0)
    flags = fb.near_bound_flags(params)
    assert [(f["parameter"], f["code"]) for f in flags] == [("tau_b", "at_bound")]
    params["tau_b"].set(value=2000.0)                             # on it: the generic flag's job
    assert fb.near_bound_flags(params) == []


def test_alternative_form_compared_on_same_points(fitted):
    _, forms = fitted
    assert forms["kibam"]["statistics"]["n_points"] == forms["rate-kernel"]["statistics"]["n_points"]
    for d in forms.values():
        assert d["statistics"]["aic"] is not None and d["statistics"]["bic"] is not None


def test_per_run_validation_table(fitted):
    runs, forms = fitted
    tab = per_run_table(forms["rate-kernel"])
    assert list(tab["run_id"]) == [r.run_id for r in runs]
    assert (tab["rmse_mV"] <= 15.0).all()
    assert (tab["time_to_cutoff_error_pct"].abs() <= 1.0).all()
    t_src, v_src = en.read_enertech(SRC / en.SOURCES[0][0])
    assert tab["time_to_cutoff_measured_s"].iloc[0] == pytest.approx(
        rk.time_to_cutoff(t_src, v_src, 3.0), abs=1.0)
