"""The fast path's surrogate against direct cycles: grid parametrisation and field normalisation.

For one wing and one surrogate grid (config/mission.yaml's, or ``--nodes``/``--domain``/
``--f-lo`` overriding it) prints the table's cost (cycle solves, CPU seconds) and, for each
normalisation variant of :data:`fwav_ident.simulation.surrogate.NORMALISATION`, the largest and
95th-percentile error of every interpolated field against the exact unsaturated cycle of each
point (:class:`~fwav_ident.simulation.surrogate.DirectWithinBandwidth`), and the error of the
saturation voltage ``V_sat`` on its own.

Points: uniform in the trim box (``mission.trim``, with ``--f-lo``), kept where the commanded
Strouhal number ``f e sin(A) / U`` lies in the surrogate's domain (rejection) on a Strouhal axis,
each at a voltage uniform between the cutoff and full charge. Compared: rows where both
evaluators have a converged feasible cycle (``ok``), and separately rows where both also admit
the command at that voltage (``margin >= 0``). Nothing is asserted; CPU times are printed
(the machine may be shared).

Usage::

    .venv/bin/python benchmarks/bench_surrogate_norm.py [--wing D] [--points 200]
        [--nodes 4,4,4,4] [--domain 0.28,0.42] [--f-lo 2.0] [--axis strouhal|airspeed]
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import io
import time

import numpy as np
from bench_vehicle import context

from fwav_ident.simulation import tradespace
from fwav_ident.simulation.surrogate import NORMALISATION, Surrogate

FIELDS = ("lift_N", "thrust_N", "drag_N", "mean_current_A", "mean_current_sq_A2", "mean_power_W",
          "torque_peak_Nm", "strouhal", "achieved_amplitude_rad")


def variants(quick=False):
    """Normalisation variants: the shipped one and single-field changes of it."""
    base = dict(NORMALISATION)
    out = {"none": {}, "shipped": base}
    if quick:
        return out
    for name, change in (
            ("forces / (f sinA)^2", {k: ((0, 2, 2), False) for k in ("lift_N", "thrust_N")}),
            ("lift / (f sinA^2)", {"lift_N": ((0, 1, 2), False)}),
            ("drag none", {"drag_N": ((0, 0, 0), False)}),
            ("current / (f sinA)", {k: ((0, 1, 1), False)
                                    for k in ("mean_current_A", "mean_power_W")}),
            ("current / (f sinA)^2", {k: ((0, 2, 2), False)
                                      for k in ("mean_current_A", "mean_power_W")}),
            ("current log", {k: ((0, 0, 0), True) for k in ("mean_current_A", "mean_power_W")}),
            ("v_sat / (f sinA)", {"v_sat": ((0, 1, 1), False)}),
            ("v_sat / (f A) log", {"v_sat": ((0, 1, 1), True)}),
            ("v_sat log", {"v_sat": ((0, 0, 0), True)}),
            ("torque / (f^2 sinA)", {"torque_peak_Nm": ((0, 2, 1), False)})):
        out[name] = {**base, **change}
    return out


def draw(ctx, grid, n, rng):
    """``n`` points uniform in the box (inside the Strouhal domain on a Strouhal axis)."""
    b = ctx.bounds
    rows = []
    while len(rows) < n:
        X = b.unscale(rng.random((4 * n, 4)))
        if grid.excursion_m is not None:
            st = X[:, 2] * grid.excursion_m * np.sin(X[:, 3]) / X[:, 0]
            X = X[(st >= grid.axes[0][0]) & (st <= grid.axes[0][-1])]
        rows.extend(X)
    return np.array(rows[:n])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--box", choices=("reduced", "config"), default="config")
    ap.add_argument("--wing", default="D")
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--nodes", default="", help="St(or U),body,f,A node counts")
    ap.add_argument("--domain", default="", help="commanded Strouhal domain lo,hi")
    ap.add_argument("--axis", choices=("strouhal", "airspeed", "config"), default="config")
    ap.add_argument("--f-lo", type=float, default=0.0)
    ap.add_argument("--seed", type=int, default=20261218)
    ap.add_argument("--worst", type=int, default=0, help="print the worst points")
    ap.add_argument("--quick", action="store_true", help="only the shipped and no normalisation")
    args = ap.parse_args()
    ctx = context(args.box)
    m = copy.deepcopy(dict(ctx.mission))
    s = m["surrogate"]
    if args.axis != "config":
        s["airspeed_axis"] = args.axis
    if args.domain:
        s["strouhal_domain"] = [float(x) for x in args.domain.split(",")]
    if args.nodes:
        c = [int(x) for x in args.nodes.split(",")]
        first = "strouhal" if s.get("airspeed_axis") == "strouhal" else "airspeed_m_s"
        s["nodes"] = {first: c[0], "body_angle_rad": c[1], "flap_frequency_Hz": c[2],
                      "amplitude_rad": c[3]}
        if first == "strouhal":
            s["nodes"]["airspeed_m_s"] = c[0]
    if args.f_lo > 0:
        m["trim"]["flap_frequency_Hz"] = {**m["trim"]["flap_frequency_Hz"], "lo": args.f_lo}
    ctx = dataclasses.replace(ctx, mission=m)
    grid = ctx.wing_grid(args.wing)
    c0 = time.process_time()
    table = tradespace.build_table(ctx, args.wing, stream=io.StringIO())
    c_tab = time.process_time() - c0
    print(f"== wing {args.wing}: grid {grid.shape} ({grid.size} nodes) axis "
          f"{s.get('airspeed_axis', 'airspeed')} {grid.axes[0][0]:.3f}-{grid.axes[0][-1]:.3f}, "
          f"f {grid.axes[2][0]}-{grid.axes[2][-1]} Hz; table {table.n_solves} cycle solves, "
          f"cpu {c_tab:.1f} s ==")
    rng = np.random.default_rng(args.seed)
    X = draw(ctx, grid, args.points, rng)
    lo, hi = tradespace.voltage_range(ctx)
    V = rng.uniform(lo, hi, len(X))
    direct = tradespace.direct_points(ctx, args.wing)
    c0 = time.process_time()
    D = [direct(x[None], v) for x, v in zip(X, V, strict=True)]
    where = " and the Strouhal domain" if grid.excursion_m else ""
    print(f"  {len(X)} points uniform in the box{where}, voltages uniform {lo:.2f}-{hi:.2f} V;"
          f" direct cpu {time.process_time() - c0:.1f} s")
    d = {k: np.array([r[k][0] for r in D]) for k in D[0]}
    w_min = ctx.weight_N(args.wing, min(ctx.mission["tradespace"]["capacities_mAh"]))
    vsat_d = V * (1 - d["bandwidth_margin"])
    for name, norm in variants(args.quick).items():
        sur = Surrogate(table, grid, ctx.servo, ctx.min_ratio, "cubic", within_bandwidth=True,
                        normalisation=norm)
        S = [sur(x[None], v) for x, v in zip(X, V, strict=True)]
        f = {k: np.array([r[k][0] for r in S]) for k in S[0]}
        ok = d["ok"] & f["ok"]
        adm = ok & (d["margin"] >= 0) & (f["margin"] >= 0)
        vsat_f = V * (1 - f["bandwidth_margin"])
        line = []
        for k in FIELDS:
            ref = np.abs(d["lift_N"]) if k in ("thrust_N", "drag_N") else np.abs(d[k])
            e = np.abs(f[k] - d[k]) / ref
            line.append(f"{k.split('_')[0] if k != 'mean_current_sq_A2' else 'I2'}"
                        f"{'/L' if k in ('thrust_N', 'drag_N') else ''} "
                        f"{np.max(e[ok]) * 100:.2f}|{np.max(e[adm]) * 100:.2f}")
        big = np.abs(d["lift_N"]) >= 0.5 * w_min
        e = {k: np.abs(f[k] - d[k]) / np.abs(d["lift_N" if k == "thrust_N" else k])
             for k in ("lift_N", "thrust_N", "mean_current_A")}
        line.append(" | |L| >= W/2: " + ", ".join(
            f"{k.split('_')[0]} {np.max(e[k][ok & big]) * 100:.2f}|"
            f"{np.max(e[k][adm & big]) * 100:.2f}"
            for k in e) + f" (n {int(np.sum(ok & big))}|{int(np.sum(adm & big))})")
        if args.worst and name == "shipped":
            ei = e["mean_current_A"] + e["lift_N"] + e["thrust_N"]
            for i in np.argsort(np.where(adm, ei, -1))[::-1][:args.worst]:
                Q, _ = grid.to_grid(X[i:i + 1])
                print(f"     worst: q={np.round(Q[0], 3)} U={X[i, 0]:.2f} V={V[i]:.2f} "
                      f"lift {d['lift_N'][i]:.3f}/{f['lift_N'][i]:.3f} current "
                      f"{d['mean_current_A'][i]:.3f}/{f['mean_current_A'][i]:.3f} V_sat "
                      f"{vsat_d[i]:.2f}/{vsat_f[i]:.2f} margin {d['margin'][i]:.3f}")
        ev = np.abs(vsat_f - vsat_d)
        print(f"  {name:32s} ok {ok.sum()} admit {adm.sum()} disagree "
              f"{int(np.sum(d['ok'] != f['ok']))} adm-disagree "
              f"{int(np.sum((d['ok'] & (d['margin'] >= 0)) != (f['ok'] & (f['margin'] >= 0))))}")
        print("     max % (ok|admit): " + ", ".join(line))
        print(f"     V_sat: max {np.max(ev[ok]):.4f} V "
              f"({np.max(ev[ok] / vsat_d[ok]) * 100:.2f} %), "
              f"95th {np.percentile(ev[ok], 95):.4f} V, interpolated below the true one by up to "
              f"{max(0.0, np.max((vsat_d - vsat_f)[ok])):.4f} V")


if __name__ == "__main__":
    main()
