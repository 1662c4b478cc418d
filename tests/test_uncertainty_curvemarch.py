"""The missions marched together on trim curves against ``tradespace.run_case`` with the curve
trimmer, one mission at a time (wing B on the tests' reduced box, the synthetic lab's
parameters; the ``vehicle_ctx`` fixture).

The march repeats the scalar mission's operations in the same order, so the two agree to
rounding: the outputs within 1e-9 relative, the histories step for step (the same number of
steps, the same statuses and flying flags, times and voltages within 1e-9 relative).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from fwav_ident.simulation import tradespace
from fwav_ident.simulation.mission import run_mission, truncate_settings
from fwav_ident.uncertainty.curvemarch import STATUSES, Curves, march
from fwav_ident.uncertainty.propagation import (
    build_outer,
    context_with,
    full_charge_voltage,
    run_inner,
    run_inners,
)
from fwav_ident.uncertainty.warmcurve import FastCurveTrimmer

pytestmark = pytest.mark.slow

REL = 1e-9
#: Battery draws: the fitted values, and two moved by a few per cent (the first with a higher
#: full-charge voltage, so that its missions start above the curves' nominal top node).
MOVES = ({}, {"ocv_c0": 1.01, "r0": 0.95, "K1": 1.05, "tau_b": 0.9},
         {"ocv_c0": 0.995, "r0": 1.08, "K1": 0.93, "K2": 1.02})
CASES = ((350, "max_lift"), (350, "endurance"), (600, "max_lift"), (600, "endurance"),
         (900, "max_lift"), (900, "endurance"), (2500, "max_lift"), (5000, "max_lift"))


@pytest.fixture(scope="module")
def outer(vehicle_ctx):
    ctx = tradespace.without_verification(vehicle_ctx)
    bats = [{k: v * m.get(k, 1.0) for k, v in ctx.battery.items()} for m in MOVES]
    caps = sorted({q for q, o in CASES if o == "endurance"})
    model = build_outer(ctx, "B", caps, ("max_lift", "endurance"),
                        v_top=full_charge_voltage(ctx, bats))
    return model, bats


def close(a, b):
    return (np.isnan(a) and np.isnan(b)) or a == pytest.approx(b, rel=REL, abs=1e-12)


def test_marched_missions_equal_run_case_with_the_curve_trimmer(outer):
    model, bats = outer
    hist: list = []
    fast = run_inners(model, bats, CASES, histories=hist)
    assert len(fast) == len(hist) == len(bats) * len(CASES)
    n = 0
    flying = set()
    for b in bats:
        for q, obj in CASES:
            h: list = []
            slow = run_inner(model, b, q, obj, history=h)
            assert slow.keys() == fast[n].keys()
            for k in slow:
                assert close(slow[k], fast[n][k]), (q, obj, k, slow[k], fast[n][k])
            (t1, net1), (t2, net2) = h[0], hist[n]
            assert t1.shape == t2.shape and t1.size > 50
            np.testing.assert_allclose(t2, t1, rtol=REL, atol=1e-9)
            np.testing.assert_allclose(net2, net1, rtol=REL, atol=1e-9)
            flying.add(slow["flies"])
            n += 1
    assert flying == {0.0, 1.0}          # the cases cover both sides of the weight


def test_marched_histories_step_for_step_including_a_truncated_mission(outer):
    model, bats = outer
    ctx = context_with(model.ctx, {"battery": bats[2]}, "B")
    keys = [("max_lift", None), ("endurance", 600)]
    curves = Curves.from_results(model.volts, [model.curves[k] for k in keys])
    for max_time in (None, 300.0):
        settings = ctx.settings() if max_time is None else truncate_settings(ctx.settings(),
                                                                              max_time)
        packs, cons, which, ref = [], [], [], []
        for i, (obj, q) in enumerate(keys):
            for cap in (q or 450, q or 900):
                c = ctx.constraints(obj, ctx.weight_N("B", cap))
                packs.append(ctx.pack(cap))
                cons.append(c)
                which.append(i)
                ref.append(run_mission(None, ctx.pack(cap), ctx.bounds, c, settings,
                                       trimmer=FastCurveTrimmer(model.volts, model.curves[
                                           (obj, q)], c)))
        res = march(curves, which, packs, cons, settings)
        for i, r in enumerate(ref):
            h = res.mission_history(i)
            assert int(res.n_steps[i]) == r.n_steps == len(r.history["t_s"])
            for k in ("t_s", "soc", "v_p_V", "voltage_V", "mean_current_A", "lift_N",
                      "net_lift_N"):
                np.testing.assert_allclose(h[k], r.history[k], rtol=REL, atol=1e-12)
            assert list(h["flying"]) == list(r.history["flying"])
            assert [STATUSES[s] for s in h["status"]] == list(r.history["status"])
            assert close(float(res.discharge_time_s[i]), r.discharge_time_s)
            assert close(float(res.endurance_s[i]), r.endurance_s)
            for k in ("voltage_V", "lift_N", "mean_current_A", "airspeed_m_s",
                      "flap_frequency_Hz"):
                assert close(float(res.initial[k][i]), float(r.initial_trim[k]))
            if max_time is not None:
                assert r.end_reason == "max_time" and np.isnan(res.discharge_time_s[i])


def test_march_rejects_bench_mode_and_mismatched_inputs(outer):
    model, _ = outer
    curves = Curves.from_results(model.volts, [model.curves[("max_lift", None)]])
    ctx = model.ctx
    c = ctx.constraints("max_lift", ctx.weight_N("B", 600))
    with pytest.raises(ValueError, match="trim mode"):
        march(curves, [0], [ctx.pack(600)], [c], dataclasses.replace(ctx.settings(), bench=True))
    with pytest.raises(ValueError, match="one curve, pack"):
        march(curves, [0, 0], [ctx.pack(600)], [c], ctx.settings())
    with pytest.raises(ValueError, match="one trim per voltage node"):
        Curves.from_results(model.volts[1:], [model.curves[("max_lift", None)]])


def test_a_pack_below_its_cutoff_at_the_start_ends_at_once_as_in_run_mission(outer):
    model, _ = outer
    ctx = model.ctx
    curves = Curves.from_results(model.volts, [model.curves[("max_lift", None)]])
    c = ctx.constraints("max_lift", ctx.weight_N("B", 600))
    empty, full = dataclasses.replace(ctx.pack(600), soc0=0.0), ctx.pack(600)
    ref = run_mission(None, empty, ctx.bounds, c, ctx.settings(),
                      trimmer=FastCurveTrimmer(model.volts, model.curves[("max_lift", None)], c))
    res = march(curves, [0, 0], [empty, full], [c, c], ctx.settings())
    assert ref.n_steps == 0 == int(res.n_steps[0]) and int(res.n_steps[1]) > 50
    assert res.discharge_time_s[0] == ref.discharge_time_s == 0.0
    assert res.endurance_s[0] == ref.endurance_s == 0.0
