"""Drive-line analyses: power minimum, energy balance, torque cancellation, sensitivities,
and the analysis stages end to end."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import REPO
from fwav_ident.fitting.paramfile import constant_entry, parameter_entry, write_param_file
from fwav_ident.models import driveline as dl
from fwav_ident.pipeline.validate import driveline_conclusions
from fwav_ident.simulation import driveline as sim

K_S, J0, N, K_T, R = 9.815e-3, 2.691e-7, 13.0, 8.1e-4, 1.4
WING4 = dict(J_s=3.64e-7 + J0, B_l=6e-6, B_aero=float(dl.aero_damping(1.225, 0.0633, 0.020, 0.57, 3.4, 2)))
R_AC = 0.57 * 0.0633


def _parabola_vertex(x, y):
    c = np.polyfit(x, y, 2)
    return -c[1] / (2 * c[0])


def test_min_input_power_at_f0_without_aero_damping():
    """B_aero = 0, the minimum along a constant-velocity curve is at f0 within 0.5 %,
    by the harmonic balance and by time-integrated cycles driven with its currents."""
    j, bl = 3.64e-7 + J0, 6e-6
    f0 = float(dl.natural_frequency(K_S, j))
    for v in (2.0, 4.0):
        f_min = sim.extremum_frequency(v, R_AC, j, bl, 0.0, K_S, N, K_T, R)[0]
        assert f_min == pytest.approx(f0, rel=0.005)
    f = f0 * np.linspace(0.97, 1.03, 9)
    op = sim.operating_point(2 * np.pi * f, 3.0, R_AC, j, bl, 0.0, K_S, N, K_T, R)
    p_int = sim.integrated_cycle_powers(f, op["current_amplitude_A"], j, bl, 0.0, K_S, N, K_T, R)["P_el"]
    assert _parabola_vertex(f, p_int) == pytest.approx(f0, rel=0.005)
    assert np.argmin(p_int) == 4


def test_min_power_is_not_trivially_at_f0_for_constant_amplitude():
    """Control: at constant *stroke amplitude* (not velocity) the minimum moves off f0, so the test
    above can fail for a wrong curve definition."""
    j, bl = WING4["J_s"], WING4["B_l"]
    f = np.linspace(10, 30, 4001)
    w = 2 * np.pi * f
    cur = dl.current_for_amplitude(w, 0.6, j, bl, WING4["B_aero"], K_S, N, K_T)
    p = dl.cycle_powers(w, 0.6, cur, bl, WING4["B_aero"], R)["P_el"]
    assert abs(f[np.argmin(p)] / float(dl.natural_frequency(K_S, j)) - 1) > 0.02


@pytest.mark.parametrize("f_Hz", [16.0, 19.8, 24.0])
def test_hb_input_power_matches_integrated_cycle_and_energy_balance(f_Hz):
    """With damping, HB <V_m i> matches a steady integrated cycle within 1 %, and in that
    cycle <V_m i> = copper loss + mechanical dissipation within 0.5 %."""
    op = sim.operating_point(2 * np.pi * f_Hz, 4.0, R_AC, WING4["J_s"], WING4["B_l"], WING4["B_aero"],
                             K_S, N, K_T, R)
    integ = sim.integrated_cycle_powers(f_Hz, op["current_amplitude_A"], WING4["J_s"], WING4["B_l"],
                                        WING4["B_aero"], K_S, N, K_T, R)
    assert integ["P_el"][0] == pytest.approx(float(op["P_el"]), rel=0.01)
    assert integ["P_el"][0] == pytest.approx(integ["P_copper"][0] + integ["P_mech"][0], rel=0.005)
    assert integ["P_mech"][0] > 0.5 * integ["P_el"][0]  # the mechanical part is not negligible


def test_spring_cancels_inertial_torque_at_f0_only():
    f0 = float(dl.natural_frequency(K_S, WING4["J_s"]))
    f = np.array([f0, 0.85 * f0, 1.15 * f0])
    tb = sim.torque_breakdown(f, 0.3, WING4["J_s"], WING4["B_l"], WING4["B_aero"], K_S, N, K_T)
    assert tb["spring_inertia_residual"][0] < 0.01
    assert np.all(tb["spring_inertia_residual"][1:] > 0.1)
    total = tb["inertial"] + tb["spring"] + tb["friction"] + tb["aero"]
    np.testing.assert_allclose(total, tb["motor"], atol=1e-9 * np.abs(tb["motor"]).max())
    assert tb["harmonic"]["inertial"][0] > 2 * (tb["harmonic"]["friction"][0] + tb["harmonic"]["aero"][0])


def _resonant(Nv, Ks, **kw):
    J_m = 5e-10
    J_G = float(sim.gear_inertia(WING4["J_s"], 3.64e-7, J_m, N))
    return sim.resonant_efficiency(Nv, Ks, 3.0, R_AC, 3.64e-7, J_G, J_m, WING4["B_l"], WING4["B_aero"],
                                   K_T, R, N_ref=N, **kw)


def test_sensitivity_properties_of_the_resonant_operating_point():
    gears = np.arange(2.0, 41.0)
    g = _resonant(gears, K_S)
    assert np.all(np.diff(g["efficiency"]) > 0)          # copper loss ~ 1/N^2 at resonance
    assert g["f0_Hz"][11] == pytest.approx(float(dl.natural_frequency(K_S, WING4["J_s"])))  # N = 13
    s = _resonant(N, K_S * np.linspace(0.5, 2, 7))
    np.testing.assert_allclose(s["efficiency"], s["efficiency"][0], rtol=1e-12)  # flat in K_s
    lim = _resonant(gears, K_S, current_limit_A=0.3, f_band_Hz=(16.0, 26.0))
    feas = gears[lim["feasible"]]
    assert 2 < feas.min() and feas.max() < 40 and np.all(lim["current_amplitude_A"][lim["feasible"]] <= 0.3)
    mf = _resonant(gears, K_S, friction_motor_fraction=0.7)
    k = int(np.argmax(mf["efficiency"]))
    assert 0 < k < gears.size - 1                          # N-dependent friction: interior optimum


def test_grid_is_vectorised_and_matches_pointwise():
    n = np.linspace(2, 40, 50)[:, None]
    k = K_S * np.linspace(0.5, 2, 50)[None, :]
    grid = _resonant(n, k, current_limit_A=1.0, f_band_Hz=(16.0, 26.0))
    assert grid["efficiency"].shape == (50, 50) and grid["feasible"].shape == (50, 50)
    one = _resonant(n[17, 0], k[0, 33], current_limit_A=1.0, f_band_Hz=(16.0, 26.0))
    assert grid["efficiency"][17, 33] == pytest.approx(float(one["efficiency"]))
    assert bool(grid["feasible"][17, 33]) == bool(one["feasible"])


# ------------------------------------------------------------------------ stages end to end
def _param_file(path, group, load_type, J_L, B_l, C_D, geometry=None):
    constants = {"K_s": K_S, "N": N, "K_t": K_T, "R": R, "J_L": J_L, "rho": 1.225, "load_type": load_type}
    constants.update(geometry or {})
    d = {"schema_version": 1, "model": "driveline", "form": "quadratic-damping", "group": group,
         "parameters": {"J_s": parameter_entry(J_L + J0, "kg m^2"), "B_l": parameter_entry(B_l, "N m s/rad"),
                        "C_D": parameter_entry(C_D, "-", vary=C_D > 0),
                        "f0_Hz": parameter_entry(float(dl.natural_frequency(K_S, J_L + J0)), "Hz", derived=True)},
         "constants": {k: constant_entry(v, "-") for k, v in constants.items()},
         "statistics": {"n_points": 1, "rmse": 0.0, "aic": None, "bic": None, "nfev": 1, "success": True},
         "correlation": {}, "flags": [], "comparison": [], "runs": [], "provenance": {}}
    write_param_file(d, path)
    return str(path)


@pytest.fixture
def config():
    cfg = yaml.safe_load((REPO / "config" / "driveline.yaml").read_text())
    cfg["allow_failed_fits"] = False
    return cfg


def test_analysis_stages_write_tables_figures_and_conclusions(tmp_path, config):
    from fwav_ident.pipeline import driveline as pdl

    geo = {"R_w": 0.0633, "c_mean": 0.020, "r3_hat": 0.57, "n_wings": 2}
    wing = _param_file(tmp_path / "w4.json", "example-wing4", "wing_1dof", 3.64e-7, 6e-6, 3.4, geo)
    beam = _param_file(tmp_path / "b1.json", "example-beam1", "inertia_beam", 2.82e-7, 5e-6, 0.0)
    out = {k: str(tmp_path / k) for k in ("curves.csv", "ext.csv", "p.png", "e.png", "tq.csv", "tq.json",
                                          "tq.png", "g.csv", "s.csv", "grid.csv", "sens.json", "g.png",
                                          "s.png", "grid.png", "summary.csv", "concl.csv")}
    pdl.power_efficiency([wing, beam], out["curves.csv"], out["ext.csv"], out["p.png"], out["e.png"], config)
    ext = pd.read_csv(out["ext.csv"])
    assert set(ext["load"]) == {"example-wing4"}           # beams have no wing velocity
    assert ext["min_power_rel_dev"].abs().max() < 1e-3
    pdl.torque_contributions(wing, out["tq.csv"], out["tq.json"], out["tq.png"], config)
    summary = pdl.sensitivity(wing, out["g.csv"], out["s.csv"], out["grid.csv"], out["sens.json"],
                              out["g.png"], out["s.png"], out["grid.png"], config)
    assert summary["grid_points"] == 2500
    assert set(summary["readings"]) == {"g_mm2", "g_cm2"}
    assert summary["readings"]["g_mm2"]["consistent_with_reference_N"]
    assert not summary["readings"]["g_cm2"]["consistent_with_reference_N"]
    pd.DataFrame([{"load": "example-wing4", "load_type": "wing_1dof", "f0_Hz": 19.81, "f_peak_Hz": 18.6,
                   "f_peak_predicted_Hz": 19.2}]).to_csv(out["summary.csv"], index=False)
    concl = driveline_conclusions(out["ext.csv"], out["summary.csv"], out["tq.json"], out["sens.json"],
                                  out["concl.csv"], config)
    assert list(concl.columns[:4]) == ["claim", "paper", "ours", "agrees"]
    assert set(concl["agrees"]) <= {"yes", "no", "partly", "n/a"}
    first = concl.set_index("claim")["agrees"]
    assert first["minimum input power at the natural frequency (constant wing velocity)"] == "yes"
    assert any("other rotor-inertia reading" in c for c in concl["claim"])
    for name in ("p.png", "e.png", "tq.png", "g.png", "s.png", "grid.png"):
        assert (tmp_path / name).stat().st_size > 1000


def test_frequency_response_stage_from_an_ingested_sweep(tmp_path, config):
    from fwav_ident.pipeline import driveline as pdl
    from fwav_ident.pipeline.fit import fit_group
    from fwav_ident.pipeline.ingest import ingest_log
    from fwav_ident.synth import driveline as synth

    spec = replace(synth.EXAMPLES[0], frequencies_Hz=tuple(np.arange(16.0, 26.01, 1.0)), dwell_s=2.0)
    csv = synth.write_sweep(tmp_path / "raw", spec, seed=3)
    res = tmp_path / "results"
    qc = res / "qc" / "driveline_sweep" / f"{spec.stem}.json"
    table = res / "ingest" / "driveline_sweep" / f"{spec.stem}.parquet"
    rec = ingest_log(str(csv), "driveline_sweep", spec.stem, {}, str(table), str(qc))
    assert rec["status"] == "accepted", rec["problems"]
    params = res / "params" / "driveline" / "example-beam1.json"
    fit_group("driveline", "example-beam1", [str(qc)], [str(table)], {"fit": {"driveline": {}}}, str(params))
    pdl.frequency_response([str(params)], [str(qc)], [str(table)], str(tmp_path / "pts.csv"), str(tmp_path / "sum.csv"),
                           str(tmp_path / "fr.png"), config)
    pts = pd.read_csv(tmp_path / "pts.csv")
    assert len(pts) == len(spec.frequencies_Hz)
    np.testing.assert_allclose(pts["model_amplitude_rad"], pts["amplitude_rad"], rtol=0.02)
    s = pd.read_csv(tmp_path / "sum.csv").iloc[0]
    assert s["f0_Hz"] == pytest.approx(21.24, abs=0.05)
    assert s["f_peak_Hz"] < s["f0_Hz"]
    assert s["f_peak_Hz"] == pytest.approx(s["f_peak_predicted_Hz"], rel=1e-4)  # linear load: exact
