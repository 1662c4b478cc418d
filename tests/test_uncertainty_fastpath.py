"""Linearised vs sampled propagation on the vehicle model's fast path (reduced trim box).

Far from a feasibility edge (wing B, 400 mAh, max_lift) the two agree on the standard deviation
of the endurance within 25 %; at a wing C pack just above the heaviest that flies they do not,
because a part of the draws flies and the rest does not (the linearisation at the means sees
only the nominal side), and the sampled band is the one reported.

Each comparison takes 64 draws, the shipped design's number per case. The draws here are of
the battery block only (relative standard deviations of a few per cent,
wider than the shipped fit's so that the spread is well above the solvers' tolerances), so every
draw runs on one cycle table per wing: the outer blocks are held, which is the nested design with
one outer draw. The near-edge pack is the lightest (25 mA h steps) with which the nominal model
does not fly.
"""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.pipeline.propagation import summarise
from fwav_ident.uncertainty.attribution import fast_path_evaluator
from fwav_ident.uncertainty.distribution import Block
from fwav_ident.uncertainty.propagation import linearised
from fwav_ident.uncertainty.sampler import JointSampler

pytestmark = pytest.mark.slow

REL_SD = {"ocv_c0": 0.005, "r0": 0.05, "K1": 0.05}


def battery_block(values):
    names = list(REL_SD)
    sd = np.array([REL_SD[n] * values[n] for n in names])
    return Block("battery", "battery", "g", "rate-kernel", dict(values), normal=names,
                 mean=np.array([values[n] for n in names]), cov=np.diag(sd**2))


def compare(ctx, wing, capacity, n=64, evaluate=None):
    block = battery_block(ctx.battery)
    evaluate = evaluate or fast_path_evaluator(ctx, wing, [(capacity, "max_lift")])
    key = f"{capacity}_max_lift:endurance_s"
    case = [(capacity, "max_lift")]
    lin = linearised(lambda d: evaluate(d, only=case), [block], [key])
    draws = JointSampler([block], seed=20190101).draws(n)
    out = [evaluate(d, only=case) for d in draws]
    y = np.array([o[key] for o in out])
    flies = np.array([o[f"{capacity}_max_lift:flies"] for o in out])
    assert evaluate.n_outer == 1                     # one table for every battery draw
    return lin["std"][key], float(np.std(y, ddof=1)), y, flies


def lightest_that_does_not_fly(ctx, wing):
    """The lightest pack (25 mA h steps) with which the nominal model does not fly, and the
    evaluator that found it (its nominal cycle table serves the draws). [mA h]"""
    evaluate = fast_path_evaluator(ctx, wing, [(1000, "max_lift")])
    nominal = {"battery": dict(ctx.battery)}
    q = 1000
    while evaluate(nominal, only=[(q, "max_lift")])[f"{q}_max_lift:flies"] > 0:
        q += 100
        assert q < 6000, "no capacity too heavy to fly"
    q -= 100
    while evaluate(nominal, only=[(q, "max_lift")])[f"{q}_max_lift:flies"] > 0:
        q += 25
    return q, evaluate


def test_far_from_an_edge_linearised_and_sampled_agree(vehicle_ctx):
    lin, sampled, y, flies = compare(vehicle_ctx, "B", 400)
    assert flies.all()
    assert sampled > 1.0                             # a spread well above a step's resolution
    assert abs(lin / sampled - 1) < 0.25, (lin, sampled)


def test_near_the_heaviest_that_flies_they_disagree_and_the_sampled_band_is_reported(vehicle_ctx):
    q, evaluate = lightest_that_does_not_fly(vehicle_ctx, "C")
    lin, sampled, y, flies = compare(vehicle_ctx, "C", q, evaluate=evaluate)
    assert 0.0 < flies.mean() < 0.5, flies.mean()    # the nominal pack does not fly, some draws do
    assert sampled > 0.0 and abs(lin / sampled - 1) > 0.25, (lin, sampled)
    import pandas as pd

    rows = pd.DataFrame({"wing": "C", "capacity_mAh": q, "objective": "max_lift",
                         "max_net_lift_N": 0.0, "discharge_time_s": 0.0, "endurance_s": y,
                         "flies": flies})
    s = summarise(rows, n_resamples=200, seed=1).iloc[0]
    assert s["endurance_s_std"] == pytest.approx(sampled)
    assert s["p_flies"] == pytest.approx(flies.mean())
    assert s["endurance_s_q95"] > 0.0 == s["endurance_s_q05"]
