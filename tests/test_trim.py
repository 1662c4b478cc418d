"""Continuous trim: constraints, objectives, statuses, determinism and the dense-search invariant
(unit tests on the vectorised cycle test double of tests/vehicle_test_double.py)."""

from __future__ import annotations

import functools

import numpy as np
import pytest

from dense_search import dense_search
from fwav_ident.simulation.trim import (
    VARIABLES,
    TrimBounds,
    TrimConstraints,
    trim,
)
from vehicle_test_double import fake_points

BOUNDS = TrimBounds((2.0, 0.1, 2.0, 0.15), (12.0, 0.9, 8.0, 0.45),
                    {"tail_angle_rad": 0.1, "mean_angle_rad": 0.0})
W = 3.0


def test_bounds_checked_and_read_from_config():
    with pytest.raises(ValueError, match="lo < hi"):
        TrimBounds((2.0, 0.1, 2.0, 0.3), (12.0, 0.1, 8.0, 0.45))
    with pytest.raises(ValueError, match="objective"):
        TrimConstraints("min_noise", 3.0)
    cfg = {n: {"lo": a, "hi": b} for n, a, b in zip(VARIABLES, BOUNDS.lo, BOUNDS.hi, strict=True)}
    cfg.update(tail_angle_rad={"value": 0.1}, mean_angle_rad={"value": 0.0},
               search={"airspeed_scan": 9})
    b = TrimBounds.from_config(cfg)
    assert b.lo == BOUNDS.lo and b.fixed["tail_angle_rad"] == 0.1 and b.airspeed_scan == 9
    assert b.coarse().shape == (3 * 4 * 3, 9, 4)


@pytest.mark.parametrize("V", [8.0, 7.2, 6.6])
def test_max_lift_is_steady_inside_the_band_and_beats_a_dense_search(V):
    c = TrimConstraints("max_lift", W)
    r = trim(fake_points, BOUNDS, c, V)
    a = r.averages
    assert r.status == "ok" and r.objective == "max_lift"
    assert abs(a.thrust_N - a.drag_N) <= 1e-3
    assert 0.3 - 1e-6 <= a.strouhal <= 0.4 + 1e-6
    assert "steady_flight" in r.active
    assert a.lift_N - W >= dense_search(fake_points, BOUNDS, c, V) - 0.005


@pytest.mark.parametrize("V", [8.0, 7.6, 7.2, 6.9, 6.6])
def test_endurance_holds_weight_in_steady_flight_at_no_more_power_than_a_dense_search(V):
    c = TrimConstraints("endurance", W)
    r = trim(fake_points, BOUNDS, c, V)
    a = r.averages
    assert r.flying and r.status == "ok" and r.objective == "endurance"
    assert abs(a.lift_N - W) <= 1e-3 and abs(a.thrust_N - a.drag_N) <= 1e-3
    assert {"steady_flight", "lift_equals_weight"} <= set(r.active)
    assert a.mean_power_W <= dense_search(fake_points, BOUNDS, c, V) * 1.005
    lift = trim(fake_points, BOUNDS, TrimConstraints("max_lift", W), V)
    assert a.mean_power_W < lift.averages.mean_power_W


def test_no_steady_flight_when_thrust_never_reaches_drag():
    drag = functools.partial(fake_points, extra_drag=50.0)
    r = trim(drag, BOUNDS, TrimConstraints("max_lift", W), 8.0)
    assert r.status == "no_steady_flight" and not r.flying
    assert r.averages.thrust_N < r.averages.drag_N


def test_too_heavy_does_not_fly_and_endurance_falls_back_to_best_effort():
    r = trim(fake_points, BOUNDS, TrimConstraints("endurance", 50.0), 8.0)
    assert not r.flying and r.objective == "max_lift" and r.status == "below_weight"
    best = trim(fake_points, BOUNDS, TrimConstraints("max_lift", 50.0), 8.0)
    assert r.averages.lift_N == pytest.approx(best.averages.lift_N)


def test_strouhal_target_and_infeasible_band():
    r = trim(fake_points, BOUNDS, TrimConstraints("max_lift", W, 0.35, 0.35), 8.0)
    assert r.averages.strouhal == pytest.approx(0.35, abs=1e-4)
    # the test double's steady flight has St <= 0.42 inside these bounds
    r = trim(fake_points, BOUNDS, TrimConstraints("max_lift", W, 0.6, 0.7), 8.0)
    assert r.status == "strouhal_infeasible" and not r.flying


def test_deterministic_and_history_independent():
    c = TrimConstraints("max_lift", W)
    r1 = trim(fake_points, BOUNDS, c, 7.3)
    trim(fake_points, BOUNDS, c, 6.5)
    r2 = trim(fake_points, BOUNDS, c, 7.3)
    assert r1.point == r2.point and r1.averages == r2.averages and r1.active == r2.active


def test_best_lift_never_increases_as_the_voltage_falls():
    """Invariant (a) on the test double: a fixed box, the pack voltage falling."""
    c = TrimConstraints("max_lift", W)
    lifts = [trim(fake_points, BOUNDS, c, v).averages.lift_N for v in np.linspace(8.4, 6.0, 13)]
    assert all(b <= a * 1.005 for a, b in zip(lifts, lifts[1:], strict=False)), lifts
    assert lifts[-1] < lifts[0]


def test_endurance_in_a_box_that_cannot_shed_lift_flies_with_a_lift_surplus():
    """Every steady-flight point of a box with an airspeed floor of 4 m/s lifts more than 1 N."""
    box = TrimBounds((4.0, 0.5, 2.0, 0.15), (12.0, 0.9, 8.0, 0.45), BOUNDS.fixed)
    r = trim(fake_points, box, TrimConstraints("endurance", 1.0), 8.0)
    assert r.status == "lift_above_weight" and r.flying and r.averages.lift_N > 1.0
    assert "lift_above_weight" in r.active and "lift_equals_weight" not in r.active
    assert abs(r.averages.thrust_N - r.averages.drag_N) <= 1e-3
