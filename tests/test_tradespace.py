"""Integration tests of the vehicle model with the real aeroelastic cycle solver.

Parameters are the synthetic lab's known servo, geartrain and battery values (the fits recover
them); wings, body and solver options come from config/vehicle.yaml, the mission settings from
config/mission.yaml with the reduced trim box and surrogate grid (tests/conftest.py).
"""

from __future__ import annotations

import copy

import numpy as np
import pandas as pd
import pytest
import yaml

from conftest import REPO
from dense_search import dense_search
from fwav_ident.models.battery_mass import battery_mass
from fwav_ident.simulation import tradespace
from fwav_ident.simulation.mission import run_mission
from fwav_ident.simulation.trim import trim
from fwav_ident.simulation.trimtable import CurveTrimmer
from fwav_ident.validation import published

# one xdist worker runs this module (make test: --dist loadgroup), so its module-scoped
# fixtures are built once per session, not once per worker
pytestmark = pytest.mark.xdist_group("tradespace")


def load_yaml(name):
    return yaml.safe_load((REPO / "config" / name).read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def ctx(vehicle_ctx):
    return vehicle_ctx


def test_configs_validate_against_schema():
    from fwav_ident.pipeline.config import _errors, load_schema

    cfg = load_yaml("mission.yaml")
    assert _errors(cfg, load_schema("config_mission.json"), "mission") == []
    bad = copy.deepcopy(cfg)
    bad["mission"]["tradespace"]["objective"] = ["max_lift"]
    assert any("objective" in e for e in _errors(bad, load_schema("config_mission.json"), "m"))
    bad = copy.deepcopy(cfg)
    bad["mission"]["trim"]["airspeed_m_s"] = {"lo": 3.0, "hi": 12.0, "coarse": 5}
    assert any("coarse" in e for e in _errors(bad, load_schema("config_mission.json"), "m"))


@pytest.fixture(scope="module")
def table_c(ctx):
    # the within-bandwidth surrogate reads only each node's reference cycle and V_sat (the
    # voltage nodes of a full fill below V_sat are never read: 228 s of set-up against 9 s)
    assert tradespace.within_bandwidth(ctx)
    return tradespace.build_table(ctx, "C")


@pytest.fixture(scope="module")
def surrogate_c(ctx, table_c):
    return tradespace.surrogate(ctx, table_c)


@pytest.fixture(scope="module")
def records(ctx, surrogate_c):
    """The fast path of the workflow: the wing's trim curves, then truncated missions on them."""
    return tradespace.wing_cases(ctx, "C", surrogate_c, [600, 1400], ["max_lift", "endurance"],
                                 max_time_s=120.0)


@pytest.fixture(scope="module")
def lift_curve(ctx, surrogate_c):
    volts, curves = tradespace.wing_curves(ctx, "C", surrogate_c, [], ["max_lift"])
    return volts, curves[("max_lift", None)]


def test_reduced_tradespace_respects_strouhal_bounds_and_steady_flight(records):
    flew = 0
    for r in records:
        h = r["history"]
        fly = np.asarray(h["flying"], dtype=bool)
        st = np.asarray(h["strouhal"], dtype=float)[fly]
        net = np.abs(np.asarray(h["thrust_N"]) - np.asarray(h["drag_N"]))[fly]
        flew += fly.sum()
        assert np.all((st >= 0.3 - 1e-6) & (st <= 0.4 + 1e-6)), (r["capacity_mAh"], r["objective"])
        assert np.all(net <= 1e-3)
        assert 0 <= r["endurance_s"] <= r["discharge_time_s"] or not np.isfinite(
            r["discharge_time_s"])
        assert r["n_verified"] >= 1
    assert flew > 0, "no case flew at all: the Strouhal check would be vacuous"
    df = tradespace.collect(records)
    assert list(df.columns) == list(tradespace.TRADESPACE_COLUMNS)
    assert len(df) == 4 and set(df["objective"]) == {"max_lift", "endurance"}
    t2 = tradespace.table2(records)
    assert set(t2["wing"]) == {"C"}


def test_invariant_best_lift_never_increases_as_the_voltage_falls(lift_curve):
    """Invariant (a) on the reduced box: the best lift of a fixed box at falling voltage (the
    wing's max_lift curve, every node a continuous trim), tolerance 0.5 %."""
    volts, res = lift_curve
    lifts = np.array([r.averages.lift_N for r in res])
    assert len(volts) >= 40 and all(r.status in ("ok", "below_weight") for r in res[:10])
    worst = np.max(lifts[1:] / lifts[:-1] - 1)
    assert worst <= 0.005, (worst, lifts)
    assert lifts[-1] < lifts[0]


def test_invariant_too_heavy_at_full_charge_never_flies_later(records):
    """Invariant (b) over the reduced cases."""
    for r in records:
        fly = np.asarray(r["history"]["flying"], dtype=bool)
        if not fly[0]:
            assert not fly.any(), (r["capacity_mAh"], r["objective"])


def test_invariant_weight_just_above_the_full_charge_best_never_flies(ctx, lift_curve):
    """Invariant (b) for a weight 0.01 N above the best lift at the loaded full-charge voltage
    (the case that failed with a trim re-solved from scratch at every step: a 0.41 % rise of the
    best lift from 8.40 V to 8.10 V, docs/decisions.md)."""
    volts, res = lift_curve
    pack = ctx.pack(600)
    probe = CurveTrimmer(volts, res, ctx.constraints("max_lift", 0.0))
    v0 = pack.voltage(1.0, 0.0, probe(pack.voltage(1.0, 0.0, 0.0)).averages.mean_current_A)
    c = ctx.constraints("max_lift", probe(v0).averages.lift_N + 0.01)
    out = run_mission(None, pack, ctx.bounds, c, ctx.settings(max_time_s=400.0),
                      trimmer=CurveTrimmer(volts, res, c))
    assert out.n_steps > 50 and not any(out.history["flying"])


def test_invariant_no_lift_jump_without_a_change_of_active_constraints(records):
    """Invariant (c): a step-to-step change of the trimmed lift above 1 % only where the active
    constraints (or the trim status) change."""
    n_change = 0
    for r in records:
        h = r["history"]
        lift = np.asarray(h["lift_N"], dtype=float)
        jump = np.abs(np.diff(lift)) / np.abs(lift[:-1])
        key = [f"{s}|{a}" for s, a in zip(h["status"], h["active"], strict=True)]
        for k in np.flatnonzero(jump > 0.01):
            assert key[k] != key[k + 1], (r["capacity_mAh"], r["objective"], h["t_s"][k], key[k])
            n_change += 1
    assert len(records) == 4


@pytest.mark.parametrize("objective", ["max_lift", "endurance"])
def test_invariant_continuous_trim_no_worse_than_a_dense_search(ctx, surrogate_c, objective):
    """Invariant (d) on the surrogate (what the fast path's trim uses): 20 points per variable in
    (body angle, f, A), the airspeed solved for T = D at each, at 5 states (voltage, weight)."""
    states = [(8.3, 3.0), (7.8, 3.2), (7.3, 3.1), (6.9, 3.0), (6.6, 2.9)]
    for v, w in states:
        c = ctx.constraints(objective, w)
        r = trim(surrogate_c, ctx.bounds, c, v, K2=ctx.K2)
        best = dense_search(surrogate_c, ctx.bounds, c, v)
        if objective == "max_lift":
            assert r.averages.lift_N - w >= best - 0.005, (v, w, r.averages.lift_N - w, best)
        elif np.isfinite(best):
            assert r.flying and r.averages.mean_power_W <= best * 1.005, (v, w)


@pytest.mark.parametrize("method", ["linear", "cubic"])
def test_surrogate_jacobian_is_the_derivative_of_its_values(ctx, table_c, method):
    """The exact derivatives the fast path's trim uses (``Surrogate.jacobian``): its values are
    the surrogate's, its derivatives central differences of them at 30 random points inside the
    box, at a voltage where the bandwidth margin varies."""
    from fwav_ident.simulation.surrogate import Surrogate

    sur = Surrogate(table_c, ctx.grid, ctx.servo, ctx.min_ratio, method, within_bandwidth=True)
    X = ctx.bounds.unscale(np.random.default_rng(7).uniform(0.02, 0.98, (30, 4)))
    v = 7.4
    vals, grad = sur.jacobian(X, v)
    plain = sur(X, v)
    for k in plain:
        np.testing.assert_allclose(vals[k], plain[k], rtol=1e-12, atol=1e-12)
    span = np.asarray(ctx.bounds.hi) - np.asarray(ctx.bounds.lo)
    names = ("lift_N", "thrust_N", "mean_power_W", "strouhal", "bandwidth_margin", "margin")
    for d in range(4):
        h = 1e-6 * span[d]
        up, dn = X.copy(), X.copy()
        up[:, d] += h
        dn[:, d] -= h
        a, b = sur(up, v), sur(dn, v)
        for k in names:
            fd = (a[k] - b[k]) / (2 * h)
            # relative to the largest slope, with a floor for a field that hardly varies along
            # the axis (the differences' round-off, ~1e-10)
            tol = 1e-5 * np.max(np.abs(fd)) + 1e-6 * np.max(np.abs(plain[k])) / span[d]
            err = np.abs(grad[k][:, d] - fd)
            # a point whose stencil straddles a kink (cell face, the margin's min) may differ
            assert np.median(err) <= tol and np.mean(err <= tol) >= 0.9, (k, d, err.max(), tol)


@pytest.fixture(scope="module")
def surrogate_shipped(ctx):
    """Wing C's surrogate with the shipped method and node counts (config/mission.yaml) over the
    reduced box: the fast path as the workflow runs it (the tests' reduced grid, linear with two
    body-angle nodes, is a cheap stand-in whose steady-flight error is not the fast path's)."""
    import dataclasses

    shipped = load_yaml("mission.yaml")["mission"]["surrogate"]
    keys = ("nodes", "method", "airspeed_axis", "strouhal_domain", "frequency_power")
    sur = {**ctx.mission["surrogate"], **{k: copy.deepcopy(shipped[k]) for k in keys if k in shipped}}
    c = dataclasses.replace(ctx, mission={**ctx.mission, "surrogate": sur})
    return tradespace.surrogate(c, tradespace.build_table(c, "C"), "C")


@pytest.mark.parametrize("method,power", [("linear", 1.0), ("cubic", 1.0), ("cubic", 0.5),
                                          ("linear", 0.0)])
def test_strouhal_axis_jacobian_is_the_derivative_of_its_values(ctx, method, power):
    """On the commanded-Strouhal axis (chain rule from ``(U, f, A)`` to ``St_c``, normalised
    fields) and frequency nodes uniform in ``f^power`` (chain rule from ``f``): the derivatives
    are central differences of the values, inside the domain and up to a cell outside it (where
    the margin's domain term brings a trim's iterate back), and a node is reproduced exactly."""
    import dataclasses

    from fwav_ident.simulation.surrogate import Surrogate

    m = copy.deepcopy(dict(ctx.mission))
    m["surrogate"].update({"airspeed_axis": "strouhal", "strouhal_domain": [0.28, 0.42],
                           "nodes": {"strouhal": 4, "body_angle_rad": 2, "flap_frequency_Hz": 3,
                                     "amplitude_rad": 2}, "frequency_power": power})
    c = dataclasses.replace(ctx, mission=m)
    grid = c.wing_grid("C")
    table = tradespace.build_table(c, "C")
    sur = Surrogate(table, grid, c.servo, c.min_ratio, method, within_bandwidth=True)
    v = 8.3
    key = grid.keys[37]
    x = np.array([[grid.point(key)[n] for n in ("airspeed_m_s", "body_angle_rad",
                                                   "flap_frequency_Hz", "amplitude_rad")]])
    a = table(key, grid.point(key), v)
    assert sur(x, v)["lift_N"][0] == pytest.approx(a.lift_N, rel=1e-9)
    assert sur(x, v)["mean_current_A"][0] == pytest.approx(a.mean_current_A, rel=1e-9)
    rng = np.random.default_rng(11)
    Z = rng.uniform(0.05, 0.95, (40, 4))
    Z[:, 0] = rng.uniform(0.23, 0.47, 40)       # St_c, a cell beyond each end of the domain
    X = ctx.bounds.unscale(Z)
    X[:, 0] = X[:, 2] * grid.excursion_m * np.sin(X[:, 3]) / Z[:, 0]
    vals, grad = sur.jacobian(X, v)
    outside = (Z[:, 0] < 0.28) | (Z[:, 0] > 0.42)
    assert outside.any() and not vals["ok"][outside].any()
    assert np.all(vals["margin"][outside] < 0)
    for d in range(4):
        h = 1e-6 * abs(X[:, d]).max()
        up, dn = X.copy(), X.copy()
        up[:, d] += h
        dn[:, d] -= h
        p, q = sur(up, v), sur(dn, v)
        for k in ("lift_N", "thrust_N", "drag_N", "mean_current_A", "strouhal", "margin"):
            fd = (p[k] - q[k]) / (2 * h)
            tol = 1e-5 * np.max(np.abs(fd)) + 1e-6 * np.max(np.abs(vals[k])) / abs(X[:, d]).max()
            err = np.abs(grad[k][:, d] - fd)
            assert np.median(err) <= tol and np.mean(err <= tol) >= 0.9, (k, d, err.max(), tol)


@pytest.mark.slow
def test_fast_trim_matches_direct_trim(ctx, surrogate_shipped):
    """The trim on the shipped surrogate against the same trim on direct solves, full charge and
    a saturated voltage: the same flying status, objective within 1 % (max_lift: lift;
    endurance: power)."""
    direct = tradespace.direct_points(ctx, "C")
    W = ctx.weight_N("C", 850)
    for v in (8.3, 6.9):
        for obj, name in (("max_lift", "lift_N"), ("endurance", "mean_power_W")):
            c = ctx.constraints(obj, W)
            f = trim(surrogate_shipped, ctx.bounds, c, v, K2=ctx.K2)
            d = trim(direct, ctx.bounds, c, v, K2=ctx.K2)
            assert f.flying == d.flying, (v, obj, f.status, d.status)
            assert getattr(f.averages, name) == pytest.approx(getattr(d.averages, name),
                                                              rel=0.01), (v, obj)


def test_reduced_surrogate_steady_flight_error_is_the_body_angle_interpolation(ctx, surrogate_c):
    """Why the reduced grid's surrogate is not compared with the direct trim: at the direct
    within-bandwidth max-lift trim of wing C at 8.3 V (direct T - D = 0) its linear interpolant,
    with only the two body-angle nodes 0.2 and 0.5 rad, puts T - D more than 0.1 N low; the
    airspeed, frequency and amplitude axes account for less than 0.01 N of it."""
    x = np.array([8.709, 0.39483, 5.76571, 0.436])
    direct = tradespace.direct_points(ctx, "C")
    d, s = direct(x, 8.3), surrogate_c(x, 8.3)
    assert abs(d["thrust_N"][0] - d["drag_N"][0]) < 0.01
    assert s["thrust_N"][0] - s["drag_N"][0] < -0.1
    X = np.array([[x[0], b, *x[2:]] for b in (0.2, 0.5)])
    g = direct(X, 8.3)
    w = (x[1] - 0.2) / 0.3
    lin = (1 - w) * (g["thrust_N"][0] - g["drag_N"][0]) + w * (g["thrust_N"][1] - g["drag_N"][1])
    assert lin < -0.1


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


@pytest.mark.slow
def test_reduced_run_sensitivity_fills_the_mechanism_of_every_row_beyond_ten_percent(
        ctx, surrogate_c, records):
    """The shipped sensitivity on the reduced run (wing C, reduced table, two capacities, one
    value per parameter): every comparison row beyond 10 % gets a mechanism, and the swept rows
    name parameters with the sweep's own numbers."""
    import dataclasses

    from fwav_ident.validation import sensitivity

    mission = {**ctx.mission, "tradespace": {**ctx.mission["tradespace"],
                                             "capacities_mAh": [600, 1400]}}
    small = dataclasses.replace(ctx, mission=mission)
    settings = {**ctx.mission["sensitivity"], "curve_step_V": 0.3,
                "strouhal_targets": {"lo": 0.28, "hi": 0.36, "n": 3},
                "dropoff_capacities_mAh": [],
                "sweeps": {"battery_k_m": [0.5], "frame_weight": [1.2], "strouhal_floor": [0.32],
                           "GJ": [0.5], "gk_k2": [3.0]}}
    ts = tradespace.collect(records)
    paper = {published.KEYS[k]: v for k, v in published.PAPER.items()}
    sens = sensitivity.published_sensitivity(small, {"C": surrogate_c}, ts, settings, paper,
                                             published.KEYS)
    assert list(sens.columns) == list(sensitivity.SENSITIVITY_COLUMNS)
    assert set(sens["parameter"]) == {"battery_k_m", "frame_weight", "strouhal_floor", "GJ",
                                      "gk_k2"}
    net = sens[(sens["quantity"] == "wing C max net lift") & (sens["parameter"] == "frame_weight")]
    # a heavier frame takes its extra weight off the net lift, one for one (same trims)
    b, heavy = net[net["is_baseline"]]["ours"].iloc[0], net[~net["is_baseline"]]["ours"].iloc[0]
    frame = float(ctx.vehicle["body"]["baseline_weight_N"]) - 2 * 9.80665 * ctx.wing("C").mass_kg
    assert heavy == pytest.approx(b - 0.2 * frame, abs=1e-6)
    sweep = pd.DataFrame({"strouhal": [0.3], "lift_N": [float(
        sens[(sens["quantity"].str.startswith("wing C maximum lift")) & sens["is_baseline"]]
        ["ours"].iloc[0])], "weight_N": [3.0]})
    bending = [{"stiffness_factor": 1.0, "lift_N": 3.0}, {"stiffness_factor": 0.1, "lift_N": 3.0}]
    weights = {(r["wing"], r["capacity_mAh"]): r["weight_N"] for r in records}
    df = published.comparison(ts, sweep, bending, [], weights, sensitivity=sens)
    off = (df["ratio"] - 1).abs() > 0.10
    assert off.any()
    assert df.loc[off, "mechanism"].str.len().min() > 10
    assert (df.loc[off, "mechanism"] != "within 10 %").all()
    swept = df[off & df["quantity"].isin({q for _, q in published.KEYS.values()})
               & df["ours"].notna()]
    for _, r in swept.iterrows():
        if r["quantity"] in set(sens["quantity"]):
            assert "->" in r["mechanism"] or "unchanged" in r["mechanism"], r["quantity"]
