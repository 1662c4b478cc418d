"""The three-level design on the fast path: a held wing's table serves every servo-and-geartrain
draw without a cycle solve (wing B on the tests' reduced box, the synthetic lab's parameters)."""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.simulation import tradespace
from fwav_ident.uncertainty.distribution import Block
from fwav_ident.uncertainty.propagation import TRIM_OUTPUTS, Design, nested_draws, propagate_wing
from fwav_ident.uncertainty.sampler import JointSampler

pytestmark = pytest.mark.slow


def _block(key, values, rel):
    names = list(rel)
    sd = np.array([rel[n] * values[n] for n in names])
    return Block(key, key, "g", "f", dict(values), normal=names,
                 mean=np.array([values[n] for n in names]), cov=np.diag(sd**2))


def test_held_wing_serves_every_servo_draw_without_cycle_solves(vehicle_ctx):
    ctx = vehicle_ctx
    blocks = [_block("servo", ctx.servo, {"i0": 0.03, "k_tau": 0.03, "a1": 0.02}),
              _block("geartrain", ctx.geartrain, {"p0": 0.05}),
              _block("battery", ctx.battery, {"ocv_c0": 0.005, "K1": 0.05})]
    design = Design(0, 2, 2, ("B",), (400, 500), ("max_lift", "endurance"))
    wings, servos, batteries = nested_draws(JointSampler(blocks, seed=3), "B", design)
    table = tradespace.build_table(ctx, "B")
    rows, counts = propagate_wing(ctx, "B", 0, wings[0], servos, batteries, design, table=table)
    assert counts["cycle_solves"] == 0               # every table re-derived from the held one
    assert len(rows) == design.n_draws * 4 and design.n_draws == 4
    assert sorted({r["draw"] for r in rows}) == [0, 1, 2, 3]
    for r in rows:
        assert r["flies"] == 1.0 and r["endurance_s"] > 0
        assert all(np.isfinite(r[k]) for k in TRIM_OUTPUTS)
    # the servo draws move the discharge (current), the battery draws too: four distinct values
    t = {r["draw"]: r["discharge_time_s"] for r in rows
         if r["capacity_mAh"] == 400 and r["objective"] == "endurance"}
    assert len(set(np.round(list(t.values()), 6))) == 4
