"""The wing's first-order table expansion against a freshly built table at a draw two standard
deviations away (wing C on the tests' reduced box and stand-in grid, the synthetic lab's
parameters; the ``vehicle_ctx`` fixture of tests/conftest.py).

The stand-in spreads (:data:`SD`, a few per cent of each parameter) are about 10-100 times the
shipped fits' relative standard errors (0.01-0.4 %), so that the expansion's second-order
remainder is above the cycle solver's convergence tolerance and the test can fail. The step
tables are one standard deviation forward (as in the workflow); the draw is ``+2 sd`` in
``GJ_Nm2`` and ``-2 sd`` in ``gk_k2``.
"""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.simulation import tradespace
from fwav_ident.uncertainty.wingtable import (
    build_expansion,
    stepped,
    table_differences,
    wing_values,
)

#: Stand-in relative standard deviations of the wing parameters.
SD = {"GJ_Nm2": 0.03, "gk_k2": 0.05}
#: The draw, in standard deviations.
DRAW = {"GJ_Nm2": 2.0, "gk_k2": -2.0}
#: Tolerances of the expanded averages and saturation voltage, relative; about twice the maxima
#: measured over the grid (lift 8.1e-4, mean current and power 3.0e-3, Strouhal number and
#: amplitude 1e-6, peak torque 5.1e-3, V_sat 5.3e-4; thrust 6.5e-4 of the lift). The cycle solver
#: converges to 1e-3 of the cycle means: the current's and peak torque's remainders are above it.
TOL = {"lift_N": 2e-3, "mean_current_A": 6e-3, "mean_power_W": 6e-3, "strouhal": 1e-5,
       "achieved_amplitude_rad": 1e-5, "torque_peak_Nm": 1e-2, "v_sat": 1.5e-3}


@pytest.fixture(scope="module")
def expansion(vehicle_ctx):
    ctx = vehicle_ctx
    base = wing_values(ctx, "C")
    h = {n: SD[n] * base[n] for n in SD}
    exp = build_expansion(ctx, "C", h)
    drawn = ctx
    for n in SD:
        drawn = stepped(drawn, "C", n, DRAW[n] * h[n])
    values = wing_values(drawn, "C")
    fresh = tradespace.build_table(drawn, "C")
    table = exp.table(values, tradespace.make_result_solver(drawn, drawn.wing("C")))
    return ctx, drawn, exp, fresh, table


def test_expanded_table_matches_a_fresh_one_two_sd_away(expansion):
    ctx, drawn, exp, fresh, table = expansion
    keys = [k for k, _ in tradespace.nodes(ctx.grid)]
    assert table.n_solves == 0 or table.n_expanded < len(keys)
    assert table.n_expanded >= 0.9 * len(keys)
    for k in keys:                       # the points left out are solved exactly
        table.entry(k, ctx.grid.point(k))
    assert table.n_solves == len(keys) - table.n_expanded
    err = table_differences(fresh, table)
    assert err["flags"] == 0
    print("expansion errors at +2/-2 sd:", {c: f"{e:.2e}" for c, e in err.items()})
    err = {c: e for c, e in err.items() if c in (*TOL, "thrust_N")}
    for c, tol in TOL.items():
        assert err[c] <= tol, (c, err[c])
    assert err["thrust_N"] <= 1.5e-3
    # the expansion is not the nominal table: the draw moves the averages well beyond the error
    moved = max(abs(exp.nominal._points[k].ref.lift_N / fresh._points[k].ref.lift_N - 1)
                for k in keys if np.isfinite(fresh._points[k].v_sat))
    print(f"largest lift change of the draw: {moved:.2e}")
    assert moved > 5 * err["lift_N"], (moved, err["lift_N"])


def test_step_tables_survive_saving(expansion):
    from fwav_ident.uncertainty.wingtable import WingExpansion

    ctx, drawn, exp, fresh, table = expansion
    again = WingExpansion.from_arrays(exp.nominal, exp.to_arrays())
    assert again.base == exp.base and list(again.steps) == list(exp.steps)
    values = wing_values(drawn, "C")
    t2 = again.table(values)
    k = next(iter(t2._points))
    v = t2._points[k].v_sat + 0.2
    assert t2(k, {}, v) == table(k, {}, v)
    assert again.table(exp.base) is exp.nominal


@pytest.mark.slow
def test_propagation_on_the_expansion_matches_fresh_tables(expansion):
    """Wing-and-servo draws on the expanded table give the outputs of the same draws on freshly
    built tables, without a cycle solve; the net lift histories are recorded."""
    from fwav_ident.uncertainty.distribution import Block
    from fwav_ident.uncertainty.propagation import Design, nested_draws, propagate_wing
    from fwav_ident.uncertainty.sampler import JointSampler

    ctx, drawn, exp, fresh, table = expansion
    base = wing_values(ctx, "C")
    names = list(SD)
    sd = np.array([SD[n] * base[n] for n in names])
    blocks = [Block("wing/C", "wing", "g", "f", dict(base), normal=names,
                    mean=np.array([base[n] for n in names]), cov=np.diag(sd**2)),
              Block("servo", "servo", "g", "f", dict(ctx.servo), normal=["i0"],
                    mean=np.array([ctx.servo["i0"]]), cov=np.diag([(0.03 * ctx.servo["i0"])**2]))]
    design = Design(0, 2, 1, ("C",), (1000,), ("max_lift",), wing_with_servo=True)
    wings, servos, batteries = nested_draws(JointSampler(blocks, seed=11), "C", design)
    hist: list = []
    rows, counts = propagate_wing(ctx, "C", 0, wings[0], servos, batteries, design,
                                  expansion=exp, histories=hist)
    assert counts["expanded_points"] >= 0.9 * 2 * exp.nominal.n_points
    ref, _ = propagate_wing(ctx, "C", 0, wings[0], servos, batteries, design)
    assert len({r["max_net_lift_N"] for r in rows}) == 2
    for a, b in zip(rows, ref, strict=True):
        # the expansion's lift error (2e-3 relative at 2 sd) on a lift of about the weight
        assert a["max_net_lift_N"] == pytest.approx(b["max_net_lift_N"], abs=2e-3 * 5.0)
        assert a["discharge_time_s"] == pytest.approx(b["discharge_time_s"], rel=1e-2)
    assert {h["draw"] for h in hist} == {0, 1} and all(np.isfinite(h["t_s"]) for h in hist)
