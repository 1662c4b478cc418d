"""Known-answer fits of the wing's torsion-gk parameters (fitting/wing.py)."""

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from fwav_ident.fitting.wing import fit_wing
from fwav_ident.models.cycle import cycle_options_from_config
from fwav_ident.signal.dwells import dwell_records
from fwav_ident.synth import wing_bench as wb
from fwav_ident.vehicle_config import wing_from_config

ROOT = Path(__file__).resolve().parents[1]
CFG = yaml.safe_load((ROOT / "config" / "vehicle.yaml").read_text())
#: Reduced, fast design: generator 12 strips x 64 steps, fit 8 x 32 (the shipped design uses
#: 32 x 256 against 16 x 64).
TRUTH_COARSE = {"n_strips": 12, "n_steps": 64}
FIT_COARSE = {"n_strips": 8, "n_steps": 32, "profile_points": 3}


def _records(name, airspeeds, dwells, seed):
    truth = wb.wing_truth(name, CFG)
    wing = wb.truth_wing(name, CFG, truth)
    opt = wb.truth_options(CFG, truth, **TRUTH_COARSE)
    recs = []
    for i, u in enumerate(airspeeds):
        df = wb.bench_log(wing, opt, u, np.random.default_rng(seed + i), dwells=dwells)
        recs += dwell_records(df, airspeed_m_s=u, mount_angle_rad=wb.MOUNT_ANGLE_RAD,
                              source=f"{name}_{u:g}")
    return truth, recs


@pytest.fixture(scope="module")
def reduced():
    return _records("B", (0.0, 4.0, 7.0), [(3.5, 0.45), (5.0, 0.35)], seed=11)


def test_reduced_design_recovers_gj_and_gk_k2_without_flag(reduced, capsys):
    truth, recs = reduced
    wing = wing_from_config("B", CFG)       # starts from config: GJ 0.05, gk_k2 1.0
    capsys.readouterr()
    out = fit_wing(recs, wing, cycle_options_from_config(CFG), options=FIT_COARSE)
    # one-line progress in the job's log: start, then the last step with elapsed time (fit,
    # 2 cost profiles, predictions: no coarse stage, this fit's cycle is coarser than it)
    lines = [ln for ln in capsys.readouterr().err.splitlines() if ln.startswith("fit wing B")]
    assert lines[0].startswith("fit wing B (") and ": 0/4 steps done, elapsed" in lines[0]
    assert ": 4/4 steps done, elapsed" in lines[-1] and lines[-1].endswith("(predictions)")
    p = out["parameters"]
    assert p["GJ_Nm2"]["value"] == pytest.approx(truth["GJ_Nm2"], rel=0.05)
    assert p["gk_k2"]["value"] == pytest.approx(truth["gk_k2"], rel=0.15)
    assert p["EI_Nm2"]["vary"] is False
    assert not [f for f in out["flags"] if f["code"] == "flat_profile"]
    roles = {r["role"] for r in out["dwells"]}
    assert roles == {"calibration", "prediction"}
    assert sum(r["role"] == "prediction" for r in out["dwells"]) == 2   # still-air dwells
    assert out["model"] == "wing" and out["form"] == "torsion-gk"
    for name in ("GJ_Nm2", "gk_k2"):
        prof = out["profiles"][name]
        assert len(prof["values"]) == 3 and min(prof["rise_low"], prof["rise_high"]) > 3.84


def test_attached_flow_design_flags_gk_k2_and_holds_it_at_config(monkeypatch):
    # small strokes at zero mount angle in a fast stream never separate the flow, so the GK
    # lag of the separation point cannot matter: its cost profile is flat
    monkeypatch.setattr(wb, "MOUNT_ANGLE_RAD", 0.0)
    _, recs = _records("B", (7.0,), [(3.0, 0.1), (4.0, 0.12)], seed=12)
    out = fit_wing(recs, wing_from_config("B", CFG), cycle_options_from_config(CFG),
                   options=FIT_COARSE)
    flat = {f["parameter"] for f in out["flags"] if f["code"] == "flat_profile"}
    assert flat == {"gk_k2"}
    assert out["parameters"]["gk_k2"]["vary"] is False
    assert out["parameters"]["gk_k2"]["value"] == pytest.approx(1.0)     # config value
    assert max(abs(x) for x in out["profiles"]["gk_k2"]["delta_chi2_scaled"]) < 1.0


@pytest.mark.slow
def test_still_air_only_design_still_bounds_gk_k2_in_this_model(reduced):
    # Finding, not a wish: in still air the strips see the flapping velocity, the flow
    # separates and reattaches around every stroke reversal, and tau2 = gk_k2 c / V_e with the
    # local speed V_e, so the still-air dwells alone bound gk_k2 (no flat profile).
    truth, recs = reduced
    still = [r for r in recs if r.still_air]
    out = fit_wing(still, wing_from_config("B", CFG), cycle_options_from_config(CFG),
                   options=FIT_COARSE)
    assert any(f["code"] == "still_air_only" for f in out["flags"])
    assert not [f for f in out["flags"] if f["code"] == "flat_profile"]
    prof = out["profiles"]["gk_k2"]
    assert min(prof["rise_low"], prof["rise_high"]) > 3.84
    # the value itself is not asserted: still-air cycles converge slowly and the optimum moves
    # with the solver's start (2.1 and 2.5 against the true 2.5 in two runs)
    assert 0.5 * truth["gk_k2"] < out["parameters"]["gk_k2"]["value"] < 2 * truth["gk_k2"]


def _read_shipped(path):
    """Canonical table of a shipped wing-bench log via its sidecar's column mapping."""
    side = yaml.safe_load(path.with_suffix(".yaml").read_text())
    cols = side["columns"]
    raw = pd.read_csv(path, comment="#")
    scale = {k: float(v.get("scale", 1.0)) for k, v in cols.items()}
    ang = raw[cols["angle"]["name"]].to_numpy(float)
    ang = np.deg2rad(ang) if cols["angle"]["unit"] == "deg" else ang
    table = pd.DataFrame({"time_s": raw[cols["time"]["name"]],
                          "lift_N": scale["lift"] * raw[cols["lift"]["name"]],
                          "thrust_N": scale["thrust"] * raw[cols["thrust"]["name"]],
                          "angle_rad": ang})
    return side, table


@pytest.mark.slow
def test_shipped_bench_logs_of_wing_c_recover_the_truth():
    logs = sorted((ROOT / "raw_data" / "wing_bench").glob("wingC_*.csv"))
    assert len(logs) == 4
    recs, truth = [], None
    for p in logs:
        side, table = _read_shipped(p)
        truth = side["synthetic"]["truth"]["wing"]
        recs += dwell_records(table, airspeed_m_s=side["stand"]["airspeed_m_s"],
                              mount_angle_rad=side["stand"]["mount_angle_rad"], source=p.name)
    assert len(recs) == 24
    out = fit_wing(recs, wing_from_config("C", CFG), cycle_options_from_config(CFG))
    p = out["parameters"]
    assert p["GJ_Nm2"]["value"] == pytest.approx(truth["GJ_Nm2"], rel=0.05)
    assert p["gk_k2"]["value"] == pytest.approx(truth["gk_k2"], rel=0.15)
    assert not [f for f in out["flags"] if f["code"] == "flat_profile"]
