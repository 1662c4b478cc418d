"""Invariant (d) of the continuous trim: a dense search to compare it with (test helper)."""

from __future__ import annotations

import numpy as np


def dense_search(evaluate, bounds, c, V, n=20):
    """Invariant (d): >= 20 points per variable in (body angle, f, A), the airspeed solved for
    T = D at each by bisection; best net lift (max_lift) or least power with L >= W (endurance)."""
    axes = [np.linspace(a, b, n) for a, b in zip(bounds.lo[1:], bounds.hi[1:], strict=True)]
    G = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
    lo, hi = np.full(len(G), bounds.lo[0]), np.full(len(G), bounds.hi[0])

    def g(u):
        v = evaluate(np.column_stack([u, G]), V)
        return v["thrust_N"] - v["drag_N"]

    has = (g(lo) >= 0) & (g(hi) < 0)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        pos = g(mid) >= 0
        lo, hi = np.where(pos, mid, lo), np.where(pos, hi, mid)
    v = evaluate(np.column_stack([lo, G]), V)
    adm = has & v["ok"] & (v["margin"] >= 0) & (v["strouhal"] >= c.strouhal_min) & (
        v["strouhal"] <= c.strouhal_max)
    if c.objective == "max_lift":
        return float(np.max(np.where(adm, v["lift_N"] - c.weight_N, -np.inf)))
    return float(np.min(np.where(adm & (v["lift_N"] >= c.weight_N), v["mean_power_W"], np.inf)))
