"""The fast path's cycle table against direct solves of the real aeroelastic cycle.

Wing C of config/vehicle.yaml, the mission's cycle options and the synthetic lab's known servo,
geartrain and battery parameters; the nodes of the reduced surrogate grid (the ``vehicle_ctx``
fixture of tests/conftest.py).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pytest

from fwav_ident.models.cycle import saturation_voltage
from fwav_ident.simulation import tradespace
from fwav_ident.simulation.bandtable import BandwidthTable
from fwav_ident.simulation.surrogate import Grid
from fwav_ident.synth.dynamometer import TRUTH as SERVO

# one xdist worker runs this module (make test: --dist loadgroup), so its module-scoped
# fixtures are built once per session, not once per worker
pytestmark = pytest.mark.xdist_group("bandtable")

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
    # the saturating table (voltage nodes below V_sat), mission.surrogate.command: saturating
    return tradespace.new_table(ctx, wing, within=False)


def _rel(a, b, name):
    return abs(getattr(a, name) - getattr(b, name)) / abs(getattr(b, name))


def test_saturation_voltage_separates_unsaturated_from_saturated_cycles(ctx, wing):
    solve = tradespace.make_result_solver(ctx, wing)
    point = ctx.grid.point(ctx.grid.keys[7])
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
    for key in ctx.grid.keys[::14]:
        point = ctx.grid.point(key)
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
    for key in ctx.grid.keys[1::10]:
        point = ctx.grid.point(key)
        p = table.entry(key, point)
        # a node saturated already at the reference voltage has v_sat = inf
        for v in min(p.v_sat, table.reference_V) - table.dV * np.array([0.5, 1.5, 2.5]):
            t, d = table(key, point, v), direct(point, v)
            if not (t.feasible and d.feasible):
                continue
            n += 1
            for name in worst:
                worst[name] = max(worst[name], _rel(t, d, name))
    assert n >= 10
    for name, tol in SATURATED_TOL.items():
        assert worst[name] < tol, (name, worst[name])


def test_answers_do_not_depend_on_call_order(ctx, wing):
    keys = ctx.grid.keys[::17]
    volts = [8.0, 7.1, 6.45, 6.2, 7.6, 6.05]
    a, b = tradespace.new_table(ctx, wing, within=False), tradespace.new_table(ctx, wing,
                                                                                within=False)
    first = {(k, v): a(k, ctx.grid.point(k), v) for k in keys for v in volts}
    again = {(k, v): b(k, ctx.grid.point(k), v) for v in reversed(volts) for k in reversed(keys)}
    assert first == again


@dataclass(frozen=True)
class _Rows:
    """Some nodes of a grid, in the given order: the ``space`` argument of
    :meth:`BandwidthTable.batch` (its keys and their points), a subset of the grid's rows."""

    grid: Grid
    keys: tuple[tuple[int, ...], ...]

    def point(self, key) -> dict[str, float]:
        return self.grid.point(key)


#: Nodes of the stand-in grid (indices of airspeed, body angle, frequency, amplitude) that cover
#: every branch of :meth:`BandwidthTable.batch` at each voltage of the test (measured over all
#: 84 nodes: the whole grid adds no branch, no saturated node is infeasible at 8.1 V and no
#: reference is infeasible).
#: Exact (v >= V_sat, the vectorised rows): (0,0,0,0) and (0,1,0,0) at every voltage, (0,0,0,1)
#: and (5,1,1,0) down to 6.6 V, (0,0,2,1) and (5,1,1,1) at 8.1 V.
#: Saturated, interpolated between nodes: (0,0,2,1) below 8.1 V, (5,1,1,1) at 7.3 and 6.1 V,
#: (0,0,0,1) at 6.1 V.
#: Saturated and infeasible: (6,1,2,1) at 7.3 V, (5,1,1,1) at 6.6 V, (5,1,2,1) at 6.6 and 6.1 V,
#: (5,1,1,0) at 6.1 V.
#: Saturated already at the reference voltage (V_sat = inf): (6,1,2,1) and (5,1,2,1).
#: Not sorted, so a mix-up of rows shows. 42 cycle solves instead of 373 for the whole grid.
BATCH_ROWS = ((5, 1, 1, 1), (0, 0, 0, 0), (6, 1, 2, 1), (0, 0, 2, 1), (5, 1, 1, 0), (0, 1, 0, 0),
              (5, 1, 2, 1), (0, 0, 0, 1))


def test_batch_equals_pointwise(ctx, table):
    """The batch path (vectorised where exact, the pointwise lookup elsewhere) gives the
    pointwise answers bit for bit on rows that cover each of its branches at every voltage:
    exact, saturated and interpolated, saturated and infeasible, saturated at the reference
    (:data:`BATCH_ROWS`)."""
    rows = _Rows(ctx.grid, BATCH_ROWS)
    for v in (8.1, 7.3, 6.6, 6.1):
        vals, ok = table.batch(rows, v)
        exact = []
        for r, key in enumerate(rows.keys):
            a = table(key, rows.point(key), v)
            assert vals["lift_N"][r] == a.lift_N and vals["mean_current_A"][r] == a.mean_current_A
            assert ok[r] == (a.feasible and a.converged)
            exact.append(v >= table.entry(key, rows.point(key)).v_sat)
        # the rows still cover every branch (a change of the cycle model may move them)
        exact = np.array(exact)
        assert exact.sum() >= 2 and (~exact & ok).any(), (v, exact, ok)
        assert v > 8.0 or (~exact & ~ok).any(), (v, exact, ok)
    assert sum(np.isinf(table.entry(k, rows.point(k)).v_sat) for k in rows.keys) >= 2


def test_round_trip_through_arrays(ctx, table):
    again = BandwidthTable.from_arrays(table.to_arrays())
    for key in list(table._points)[:6]:
        point = ctx.grid.point(key)
        for v in (8.0, 7.2):
            assert again(key, point, v) == table(key, point, v)
    with pytest.raises(KeyError, match="no entry"):
        again((99,) * 6, {"airspeed_m_s": 1.0}, 7.0)
    with pytest.raises(ValueError, match="voltage_step_V"):
        BandwidthTable(lambda p, v: None, 1.3, SERVO, 8.4, 0.0)
