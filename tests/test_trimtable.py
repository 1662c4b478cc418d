"""Trims tabulated over the voltage (simulation/trimtable.py): the curve, its interpolation and
missions on it against the trim re-solved at every step (cycle TEST DOUBLE,
tests/vehicle_test_double.py)."""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.simulation.mission import BatterySpec, MissionSettings, run_mission
from fwav_ident.simulation.trim import TrimBounds, TrimConstraints, trim
from fwav_ident.simulation.trimtable import CurveTrimmer, solve_curve, voltage_nodes
from vehicle_test_double import fake_points

BOUNDS = TrimBounds((2.0, 0.1, 2.0, 0.15), (12.0, 0.9, 8.0, 0.45),
                    {"tail_angle_rad": 0.1, "mean_angle_rad": 0.0}, starts=(2, 3, 2),
                    airspeed_scan=8, n_starts=1)
#: A richer coarse search for the trims re-solved at every step (the reference).
RICH = TrimBounds(BOUNDS.lo, BOUNDS.hi, BOUNDS.fixed, starts=(3, 4, 3), airspeed_scan=12,
                  n_starts=3)
VOLTS = voltage_nodes(8.4, 5.9, 0.1)


def pack(Q_Ah=0.5):
    return BatterySpec(Q_Ah=Q_Ah, n_s=2, K1=0.06, K2=1.3, tau_b=30.0, r0=0.03)


@pytest.fixture(scope="module")
def lift_curve():
    return solve_curve(fake_points, BOUNDS, TrimConstraints("max_lift", 3.0), VOLTS, K2=1.3)


def test_voltage_nodes_descend_to_below_the_floor():
    v = voltage_nodes(8.4, 6.0, 0.25)
    assert v[0] == 8.4 and v[-1] <= 6.0 < v[-2] and np.allclose(np.diff(v), -0.25)
    with pytest.raises(ValueError, match="step_V"):
        voltage_nodes(6.0, 8.4, 0.1)
    with pytest.raises(ValueError, match="descend"):
        solve_curve(fake_points, BOUNDS, TrimConstraints("max_lift", 3.0), [6.0, 7.0])


def test_max_lift_curve_never_rises_as_the_voltage_falls(lift_curve):
    """Invariant (a) on the curve's nodes, and every node no worse than a fresh trim there."""
    lifts = np.array([r.averages.lift_N for r in lift_curve])
    assert np.all(lifts[1:] <= lifts[:-1] * (1 + 1e-9)), lifts
    assert lifts[-1] < lifts[0]
    for k in (0, 7, 15):
        fresh = trim(fake_points, BOUNDS, TrimConstraints("max_lift", 3.0), VOLTS[k], K2=1.3)
        assert lifts[k] >= fresh.averages.lift_N - 1e-6


def test_interpolated_trim_is_steady_and_close_to_a_fresh_trim(lift_curve):
    c = TrimConstraints("max_lift", 3.0)
    tr = CurveTrimmer(VOLTS, lift_curve, c)
    for v in (8.37, 7.55, 6.92):
        r = tr(v)
        fresh = trim(fake_points, BOUNDS, c, v, K2=1.3)
        assert abs(r.averages.thrust_N - r.averages.drag_N) <= 1e-3
        assert r.averages.lift_N == pytest.approx(fresh.averages.lift_N, rel=0.01)
        assert r.flying == fresh.flying and r.n_evals == 0
    # the end nodes answer outside the range; a weight above the best lift never flies
    assert tr(9.0).averages == lift_curve[0].averages
    assert tr(5.0).averages == lift_curve[-1].averages
    heavy = CurveTrimmer(VOLTS, lift_curve, TrimConstraints("max_lift", 1e3))
    assert not heavy(8.0).flying and heavy(8.0).status == "below_weight"


def test_weight_independence_of_the_max_lift_curve():
    """The argmax of L - W does not depend on W: one curve serves every capacity."""
    a = solve_curve(fake_points, BOUNDS, TrimConstraints("max_lift", 2.0), VOLTS[:4])
    b = solve_curve(fake_points, BOUNDS, TrimConstraints("max_lift", 2.0 + 1e-9), VOLTS[:4])
    assert [r.averages.lift_N for r in a] == pytest.approx([r.averages.lift_N for r in b], rel=1e-6)


@pytest.mark.parametrize("objective", ["max_lift", "endurance"])
def test_mission_on_the_curve_matches_the_trim_at_every_step(objective):
    """The same mission with the trim re-solved at every step (a richer coarse search) and
    interpolated on the curve (the cheap search, warm started from the neighbouring nodes): end
    times within 1 %; the objective never worse than the step's own trim by more than 1 %."""
    c = TrimConstraints(objective, 3.0)
    # uniform steps: the two histories are compared step by step (adaptive steps follow each
    # mission's own lift and would not line up)
    s = MissionSettings(dt_s=20.0, max_time_s=4000.0, max_dV_frac=None)
    step = run_mission(fake_points, pack(), RICH, c, s)
    curve = solve_curve(fake_points, BOUNDS, c, VOLTS, K2=1.3)
    fast = run_mission(None, pack(), BOUNDS, c, s, trimmer=CurveTrimmer(VOLTS, curve, c))
    assert fast.end_reason == step.end_reason == "voltage_cutoff"
    assert fast.discharge_time_s == pytest.approx(step.discharge_time_s, rel=0.01)
    assert fast.endurance_s == pytest.approx(step.endurance_s, rel=0.01, abs=s.dt_s)
    name = "lift_N" if objective == "max_lift" else "mean_power_W"
    a, b = np.asarray(fast.history[name]), np.asarray(step.history[name])
    n = min(a.size, b.size) - 1
    sign = 1.0 if objective == "max_lift" else -1.0
    assert np.all(sign * (a[:n] / b[:n] - 1) > -0.01)
    assert np.median(np.abs(a[:n] / b[:n] - 1)) < 1e-3
    assert all(fast.history["active"])


def test_shared_coarse_scans_change_nothing_and_keep_curves_history_independent():
    """The coarse scan at a node depends on neither the objective nor the weight: the curves of a
    wing share it (``scans``). A curve solved after others, on their scans, is the curve solved
    alone, and so is the max_lift curve; the endurance fallback reads the max_lift node."""
    NODES = voltage_nodes(8.4, 5.9, 0.25)
    alone = solve_curve(fake_points, BOUNDS, TrimConstraints("endurance", 3.2), NODES, K2=1.3,
                        lift_curve=None)
    scans: dict = {}
    lift = solve_curve(fake_points, BOUNDS, TrimConstraints("max_lift", 3.0), NODES, K2=1.3,
                       scans=scans)
    assert set(scans) == set(NODES)
    plain = solve_curve(fake_points, BOUNDS, TrimConstraints("max_lift", 3.0), NODES, K2=1.3)
    assert [r.x.tolist() for r in lift] == [r.x.tolist() for r in plain]
    for w in (2.6, 3.2):
        shared = solve_curve(fake_points, BOUNDS, TrimConstraints("endurance", w), NODES, K2=1.3,
                             lift_curve=lift, scans=scans)
        fresh = solve_curve(fake_points, BOUNDS, TrimConstraints("endurance", w), NODES, K2=1.3,
                            lift_curve=lift)
        assert [(r.x.tolist(), r.status) for r in shared] == [(r.x.tolist(), r.status)
                                                              for r in fresh]
    # without the max_lift curve the endurance fallback solves that trim itself: the same
    # statuses, and the power of every node that flies in both within the trim's tolerance
    for a, b in zip(alone, shared, strict=True):
        assert a.flying == b.flying, (a.status, b.status)
        if a.flying and a.status == b.status == "ok":
            assert b.averages.mean_power_W <= a.averages.mean_power_W * 1.005
