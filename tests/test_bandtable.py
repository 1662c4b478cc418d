"""The fast path's cycle table against direct solves of the real aeroelastic cycle.

Wing C of config/vehicle.yaml, the mission's cycle options and the synthetic lab's known servo,
geartrain and battery parameters; the 20-point reduced trim lattice (the ``vehicle_ctx`` fixture
of tests/conftest.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.models.cycle import saturation_voltage
from fwav_ident.simulation import tradespace
from fwav_ident.simulation.bandtable import BandwidthTable
from fwav_ident.simulation.trim import TrimConstraints, trim
from fwav_ident.synth.dynamometer import TRUTH as SERVO

#: Stated error of the saturated nodes (docs/mission.md): linear interpolation over dV = 0.3 V.
SATURATED_TOL = {"lift_N": 0.005, "mean_current_A": 0.015, "strouhal": 0.01}


@pytest.fixture(scope="module")
def ctx(vehicle_ctx):
    return vehicle_ctx


@pytest.fixture(scope="module")
def wing(ctx):
    return ctx.wing("C")


@pytest.fixture(scope="module")
def direct(ctx, wing):
    return tradespace.make_solver(ctx, wing)


@pytest.fixture(scope="module")
def table(ctx, wing):
    return tradespace.new_table(ctx, wing)


def _rel(a, b, name):
    return abs(getattr(a, name) - getattr(b, name)) / abs(getattr(b, name))


def test_saturation_voltage_separates_unsaturated_from_saturated_cycles(ctx, wing):
    solve = tradespace.make_result_solver(ctx, wing)
    point = ctx.space.point(ctx.space.keys[7])
    ref = solve(point, 8.3)
    v_sat = saturation_voltage(ref, ctx.servo)
    assert 6.0 < v_sat < 8.3
    assert solve(point, v_sat - 0.1).saturated_fraction > 0
    above = solve(point, v_sat + 0.02)
    assert above.lift_N == pytest.approx(ref.lift_N, rel=5e-4)
    assert above.achieved_amplitude_rad == pytest.approx(ref.achieved_amplitude_rad, rel=1e-4)
    # a saturated cycle has no unsaturated range below its own voltage
    assert np.isnan(saturation_voltage(solve(point, v_sat - 0.3), ctx.servo))


def test_exact_above_saturation_voltage(ctx, table, direct):
    """Above V_sat the table reuses the reference cycle; only P_acc/V changes the current."""
    checked = 0
    for key in ctx.space.keys[::4]:
        point = ctx.space.point(key)
        p = table.entry(key, point)
        for v in np.linspace(p.v_sat + 0.02, table.reference_V - 0.05, 3):
            t, d = table(key, point, v), direct(point, v)
            for name in ("lift_N", "thrust_N", "strouhal"):
                assert getattr(t, name) == pytest.approx(getattr(d, name), rel=2e-3, abs=1e-4)
            for name in ("mean_current_A", "mean_current_sq_A2", "rate_moment", "mean_power_W"):
                assert _rel(t, d, name) < 2e-3, (key, v, name)
            assert t.feasible == d.feasible
            checked += 1
    assert checked >= 12


def test_saturated_nodes_within_stated_error(ctx, table, direct):
    worst = dict.fromkeys(SATURATED_TOL, 0.0)
    n = 0
    for key in ctx.space.keys[1::3]:
        point = ctx.space.point(key)
        p = table.entry(key, point)
        for v in p.v_sat - table.dV * np.array([0.5, 1.5, 2.5]):
            t, d = table(key, point, v), direct(point, v)
            if not (t.feasible and d.feasible) or v < table.entry(key, point).volts[0]:
                continue
            n += 1
            for name in worst:
                worst[name] = max(worst[name], _rel(t, d, name))
    assert n >= 10
    for name, tol in SATURATED_TOL.items():
        assert worst[name] < tol, (name, worst[name])


def test_answers_do_not_depend_on_call_order(ctx, wing):
    keys = ctx.space.keys[::5]
    volts = [8.0, 7.1, 6.45, 6.2, 7.6, 6.05]
    a, b = tradespace.new_table(ctx, wing), tradespace.new_table(ctx, wing)
    first = {(k, v): a(k, ctx.space.point(k), v) for k in keys for v in volts}
    again = {(k, v): b(k, ctx.space.point(k), v) for v in reversed(volts) for k in reversed(keys)}
    assert first == again


def test_no_nodes_below_the_admissible_set_and_that_set_only_shrinks(ctx, wing, direct):
    """Pruning rests on St and thrust falling with the voltage under saturation: checked here."""
    t = tradespace.new_table(ctx, wing)
    t.fill(tradespace.lattice(ctx.space), 5.7)
    c = ctx.constraints("max_lift", 0.0)
    pruned = [(k, p) for k, p in t._points.items() if p.volts[0] > 5.7]
    assert pruned, "no point left the admissible set: the pruning is untested"
    for key, p in pruned[:4]:
        point = ctx.space.point(key)
        stop = p.nodes[0]
        assert stop.strouhal < c.strouhal_min or stop.thrust_N - stop.drag_N < -t.thrust_margin_N
        assert t(key, point, p.volts[0] - 0.2) == stop
        below = direct(point, p.volts[0] - 0.4)
        assert (not below.feasible or below.strouhal < c.strouhal_min
                or below.thrust_N - below.drag_N < 0.0)
    full = tradespace.new_table(ctx, wing)
    full.admissible_floor = None
    full.fill(tradespace.lattice(ctx.space), 5.7)
    assert t.n_solves < full.n_solves


def test_batch_equals_pointwise_and_trim_is_the_same(ctx, table):
    class Pointwise:  # the same table without its batch method
        def __call__(self, key, point, voltage_V):
            return table(key, point, voltage_V)

    for v in (8.1, 7.3, 6.6, 6.1):
        vals, ok = table.batch(ctx.space, v)
        for r, key in enumerate(ctx.space.keys):
            a = table(key, ctx.space.point(key), v)
            assert vals["lift_N"][r] == a.lift_N and vals["mean_current_A"][r] == a.mean_current_A
            assert ok[r] == (a.feasible and a.converged)
        for objective in ("max_lift", "endurance"):
            c = TrimConstraints(objective, weight_N=3.2)
            x, y = trim(table, ctx.space, c, v), trim(Pointwise(), ctx.space, c, v)
            assert (x is None) == (y is None)
            if x is not None:
                assert x.key == y.key and x.averages == y.averages


def test_round_trip_through_arrays(ctx, table):
    again = BandwidthTable.from_arrays(table.to_arrays())
    for key in list(table._points)[:6]:
        point = ctx.space.point(key)
        for v in (8.0, 7.2):
            assert again(key, point, v) == table(key, point, v)
    with pytest.raises(KeyError, match="no entry"):
        again((99,) * 6, {"airspeed_m_s": 1.0}, 7.0)
    with pytest.raises(ValueError, match="voltage_step_V"):
        BandwidthTable(lambda p, v: None, 1.3, SERVO, 8.4, 0.0)
