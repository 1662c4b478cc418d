"""A cycle table re-derived for other servo and geartrain parameters equals a freshly built one
(wing C on the tests' reduced box and stand-in grid, the synthetic lab's parameters; the
``vehicle_ctx`` fixture of tests/conftest.py).

The draw moves every servo and geartrain parameter by several per cent (well beyond the shipped
fits' spreads, so that the comparison is not hidden inside the solver's tolerance) and the stall
and free-speed terms enough that some reference cycles change their saturation voltage a lot.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fwav_ident.simulation import tradespace
from fwav_ident.simulation.bandtable import BandwidthTable
from fwav_ident.simulation.cyclecache import NUMERIC_FIELDS

#: Relative moves of the draw.
MOVE = {"a0": 0.06, "a1": -0.05, "b0": 0.04, "b1": -0.06, "i0": 0.08, "k_tau": -0.07,
        "p0": 0.1, "p1": -0.1, "p2": 0.15}
#: The cycle solver's convergence tolerance (relative change of the cycle means).
SOLVER_TOL = 1e-3


def _moved(ctx):
    s = {k: float(v) * (1 + MOVE.get(k, 0.0)) for k, v in ctx.servo.items()}
    g = {k: float(v) * (1 + MOVE.get(k, 0.0)) for k, v in ctx.geartrain.items()}
    return dataclasses.replace(ctx, servo=s, geartrain=g)


@pytest.fixture(scope="module")
def tables(vehicle_ctx):
    ctx = vehicle_ctx
    nominal = tradespace.build_table(ctx, "C")
    moved = _moved(ctx)
    fresh = tradespace.build_table(moved, "C")
    derived = nominal.rederive(moved.servo, moved.geartrain,
                               tradespace.make_result_solver(moved, moved.wing("C")))
    return ctx, moved, nominal, fresh, derived


def test_rederived_references_equal_fresh_ones_without_solving(tables):
    ctx, moved, nominal, fresh, derived = tables
    keys = [k for k, _ in tradespace.nodes(ctx.grid)]
    assert nominal.n_rederivable == len(keys)
    assert derived.n_solves == 0 and derived.n_points == len(keys)
    n_changed = n_same = 0
    for k in keys:
        a, b = fresh._points[k], derived._points[k]
        assert np.isfinite(a.v_sat) == np.isfinite(b.v_sat)
        assert b.v_sat == pytest.approx(a.v_sat, rel=SOLVER_TOL, abs=1e-6)
        n_changed += abs(b.v_sat / nominal._points[k].v_sat - 1) > 0.02
        for v in (b.v_sat + 0.5, max(a.v_sat, b.v_sat), derived.reference_V):
            fa, fb = fresh(k, {}, v), derived(k, {}, v)
            assert fa.feasible == fb.feasible and fa.converged == fb.converged
            for c in NUMERIC_FIELDS:
                x, y = getattr(fa, c), getattr(fb, c)
                # the solver converges the thrust relative to the lift (its scale) and the mean
                # |torque|, not its peak (measured: up to 1.03e-3 of the peak)
                tol = SOLVER_TOL * abs(fa.lift_N) if c in ("thrust_N", "drag_N") else 1e-9
                rel = 2 * SOLVER_TOL if c == "torque_peak_Nm" else SOLVER_TOL
                assert y == pytest.approx(x, rel=rel, abs=tol), (k, v, c, x, y)
        v = derived.reference_V
        n_same += fresh(k, {}, v).lift_N == derived(k, {}, v).lift_N
    assert n_changed > 0                       # the draw moves the saturation voltages
    # most references are the very same iterates (the solver's path never saturated)
    assert n_same >= 0.8 * len(keys), (n_same, len(keys))


def test_rederived_surrogate_gives_the_fresh_trims(tables):
    """At the trim points the missions use (max-lift trims at three voltages), the re-derived
    table's surrogate gives the fresh table's averages within the solver's tolerance."""
    from fwav_ident.simulation.trim import trim

    ctx, moved, nominal, fresh, derived = tables
    sf, sd = tradespace.surrogate(moved, fresh), tradespace.surrogate(moved, derived)
    c = moved.constraints("max_lift", moved.weight_N("C", 1000))
    lo, hi = tradespace.voltage_range(moved)
    for v in np.linspace(hi, lo + 0.3, 3):
        r = trim(sf, moved.bounds, c, v, K2=moved.K2)
        assert r.status in ("ok", "below_weight")
        ya, yb = sf(r.x[None, :], v), sd(r.x[None, :], v)
        assert bool(ya["ok"][0]) == bool(yb["ok"][0])
        for f in ("lift_N", "mean_current_A", "mean_power_W", "strouhal"):
            assert yb[f][0] == pytest.approx(ya[f][0], rel=SOLVER_TOL), (v, f)
        assert yb["thrust_N"][0] == pytest.approx(ya["thrust_N"][0],
                                                  abs=SOLVER_TOL * ya["lift_N"][0])
        assert yb["margin"][0] == pytest.approx(ya["margin"][0], abs=SOLVER_TOL)


def test_saved_table_keeps_what_rederive_needs(tables):
    ctx, moved, nominal, fresh, derived = tables
    again = BandwidthTable.from_arrays(nominal.to_arrays())
    assert again.n_rederivable == nominal.n_rederivable
    d2 = again.rederive(moved.servo, moved.geartrain)
    k = next(iter(derived._points))
    v = derived._points[k].v_sat + 0.1
    assert d2(k, {}, v) == derived(k, {}, v)
    # a table saved before the arrays were stored re-derives nothing and says so on a lookup
    old = {n: a for n, a in nominal.to_arrays().items() if not n.startswith("raw_")}
    bare = BandwidthTable.from_arrays(old).rederive(moved.servo, moved.geartrain)
    assert bare.n_rederivable == 0
    with pytest.raises(KeyError, match="needs a cycle solve"):
        bare(k, ctx.grid.point(k), v)
