"""Warm-started endurance curves of a parameter draw against the full curves (wing C on the
tests' reduced box, the synthetic lab's parameters; the ``vehicle_ctx`` fixture)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fwav_ident.simulation import tradespace
from fwav_ident.simulation.trimtable import CurveTrimmer, solve_curve
from fwav_ident.uncertainty.warmcurve import FastCurveTrimmer, warm_curve, warm_lift_curve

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


def test_warm_lift_curve_of_a_draw_from_the_nominal_curve_equals_its_full_curve(vehicle_ctx):
    # the reference: the nominal context's max_lift curve; the draw: the servo's current and
    # torque terms moved by a few per cent (its table, surrogate and full curve of its own)
    ctx = vehicle_ctx
    volts = tradespace.curve_nodes(ctx)[::3]
    c = ctx.constraints("max_lift", ctx.weight_N("B", 1000))
    nominal = solve_curve(tradespace.surrogate(ctx, tradespace.build_table(ctx, "B"), "B"),
                          ctx.bounds, c, volts, K2=ctx.K2)
    draw = dataclasses.replace(ctx, servo={**ctx.servo, "i0": ctx.servo["i0"] * 1.04,
                                           "k_tau": ctx.servo["k_tau"] * 0.98})
    sur = tradespace.surrogate(draw, tradespace.build_table(draw, "B"), "B")
    full = solve_curve(sur, draw.bounds, c, volts, K2=draw.K2)
    warm, n_full = warm_lift_curve(sur, draw.bounds, c, volts, nominal, K2=draw.K2)
    assert n_full <= 2, n_full
    n_adm = 0
    for a, b in zip(warm, full, strict=True):
        assert (a.status, a.objective, a.flying) == (b.status, b.objective, b.flying)
        if b.status in ("ok", "below_weight"):
            n_adm += 1
            assert abs(a.averages.thrust_N - a.averages.drag_N) <= c.thrust_tol_N
            # never below the full curve's optimum; above it at most by the trim's stopping
            # tolerance (the warm start can end nearer the optimum than the coarse starts)
            rel = a.averages.lift_N / b.averages.lift_N - 1.0
            assert -1e-6 <= rel <= 2e-3, rel
    assert n_adm > 5
    assert sum(r.n_evals for r in warm) < 0.5 * sum(r.n_evals for r in full)
    with pytest.raises(ValueError, match="one reference trim per node"):
        warm_lift_curve(sur, draw.bounds, c, volts[1:], nominal)
