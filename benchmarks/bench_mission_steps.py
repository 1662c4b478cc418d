"""Adaptive vs uniform mission steps on one wing: steps, end times, invariant 3, mission cost.

For each case of ``--cases`` (default wing C at 400 and 1400 mAh, both objectives; the synthetic
lab's servo, geartrain and battery) the trade space's fast path (the wing's trim curves over the
voltage on the surrogate, then the missions on them with their direct verification solves) is run
to the cutoff with

* uniform steps of ``mission.dt_s`` (``max_dV_frac = None``, the step before this release),
* the adaptive step of config/mission.yaml (``mission.step``),
* with ``--fine``: uniform fine steps (``--fine`` seconds, no verification).

Printed per case and step rule: steps, shortest step, mission wall time (the table and curves are
shared and printed once), discharge and endurance times, verification solves, the step pairs that
break invariant 3 (``validation/invariants.py``: lift change > 1 % at an unchanged active set) and
the largest lift change at an unchanged active set. Nothing is asserted.

Usage::

    nice -n 10 .venv/bin/python benchmarks/bench_mission_steps.py [--box reduced|config]
        [--wing C] [--capacities 400,1400] [--fine 0.25]
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np

from fwav_ident.simulation import tradespace
from fwav_ident.simulation.mission import run_mission, step_settings
from fwav_ident.simulation.trimtable import CurveTrimmer
from fwav_ident.validation.invariants import lift_jumps

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_vehicle import context  # noqa: E402


def _largest_same_key_change(h) -> float:
    lift = np.asarray(h["lift_N"], dtype=float)
    key = [f"{s}|{a}" for s, a in zip(h["status"], h["active"], strict=True)]
    rel = np.abs(np.diff(lift)) / np.abs(lift[:-1])
    same = np.array([key[k] == key[k + 1] for k in range(len(key) - 1)], dtype=bool)
    return float(rel[same].max()) if same.any() else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--box", choices=("reduced", "config"), default="reduced")
    ap.add_argument("--wing", default="C")
    ap.add_argument("--capacities", default="400,1400")
    ap.add_argument("--fine", type=float, default=0.0, help="uniform fine step [s] (0: skip)")
    args = ap.parse_args()
    ctx = context(args.box)
    caps = [int(c) for c in args.capacities.split(",")]
    objs = ["max_lift", "endurance"]
    t0 = time.perf_counter()
    sur = tradespace.surrogate(ctx, tradespace.build_table(ctx, args.wing), args.wing)
    volts, curves = tradespace.wing_curves(ctx, args.wing, sur, caps, objs)
    setup = time.perf_counter() - t0
    print(f"== wing {args.wing} ({args.box} box): table and trim curves {setup:.1f} s wall "
          "(shared by the wing's cases) ==")
    adaptive = step_settings(ctx.settings(), ctx.mission)
    rules = {"uniform": dataclasses.replace(adaptive, max_dV_frac=None), "adaptive": adaptive}
    if args.fine > 0:
        rules[f"fine {args.fine:g} s"] = dataclasses.replace(adaptive, dt_s=args.fine,
                                                            max_dV_frac=None)
    total = dict.fromkeys(rules, 0.0)
    for q in caps:
        for obj in objs:
            c = ctx.constraints(obj, ctx.weight_N(args.wing, q))
            res = curves[(obj, None if obj == "max_lift" else q)]
            for name, settings in rules.items():
                fine = name.startswith("fine")
                # as tradespace.run_case on a trim curve: verified at the curve's verify_move
                settings = dataclasses.replace(settings, verify_move=float(
                    ctx.mission.get("trim_curve", {}).get("verify_move", 0.25)))
                verify = None if fine else tradespace.make_solver(ctx, ctx.wing(args.wing))
                t1 = time.perf_counter()
                out = run_mission(None, ctx.pack(q), ctx.bounds, c, settings, verify=verify,
                                  trimmer=CurveTrimmer(volts, res, c))
                wall = time.perf_counter() - t1
                r = {"n_steps": out.n_steps, "discharge_time_s": out.discharge_time_s,
                     "endurance_s": out.endurance_s, "history": out.history,
                     "n_verified": int(np.sum(out.history["verified"]))}
                total[name] += wall
                h = r["history"]
                dt = np.diff(np.asarray(h["t_s"], dtype=float))
                print(f"  {q:5d} mAh {obj:9s} {name:10s}: {r['n_steps']:5d} steps (shortest "
                      f"{dt.min():.3f} s), wall {wall:6.2f} s, discharge "
                      f"{r['discharge_time_s']:8.2f} s, endurance {r['endurance_s']:8.2f} s, "
                      f"verified {r['n_verified']:2d}, invariant-3 pairs "
                      f"{len(lift_jumps(h, 0.01)):3d}, largest same-key lift change "
                      f"{100 * _largest_same_key_change(h):.2f} %")
    print("  missions' wall time: " + ", ".join(f"{k} {v:.1f} s" for k, v in total.items()))


if __name__ == "__main__":
    main()
