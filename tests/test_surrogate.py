"""The fast path's surrogate against direct solves of the real aeroelastic cycle (wing C, the
synthetic lab's servo, geartrain and battery; the ``vehicle_ctx`` fixture of tests/conftest.py).
"""

from __future__ import annotations

import copy
import dataclasses
import io

import numpy as np
import pytest

from fwav_ident.simulation import tradespace
from fwav_ident.simulation.bandtable import BandwidthTable
from fwav_ident.simulation.surrogate import Grid, Surrogate
from fwav_ident.simulation.trim import REDUCED_SURROGATE_STATED

#: Stated error of the surrogate (docs/mission.md): lift and thrust (normalised by the lift) 0.5 %,
#: current 1 %.
TOL = {"lift": 0.005, "thrust_over_lift": 0.005, "current": 0.01}


def _ctx(vehicle_ctx, nodes, method):
    m = copy.deepcopy(dict(vehicle_ctx.mission))
    m["surrogate"] = {**m["surrogate"], "nodes": nodes, "method": method}
    return dataclasses.replace(vehicle_ctx, mission=m)


def _references(ctx):
    table = tradespace.new_table(ctx, ctx.wing("C"))
    for key, point in tradespace.nodes(ctx.grid):
        table.entry(key, point)
    return table


def test_grid_and_nodes_are_reproduced_exactly(vehicle_ctx):
    ctx = _ctx(vehicle_ctx, {"airspeed_m_s": 2, "body_angle_rad": 2, "flap_frequency_Hz": 2,
                             "amplitude_rad": 2}, "linear")
    grid = ctx.grid
    assert grid.shape == (2, 2, 2, 2) and grid.size == 16
    with pytest.raises(ValueError, match="ascending"):
        Grid(((1.0, 0.5), (0, 1), (0, 1), (0, 1)), {})
    log = io.StringIO()
    table = tradespace.build_table(ctx, "C", stream=log)  # the workflow's table, with progress
    assert "cycle table wing C" in log.getvalue() and "16/16 cycles" in log.getvalue()
    sur = tradespace.surrogate(ctx, table)
    v = table.reference_V
    X = np.array([[grid.point(k)[n] for n in ("airspeed_m_s", "body_angle_rad",
                                                 "flap_frequency_Hz", "amplitude_rad")]
                  for k in grid.keys])
    y = sur(X, v)
    for r, k in enumerate(grid.keys):
        a = table(k, grid.point(k), v)
        assert y["lift_N"][r] == pytest.approx(a.lift_N, rel=1e-12)
        assert y["mean_current_A"][r] == pytest.approx(a.mean_current_A, rel=1e-12)
    # a point outside the grid is infeasible; saving and loading keeps the answers
    assert not sur(X[:1] + [[100.0, 0, 0, 0]], v)["ok"][0]
    again = Surrogate(BandwidthTable.from_arrays(table.to_arrays()), grid, ctx.servo)
    mid = X.mean(axis=0, keepdims=True)
    assert again(mid, v)["lift_N"][0] == sur(mid, v)["lift_N"][0]
    with pytest.raises(ValueError, match="method"):
        Surrogate(table, grid, ctx.servo, method="spline")


def test_frequency_nodes_uniform_in_a_power_of_the_frequency(vehicle_ctx):
    """``frequency_power`` p: the frequency nodes are uniform in ``f^p`` (``ln f`` for 0) over the
    same bounds, a node's point carries its frequency in Hz, ``to_grid`` inverts it, and the
    shipped p = 0.5 puts the nodes closer together at low frequency."""
    b = vehicle_ctx.bounds
    nodes = {"airspeed_m_s": 2, "body_angle_rad": 2, "flap_frequency_Hz": 6, "amplitude_rad": 2}
    lo, hi = b.lo[2], b.hi[2]
    for p, coord in ((1.0, lambda f: f), (0.5, np.sqrt), (0.0, np.log)):
        grid = Grid.from_config(b, nodes, frequency_power=p)
        f = np.array([grid.point((0, 0, k, 0))["flap_frequency_Hz"] for k in range(6)])
        assert f[0] == pytest.approx(lo, rel=1e-12) and f[-1] == pytest.approx(hi, rel=1e-12)
        assert np.allclose(np.diff(coord(f)), (coord(hi) - coord(lo)) / 5, rtol=1e-9)
        X = np.array([[grid.point(k)[n] for n in ("airspeed_m_s", "body_angle_rad",
                                                     "flap_frequency_Hz", "amplitude_rad")]
                      for k in grid.keys])
        Q, _ = grid.to_grid(X)
        assert np.allclose(Q[:, 2], [grid.axes[2][k[2]] for k in grid.keys], rtol=1e-12)
        if p < 1:
            assert np.all(np.diff(np.diff(f)) > 0)      # node spacing grows with the frequency
    with pytest.raises(ValueError, match="frequency_power"):
        Grid.from_config(b, nodes, frequency_power=1.5)


@pytest.mark.slow
def test_surrogate_within_stated_error_at_200_random_points(vehicle_ctx):
    """200 random points of the reduced box inside the surrogate's Strouhal domain, at the
    full-charge voltage: cubic interpolation (not-a-knot ends) on a commanded-Strouhal axis
    (4 x 4 x 4 x 4 nodes, 256 against the 448 the airspeed axis needed; drag normalised by
    ``U^2``, current by ``f sin A``, surrogate.NORMALISATION) of the within-bandwidth table
    against each point's own exact unsaturated cycle. Points are drawn uniformly in the box and
    kept where the commanded Strouhal number lies in the domain (every admissible trim does: the
    achieved Strouhal number of an unsaturated cycle is the commanded one). Thrust crosses zero
    along the steady-flight manifold, so its error is normalised by the lift: that is the error
    of the force balance ``T = D`` and ``L`` the trim solves (relative to the drag it is printed
    by the benchmark). Measured: lift 0.11 %, thrust/lift 0.06 %, current 0.21 % at the worst
    of the 199 admitted points (the airspeed axis on 7 x 4 x 4 x 4 nodes: 0.27 / 0.20 / 0.21 %)."""
    ctx = _ctx(vehicle_ctx, REDUCED_SURROGATE_STATED["nodes"], REDUCED_SURROGATE_STATED["method"])
    m = copy.deepcopy(dict(ctx.mission))
    m["surrogate"].update(copy.deepcopy(REDUCED_SURROGATE_STATED))
    ctx = dataclasses.replace(ctx, mission=m)
    grid = ctx.wing_grid("C")
    assert grid.shape == (4, 4, 4, 4) and grid.excursion_m == pytest.approx(2 * 0.56)
    table = tradespace.new_table(ctx, ctx.wing("C"))
    for key, point in tradespace.nodes(grid):
        table.entry(key, point)
    sur = tradespace.surrogate(ctx, table, "C")
    direct = tradespace.direct_points(ctx, "C")
    X = ctx.bounds.unscale(np.random.default_rng(20261217).random((2000, 4)))
    st = X[:, 2] * grid.excursion_m * np.sin(X[:, 3]) / X[:, 0]
    X = X[(st >= grid.axes[0][0]) & (st <= grid.axes[0][-1])][:200]
    assert len(X) == 200
    v = tradespace.voltage_range(ctx)[1] - 0.05
    d, s = direct(X, v), sur(X, v)
    assert np.array_equal(d["ok"], s["ok"])
    # outside the Strouhal domain the surrogate admits nothing
    assert not sur(X[:1] * [[2.0, 1, 1, 1]], v)["ok"][0]
    # the within-bandwidth surrogate's values are the exact unsaturated cycles: compare where
    # both are admissible at v (the servo follows the command), and the margin itself
    ok = d["ok"] & (d["margin"] >= 0) & (s["margin"] >= 0)
    assert ok.sum() >= 50
    assert np.max(np.abs(s["bandwidth_margin"] - d["bandwidth_margin"])[d["ok"]]) < 0.01
    err = {"lift": np.abs(s["lift_N"] - d["lift_N"]) / np.abs(d["lift_N"]),
           "thrust_over_lift": np.abs(s["thrust_N"] - d["thrust_N"]) / np.abs(d["lift_N"]),
           "current": np.abs(s["mean_current_A"] - d["mean_current_A"]) / d["mean_current_A"]}
    for name, tol in TOL.items():
        assert np.max(err[name][ok]) < tol, (name, np.max(err[name][ok]))
    # the achieved Strouhal number is the commanded one (unsaturated cycles)
    assert np.allclose(s["strouhal"][ok], (X[:, 2] * grid.excursion_m * np.sin(X[:, 3])
                                           / X[:, 0])[ok], rtol=1e-6)


def test_corrected_surrogate_takes_the_exact_values_at_its_point(vehicle_ctx):
    """Zeroth-order model management (surrogate.Corrected, the fast path's re-trim at a failed
    verification): shifted by the exact-minus-surrogate differences at a point, the surrogate
    returns the exact within-bandwidth values there (lift, current, a lower saturation margin),
    its derivatives are the surrogate's, and elsewhere it moves by the same constants."""
    from fwav_ident.simulation.surrogate import Corrected, DirectWithinBandwidth, correction

    ctx = _ctx(vehicle_ctx, {"airspeed_m_s": 2, "body_angle_rad": 2, "flap_frequency_Hz": 2,
                             "amplitude_rad": 2}, "linear")
    sur = tradespace.surrogate(ctx, tradespace.build_table(ctx, "C"))
    exact = DirectWithinBandwidth(sur.table, ctx.servo, ctx.bounds.fixed, ctx.min_ratio)
    v = tradespace.voltage_range(ctx)[1] - 0.05
    X = ctx.bounds.unscale(np.random.default_rng(7).random((40, 4)))
    s, d = sur(X, v), exact(X, v)
    i = int(np.flatnonzero(s["ok"] & d["ok"])[0])
    x = X[i:i + 1]
    shift = correction(sur, exact, x, v)
    cor = Corrected(sur, shift)
    c = cor(x, v)
    for name in ("lift_N", "thrust_N", "mean_current_A", "mean_power_W"):
        assert c[name][0] == pytest.approx(d[name][i], rel=1e-12, abs=1e-12)
        assert abs(s[name][i] - d[name][i]) > 0  # the linear 16-node surrogate is off there
    if shift["bandwidth_margin"] < 0:
        assert c["bandwidth_margin"][0] == pytest.approx(d["bandwidth_margin"][i], abs=1e-12)
    assert c["margin"][0] <= s["margin"][i] + 1e-15
    other = X[i + 1:i + 2]
    assert cor(other, v)["lift_N"][0] == pytest.approx(sur(other, v)["lift_N"][0]
                                                       + shift["lift_N"], rel=1e-12)
    vals, grads = cor.jacobian(x, v)
    _, g0 = sur.jacobian(x, v)
    assert vals["lift_N"][0] == pytest.approx(c["lift_N"][0], rel=1e-12)
    assert np.array_equal(grads["lift_N"], g0["lift_N"])
