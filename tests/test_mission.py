"""Mission marching: <g(i)> not g(<i>), end times, Strouhal bounds, the direct evaluator.

These unit tests run on the cycle TEST DOUBLE (tests/vehicle_test_double.py); the fast path
against the direct path with the real aeroelastic cycle solver is in tests/test_tradespace.py,
tests/test_surrogate.py and tests/test_bandtable.py.
"""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.models import battery
from fwav_ident.simulation.cyclecache import DirectEvaluator, DirectPoints
from fwav_ident.simulation.mission import BatterySpec, MissionSettings, run_mission
from fwav_ident.simulation.trim import TrimBounds, TrimConstraints
from vehicle_test_double import fake_points, fake_solve_cycle, fake_solver

BOUNDS = TrimBounds((2.0, 0.1, 2.0, 0.15), (12.0, 0.9, 6.0, 0.45),
                    {"tail_angle_rad": 0.1, "mean_angle_rad": 0.0}, starts=(2, 3, 2),
                    airspeed_scan=8, n_starts=1)
# never rate-saturated in the test double above 5.8 V, so the current does not depend on voltage
BENCH = {"airspeed_m_s": 0.0, "body_angle_rad": 0.0, "tail_angle_rad": 0.0,
         "flap_frequency_Hz": 2.5, "amplitude_rad": 0.25, "mean_angle_rad": 0.0}
K2 = 2.0


def pack(Q_Ah=0.5, K2=K2):
    return BatterySpec(Q_Ah=Q_Ah, n_s=2, K1=0.06, K2=K2, tau_b=30.0, r0=0.03)


def test_polarisation_driven_by_mean_rate_term_not_rate_of_mean():
    """With a rippling current and K2 = 2, <g(i)> = g(<i>)*(1 + ripple**2/2): one step shows which."""
    p = pack()
    ripple = 0.8
    res = run_mission(DirectEvaluator(fake_solver(K2, ripple=ripple)), p,
                      None, TrimConstraints("max_lift", 0.0),
                      MissionSettings(dt_s=5.0, max_time_s=5.0, bench=True), bench_point=BENCH)
    h = res.history
    i0 = h["mean_current_A"][0]
    a = np.exp(-h["t_s"][1] / p.tau_b)  # the first step (adaptive: up to dt_s)
    g_of_mean = float(battery.rate_term(i0, p.Q_Ah, p.K1, p.K2))
    g_mean_expected = g_of_mean * (1 + ripple**2 / 2)
    assert h["rate_term_mean_V"][0] == pytest.approx(g_mean_expected, rel=1e-3)
    assert h["v_p_V"][1] == pytest.approx((1 - a) * g_mean_expected, rel=1e-3)
    assert abs(h["v_p_V"][1] - (1 - a) * g_of_mean) > 0.2 * (1 - a) * g_of_mean


def test_ripple_shortens_bench_discharge_at_same_mean_current():
    """A consequence of <g(i)>: the same mean current with ripple reaches the cutoff earlier."""
    s = MissionSettings(dt_s=2.0, max_time_s=5000.0, bench=True)
    args = (pack(), None, TrimConstraints("max_lift", 0.0), s)
    smooth = run_mission(DirectEvaluator(fake_solver(K2, ripple=0.0)), *args, bench_point=BENCH)
    rippled = run_mission(DirectEvaluator(fake_solver(K2, ripple=0.8)), *args, bench_point=BENCH)
    assert smooth.end_reason == rippled.end_reason == "voltage_cutoff"
    assert smooth.history["mean_current_A"][0] == pytest.approx(
        rippled.history["mean_current_A"][0], rel=1e-9)
    # polarisation settled (t >> tau_b): the pack voltage sits lower by n_s*(<g>_rippled - g_smooth)
    def at(res, name, t=200.0):  # the steps are adaptive: both histories read at t = 200 s
        return float(np.interp(t, res.history["t_s"], res.history[name]))

    v_s, v_r = at(smooth, "voltage_V"), at(rippled, "voltage_V")
    g_s, g_r = at(smooth, "rate_term_mean_V"), at(rippled, "rate_term_mean_V")
    assert g_r == pytest.approx(g_s * (1 + 0.8**2 / 2), rel=0.02)
    assert v_s - v_r == pytest.approx(2 * (g_r - g_s), rel=0.05)
    assert rippled.discharge_time_s < smooth.discharge_time_s - 4.0
    assert np.isnan(smooth.endurance_s)


def _mission(weight_N, objective="max_lift", Q_Ah=0.2, max_time_s=4000.0, verify=None):
    return run_mission(fake_points, pack(Q_Ah, K2=1.3), BOUNDS,
                       TrimConstraints(objective, weight_N),
                       MissionSettings(dt_s=8.0, max_time_s=max_time_s), verify=verify)


def test_cutoff_and_feasibility_end_times_distinguished():
    # light vehicle: flies to the voltage cutoff, both end times equal
    light = _mission(1.0, Q_Ah=0.3)
    assert light.end_reason == "voltage_cutoff"
    assert light.endurance_s == light.discharge_time_s
    # heavier: bandwidth loss ends the flight before the cutoff
    assert np.isnan(light.first_grounded_s)
    heavy = _mission(3.0, Q_Ah=0.3)
    assert heavy.end_reason == "voltage_cutoff"
    assert 0 < heavy.endurance_s < heavy.discharge_time_s - 10.0
    fly = np.asarray(heavy.history["flying"])
    t = np.asarray(heavy.history["t_s"])
    assert fly[t < heavy.endurance_s].all() and not fly[t >= heavy.endurance_s].any()
    assert heavy.first_grounded_s == heavy.endurance_s
    # far too heavy: never flies, still discharges
    never = _mission(50.0, Q_Ah=0.3)
    assert never.endurance_s == 0.0 and np.isfinite(never.discharge_time_s)


def test_strouhal_bounds_hold_whenever_flying():
    for objective in ("max_lift", "endurance"):
        res = _mission(3.0, objective, Q_Ah=0.5, max_time_s=200.0)
        st = np.asarray(res.history["strouhal"])[np.asarray(res.history["flying"])]
        assert st.size > 5
        assert st.min() >= 0.3 - 1e-6 and st.max() <= 0.4 + 1e-6


def test_direct_evaluator_solves_each_point_once_per_voltage():
    calls = []
    ev = DirectEvaluator(fake_solver(1.3, calls=calls))
    point = {"airspeed_m_s": 5.0, "body_angle_rad": 0.3, "tail_angle_rad": 0.1,
             "flap_frequency_Hz": 4.0, "amplitude_rad": 0.3, "mean_angle_rad": 0.0}
    a = ev("k", point, 7.5)
    assert ev("k", point, 7.5) is a and ev.n_solves == 1
    ev("k", point, 7.4)
    ev("k", point, 7.5)
    assert ev.n_solves == 3 and [v for _, v in calls] == [7.5, 7.4, 7.5]


def test_direct_points_equal_the_vectorised_test_double():
    pts = DirectPoints(lambda p, v: fake_solve_cycle(voltage_V=v, **p), 1.3, BOUNDS.fixed)
    X = np.array([[5.0, 0.3, 4.0, 0.3], [7.0, 0.5, 5.5, 0.45], [3.0, 0.2, 2.0, 0.2]])
    a, b = pts(X, 7.1), fake_points(X, 7.1)
    for k in ("lift_N", "thrust_N", "drag_N", "strouhal", "achieved_amplitude_rad"):
        assert a[k] == pytest.approx(b[k], rel=1e-12), k
    assert list(a["ok"]) == list(b["ok"]) and pts.n_solves == 3
    pts(X[:1], 7.1)
    assert pts.n_solves == 3


def test_history_lists_status_and_active_constraints_and_verification():
    def verify(point, v):
        from fwav_ident.simulation.cyclecache import averages_from_result
        return averages_from_result(fake_solve_cycle(voltage_V=v, **point), 1.3)

    res = _mission(3.0, Q_Ah=0.3, max_time_s=80.0, verify=verify)
    h = res.history
    assert set(h["status"]) <= {"ok", "below_weight", "no_steady_flight", "strouhal_infeasible"}
    assert all("steady_flight" in a for a, s in zip(h["active"], h["status"], strict=True)
               if s == "ok")
    checked = np.asarray(h["verified"])
    assert checked[0] and 0 < checked.sum() <= len(checked)
    # the surrogate here IS the closed form: verification differences are round-off
    assert np.nanmax(np.abs(h["verify_lift_rel"])) < 1e-9


def test_a_vehicle_too_heavy_at_full_charge_never_flies_later():
    """Invariant (b) on the test double."""
    full = _mission(3.0, Q_Ah=0.3, max_time_s=8.0)
    w = full.history["lift_N"][0] + 0.05       # just more than the full-charge best lift
    res = _mission(w, Q_Ah=0.3)
    assert not any(res.history["flying"]) and res.endurance_s == 0.0
