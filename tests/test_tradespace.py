"""Integration tests of the vehicle model with the real aeroelastic cycle solver.

Parameters are the synthetic lab's known servo, geartrain and battery values (the fits recover
them); wings, body and solver options come from config/vehicle.yaml, the mission settings from
config/mission.yaml with a reduced trim lattice so that the direct path runs in seconds.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import REPO
from fwav_ident.models.battery_mass import battery_mass
from fwav_ident.simulation import published, tradespace


def load_yaml(name):
    return yaml.safe_load((REPO / "config" / name).read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def ctx(vehicle_ctx):
    return vehicle_ctx


@pytest.fixture(scope="module")
def tables(ctx):
    return {w: tradespace.new_table(ctx, ctx.wing(w)) for w in ("B", "C", "D")}


def test_configs_validate_against_schema():
    from fwav_ident.pipeline.config import _errors, load_schema

    cfg = load_yaml("mission.yaml")
    assert _errors(cfg, load_schema("config_mission.json"), "mission") == []
    bad = copy.deepcopy(cfg)
    bad["mission"]["tradespace"]["objective"] = ["max_lift"]
    assert any("objective" in e for e in _errors(bad, load_schema("config_mission.json"), "m"))


@pytest.mark.parametrize("case", [("B", 600, "max_lift", 1.0), ("C", 900, "endurance", 1.0),
                                  pytest.param(("D", 1400, "max_lift", 0.25),
                                               marks=pytest.mark.slow)])
def test_fast_path_matches_direct_first_60_s(ctx, tables, case):
    """Fast (bandwidth table) vs direct (cycle in every step and trim), FD structure, first 60 s:
    lift, pack current and SOC agree within 2 % at every step. The third case starts at 25 %
    charge, where the servos saturate and the table interpolates between voltage nodes."""
    wing, q, objective, soc0 = case
    c = dataclasses.replace(ctx, mission={**ctx.mission, "initial_soc": soc0})
    assert c.cycle_options()["structure"] == "fd"
    direct = tradespace.run_case(c, wing, q, objective, max_time_s=60.0)
    fast = tradespace.run_case(c, wing, q, objective, evaluator=tables[wing], max_time_s=60.0)
    n = len(direct["history"]["t_s"])
    assert n == len(fast["history"]["t_s"]) >= 30
    for name in ("lift_N", "mean_current_A", "soc"):
        d, f = (np.asarray(r["history"][name], dtype=float) for r in (direct, fast))
        assert np.max(np.abs(f - d) / np.abs(d)) < 0.02, name
    assert direct["cycle_solves"] > 5 * fast["cycle_solves"]
    if soc0 < 1.0:
        v = np.asarray(fast["history"]["voltage_V"])
        assert any(v.max() < p.v_sat for p in tables[wing]._points.values()), \
            "no trim point saturated: the low-charge case would not test the saturated nodes"


def test_reduced_tradespace_respects_strouhal_bounds(ctx, tables):
    records = [tradespace.run_case(ctx, w, q, obj, evaluator=tables[w])
               for w in ("B", "C") for q in (600, 1400) for obj in ("max_lift", "endurance")]
    flew = 0
    for r in records:
        h = r["history"]
        fly = np.asarray(h["flying"], dtype=bool)
        st = np.asarray(h["strouhal"], dtype=float)[fly]
        flew += fly.sum()
        assert np.all((st >= 0.3) & (st <= 0.4)), (r["wing"], r["capacity_mAh"], r["objective"])
        assert np.isfinite(r["discharge_time_s"]) and 0 <= r["endurance_s"] <= r["discharge_time_s"]
        if fly.any():
            assert 0.3 <= r["strouhal_min"] <= r["strouhal_max"] <= 0.4
    assert flew > 0, "no case flew at all: the Strouhal check would be vacuous"
    df = tradespace.collect(records)
    assert list(df.columns) == list(tradespace.TRADESPACE_COLUMNS)
    assert len(df) == 8 and set(df["objective"]) == {"max_lift", "endurance"}
    t2 = tradespace.table2(records)
    assert set(t2["wing"]) == {"B", "C"}
    assert np.all((t2["strouhal"] >= 0.3) & (t2["strouhal"] <= 0.4) | t2["max_net_lift_N"].lt(0))


def test_weight_uses_battery_mass_law(ctx):
    w6, w14 = ctx.weight_N("C", 600), ctx.weight_N("C", 1400)
    assert w14 - w6 == pytest.approx(9.80665 * (battery_mass(1400) - battery_mass(600)), rel=1e-9)
    assert battery_mass(850) == pytest.approx(0.04875)
    with pytest.raises(ValueError, match="positive"):
        battery_mass(-1.0)


def test_published_table_has_the_predicted_items():
    caps = list(range(400, 1900, 100))
    rows = [{"wing": w, "capacity_mAh": q, "objective": o, "max_net_lift_N": 0.1 - abs(q - 1000) / 1e4,
             "discharge_time_s": q * 1.0, "endurance_s": q * 0.5, "strouhal_min": 0.3,
             "strouhal_max": 0.31} for w in "ABCD" for q in caps for o in ("max_lift", "endurance")]
    ts = pd.DataFrame(rows)
    sweep = pd.DataFrame({"strouhal": [0.3, 0.35], "lift_N": [3.3, 3.1], "weight_N": [3.0, 3.0]})
    bending = [{"stiffness_factor": 1.0, "lift_N": 3.2}, {"stiffness_factor": 0.1, "lift_N": 3.3}]
    bench = [{"capacity_mAh": q, "discharge_time_s": q * 1.04, "mean_current_A": 3.4} for q in (800, 850, 900)]
    weights = {(w, q): 3.0 + q / 1e4 for w in "ABCD" for q in caps}
    df = published.comparison(ts, sweep, bending, bench, weights)
    assert list(df.columns) == list(published.COLUMNS)
    assert {8, 9, 10, 11, 13, 18, 21, 23, 24} <= {i for i in df["item"] if isinstance(i, int)}
    row = df[df["quantity"] == "bench endurance, 850 mAh to 3.0 V/cell"].iloc[0]
    assert row["ours"] == pytest.approx(884.0) and row["ratio"] == pytest.approx(1.0)
    row = df[df["quantity"] == "wing B capacity of max net lift"].iloc[0]
    assert row["ours"] == 1000 and row["paper"] == 1300
    assert df["assumption"].str.len().min() > 10
    # a diverged (unconverged) bending cycle has no lift to compare
    bending[1]["converged"] = False
    again = published.comparison(ts, sweep, bending, bench, weights)
    soft = again[again["quantity"] == "wing C lift, section modulus / 10"].iloc[0]
    assert np.isnan(soft["ours"])


def test_identified_wing_parameters_reach_the_cycle(vehicle_ctx):
    """A wing's fitted GJ, EI and gk_k2 (results/params/wing/<wing>.json) replace its config
    values in the wing and in the cycle options; other wings keep theirs and are flagged."""
    import dataclasses

    fitted = {"C": {"GJ_Nm2": 0.123, "gk_k2": 2.5, "EI_Nm2": 0.4}}
    ctx = dataclasses.replace(vehicle_ctx, wing_params=fitted)
    c, a = ctx.wing("C"), ctx.wing("A")
    assert (c.GJ_Nm2, c.EI_root_Nm2) == (0.123, 0.4)
    assert a.GJ_Nm2 == vehicle_ctx.wing("A").GJ_Nm2
    assert ctx.wing("C", 0.1).EI_root_Nm2 == pytest.approx(0.04)
    assert ctx.cycle_options("C")["aero"]["gk_k2"] == 2.5
    assert ctx.cycle_options("A")["aero"]["gk_k2"] == vehicle_ctx.cycle_options()["aero"]["gk_k2"]
    assert ctx.wing_identified("C") and not ctx.wing_identified("A")
    assert "identified from its wing-bench logs" in published._twist(fitted)
    assert published._twist({}).startswith("wing_not_identified")
