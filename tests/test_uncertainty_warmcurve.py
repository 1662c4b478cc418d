"""Warm-started endurance curves of a parameter draw against the full curves (wing C on the
tests' reduced box, the synthetic lab's parameters; the ``vehicle_ctx`` fixture)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fwav_ident.simulation import tradespace
from fwav_ident.simulation.trimtable import CurveTrimmer, solve_curve
from fwav_ident.uncertainty.warmcurve import FastCurveTrimmer, warm_curve

pytestmark = pytest.mark.slow


def test_warm_endurance_curves_equal_the_full_ones(vehicle_ctx):
    # a draw: the servo's current terms moved by a few per cent (the trims move with the power)
    ctx = dataclasses.replace(vehicle_ctx, servo={**vehicle_ctx.servo,
                                                  "i0": vehicle_ctx.servo["i0"] * 1.05,
                                                  "k_tau": vehicle_ctx.servo["k_tau"] * 0.97})
    sur = tradespace.surrogate(ctx, tradespace.build_table(ctx, "B"), "B")
    volts = tradespace.curve_nodes(ctx)[::4]
    lift = solve_curve(sur, ctx.bounds, ctx.constraints("max_lift", ctx.weight_N("B", 1000)),
                       volts, K2=ctx.K2)
    prev, n_ok = None, 0
    for q in (400, 425, 450):
        c = ctx.constraints("endurance", ctx.weight_N("B", q))
        full = solve_curve(sur, ctx.bounds, c, volts, K2=ctx.K2, lift_curve=lift)
        warm, n_full = warm_curve(sur, ctx.bounds, c, volts, lift, K2=ctx.K2, first=prev)
        assert n_full <= (1 if prev is None else 0) + 2, n_full
        for a, b in zip(warm, full, strict=True):
            assert (a.status, a.objective, a.flying) == (b.status, b.objective, b.flying)
            if b.status == "ok":
                n_ok += 1
                assert abs(a.averages.lift_N - c.weight_N) <= c.lift_tol_N
                assert abs(a.averages.thrust_N - a.averages.drag_N) <= c.thrust_tol_N
                assert a.averages.mean_power_W == pytest.approx(b.averages.mean_power_W,
                                                                rel=1e-4)
        prev = next(r for r in warm if r.status == "ok")
    assert n_ok > 10
    # the warm trims cost a fraction of the full ones
    assert sum(r.n_evals for r in warm) < 0.5 * sum(r.n_evals for r in full)
    with pytest.raises(ValueError, match="endurance curve"):
        warm_curve(sur, ctx.bounds, ctx.constraints("max_lift", 1.0), volts, lift)
    # the array lookup of the missions answers exactly as the trade space's
    for curve, cc in ((lift, ctx.constraints("max_lift", ctx.weight_N("B", 450))), (warm, c)):
        slow, fast = CurveTrimmer(volts, curve, cc), FastCurveTrimmer(volts, curve, cc)
        for v in np.linspace(volts[0] + 0.1, volts[-1] - 0.1, 157):
            assert fast(v) == slow(v), v
        assert fast.n_calls == slow.n_calls
