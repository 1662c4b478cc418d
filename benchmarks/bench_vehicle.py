"""Vehicle-model benchmarks: one cycle, fast vs direct missions, the whole trade space.

Prints (nothing is asserted):

1. wall time of one converged flapping cycle (FD structure) with the vehicle.yaml options and with
   the mission's ``cycle_overrides``, and their difference in lift and current;
2. stated error of the fast path's table (simulation/bandtable.py) against direct solves, above
   each trim point's saturation voltage (exact reuse) and between saturated voltage nodes;
3. full missions by the direct path (cycle in every step and trim iteration) and the fast path
   (bandwidth table) for at least two cases: wall times, cycle solves, ratio, the differences in
   discharge time, endurance, mean lift, mean current and final SOC, and the per-step differences
   in lift, current and SOC; the fast path's cost is given both stand-alone (its own table, built
   during the mission) and amortised (one table serves the 30 cases of a wing);
4. the whole trade space (wings x capacities x objectives of config/mission.yaml) through
   Snakemake on 2 cores in a scratch directory, with synthetic-truth parameter files.

Usage::

    .venv/bin/python benchmarks/bench_vehicle.py [--lattice reduced|config] [--skip-tradespace]
        [--cases B:400:max_lift,C:500:endurance] [--cores 2]

``--lattice reduced`` (default) runs the direct full missions on the 20-point lattice of
tests/test_tradespace.py (the direct path on the 330-point production lattice takes 5-8 s per
mission step); ``config`` uses config/mission.yaml's lattice.
"""

from __future__ import annotations

import argparse
import copy
import json
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from fwav_ident.models.cycle import CycleInput, solve_cycle
from fwav_ident.simulation import tradespace
from fwav_ident.simulation.trim import REDUCED_TRIM
from fwav_ident.synth.discharge import TRUTH as BATTERY
from fwav_ident.synth.dynamometer import TRUTH as SERVO
from fwav_ident.synth.geartrain import TRUTH as GEARTRAIN

REPO = Path(__file__).resolve().parents[1]


def context(lattice: str) -> tradespace.Context:
    vehicle = yaml.safe_load((REPO / "config/vehicle.yaml").read_text())["vehicle"]
    mission = copy.deepcopy(yaml.safe_load((REPO / "config/mission.yaml").read_text())["mission"])
    if lattice == "reduced":
        mission["trim"] = copy.deepcopy(REDUCED_TRIM)
    return tradespace.Context(servo=SERVO, geartrain=GEARTRAIN, battery=BATTERY, n_s=2,
                              vehicle=vehicle, mission=mission)


def bench_cycle(ctx) -> None:
    wing = ctx.wing("C")
    points = [(4.5, 0.35, 4.0, 0.436, 8.0), (5.5, 0.5, 4.5, 0.436, 7.2), (6.5, 0.35, 5.0, 0.35, 6.5)]
    print("== one converged flapping cycle (wing C, FD structure) ==")
    res = {}
    for label, opt in (("vehicle.yaml options", ctx.cycle_options(**{
            k: v for k, v in yaml.safe_load((REPO / "config/vehicle.yaml").read_text())["vehicle"]
            ["cycle"].items() if k in ("n_strips", "n_steps", "tolerance", "max_iter")})),
            ("mission cycle_overrides", ctx.cycle_options())):
        t0 = time.perf_counter()
        with np.errstate(all="ignore"):
            out = [solve_cycle(CycleInput(*p), wing, SERVO, GEARTRAIN, opt) for p in points]
        dt = (time.perf_counter() - t0) / len(points)
        res[label] = out
        print(f"  {label:24s}: {dt * 1e3:7.1f} ms per cycle  (n_strips={opt['n_strips']}, "
              f"n_steps={opt['n_steps']}, tol={opt['tolerance']:g}, converged "
              f"{sum(r.converged for r in out)}/{len(out)})")
    a, b = res.values()
    for p, ra, rb in zip(points, a, b, strict=True):
        print(f"    U={p[0]} f={p[2]} V={p[4]}: lift {ra.lift_N:.3f} vs {rb.lift_N:.3f} N "
              f"({(rb.lift_N / ra.lift_N - 1) * 100:+.1f} %), current {ra.mean_current_A:.3f} vs "
              f"{rb.mean_current_A:.3f} A ({(rb.mean_current_A / ra.mean_current_A - 1) * 100:+.1f} %)")


def bench_table_error(ctx, wing: str = "B") -> None:
    """Stated error of the fast path's table: exact region and saturated nodes vs direct solves."""
    table = tradespace.new_table(ctx, ctx.wing(wing))
    direct = tradespace.make_solver(ctx, ctx.wing(wing))
    names = ("lift_N", "mean_current_A", "mean_power_W", "strouhal")
    worst = {"exact": dict.fromkeys(names, 0.0), "saturated": dict.fromkeys(names, 0.0)}
    count = {"exact": 0, "saturated": 0}
    for key in ctx.space.keys:
        point = ctx.space.point(key)
        p = table.entry(key, point)
        volts = ([("exact", v) for v in np.linspace(p.v_sat + 0.01, table.reference_V - 0.05, 2)]
                 if np.isfinite(p.v_sat) else [])
        volts += [("saturated", min(p.v_sat, table.reference_V) - table.dV * m) for m in (0.5, 1.5, 2.5)]
        for region, v in volts:
            t, d = table(key, point, v), direct(point, v)
            if not (t.feasible and d.feasible) or v < table.entry(key, point).volts[0]:
                continue
            count[region] += 1
            for n in names:
                worst[region][n] = max(worst[region][n], abs(getattr(t, n) - getattr(d, n))
                                       / max(abs(getattr(d, n)), 1e-9))
    print(f"== fast-path table, wing {wing}, dV = {table.dV} V: max relative error vs direct solves ==")
    for region in ("exact", "saturated"):
        print(f"   {region:9s} ({count[region]:3d} comparisons): "
              + ", ".join(f"{k} {v * 100:.3f} %" for k, v in worst[region].items()))


def _summary(rec):
    h = rec["history"]
    return {"discharge": rec["discharge_time_s"], "endurance": rec["endurance_s"],
            "lift": float(np.nanmean(h["lift_N"])), "current": float(np.nanmean(h["mean_current_A"])),
            "soc_end": h["soc"][-1], "steps": rec["n_steps"]}


def per_step(direct, fast, tol=0.02) -> dict[str, tuple[float, float]]:
    """Per quantity: largest relative step difference and the fraction of steps above ``tol``."""
    n = min(len(direct["history"]["t_s"]), len(fast["history"]["t_s"]))
    out = {}
    for k in ("lift_N", "mean_current_A", "soc"):
        d, f = (np.asarray(r["history"][k][:n], dtype=float) for r in (direct, fast))
        rel = np.abs(f - d) / np.abs(d)
        out[k] = (float(np.nanmax(rel)), float(np.mean(rel > tol)))
    return out


def bench_missions(ctx, cases) -> None:
    print(f"== full missions, direct vs fast (lattice {ctx.space.size} points, dt {ctx.mission['dt_s']} s) ==")
    for wing, q, obj in cases:
        t0 = time.perf_counter()
        direct = tradespace.run_case(ctx, wing, q, obj)
        t_direct = time.perf_counter() - t0
        table = tradespace.new_table(ctx, ctx.wing(wing))
        t0 = time.perf_counter()
        fast = tradespace.run_case(ctx, wing, q, obj, evaluator=table)
        t_fast = time.perf_counter() - t0
        # amortised: the table build time shared by the 30 cases of a wing, plus the march
        t1 = time.perf_counter()
        tradespace.run_case(ctx, wing, q, obj, evaluator=table)
        t_march = time.perf_counter() - t1
        t_amort = t_march + (t_fast - t_march) / 30.0
        d, f = _summary(direct), _summary(fast)
        print(f"  {wing} {q} mAh {obj}: direct {t_direct:7.1f} s ({direct['cycle_solves']} cycles, "
              f"{d['steps']} steps) | fast {t_fast:6.2f} s stand-alone ({fast['cycle_solves']} cycles: "
              f"{table.n_points} reference + {fast['cycle_solves'] - table.n_points} saturated nodes), "
              f"{t_amort:5.2f} s amortised | ratio {t_direct / t_fast:6.1f}x stand-alone, "
              f"{t_direct / t_amort:6.1f}x amortised")
        for k in ("discharge", "endurance", "lift", "current", "soc_end"):
            rel = (f[k] - d[k]) / d[k] * 100 if d[k] else float("nan")
            print(f"      {k:9s}: direct {d[k]:9.3f}  fast {f[k]:9.3f}  ({rel:+.2f} %)")
        for k, (worst, frac) in per_step(direct, fast).items():
            print(f"      per step {k:14s}: max difference {worst * 100:6.2f} %, "
                  f"{frac * 100:5.1f} % of steps above 2 %")


def bench_tradespace(cores: int) -> None:
    work = Path(tempfile.mkdtemp(prefix="fwav_tradespace_"))
    try:
        (work / "results/params").mkdir(parents=True)
        (work / "config").mkdir()
        for name in ("vehicle.yaml", "mission.yaml"):
            shutil.copy(REPO / "config" / name, work / "config" / name)
        for model, vals, consts in (("servo", SERVO, {}), ("geartrain", GEARTRAIN, {}),
                                    ("battery", BATTERY, {"n_s": 2})):
            d = {"schema_version": 1, "model": model, "form": "synthetic-truth",
                 "parameters": {k: {"value": v, "unit": "-"} for k, v in vals.items()},
                 "constants": {k: {"value": v, "unit": "-"} for k, v in consts.items()},
                 "statistics": {"success": True}}
            (work / f"results/params/{model}.json").write_text(json.dumps(d))
        (work / "Snakefile").write_text(
            'configfile: "config/vehicle.yaml"\nconfigfile: "config/mission.yaml"\n'
            f'include: "{REPO}/workflow/rules/vehicle_common.smk"\n'
            f'include: "{REPO}/workflow/rules/vehicle.smk"\n')
        ts = yaml.safe_load((work / "config/mission.yaml").read_text())["mission"]["tradespace"]
        n = len(ts["wings"]) * len(ts["capacities_mAh"]) * len(ts["objectives"])
        print(f"== whole trade space: {n} cases via Snakemake on {cores} cores ({work}) ==")
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-m", "snakemake", "-c", str(cores),
                               "results/sim/tradespace.csv"], cwd=work, capture_output=True,
                              text=True)
        wall = time.perf_counter() - t0
        if proc.returncode:
            print(proc.stdout[-2000:], proc.stderr[-4000:])
        print(f"  wall time {wall:.1f} s ({wall / 60:.2f} min), exit {proc.returncode}")
        cpu = {}
        for b in sorted((work / "benchmarks/results/vehicle").glob("*.tsv")):
            row = dict(zip(*(line.split("\t") for line in b.read_text().splitlines()[:2]), strict=True))
            cpu[b.stem] = float(row["cpu_time"])
            if b.stem.startswith("table_"):
                print(f"  {b.stem}: wall {float(row['s']):.1f} s, cpu {cpu[b.stem]:.1f} s")
        cases = [v for k, v in cpu.items() if k.startswith("case_")]
        total = sum(cpu.values())
        print(f"  case jobs: {len(cases)}, cpu {np.mean(cases):.2f} s each (mean); all benchmarked jobs "
              f"cpu {total:.0f} s -> {total / cores / 60:.2f} min on {cores} free cores "
              f"(the wall time above includes other users' load)")
        print((work / "results/sim/tradespace.csv").read_text() if proc.returncode == 0 else "")
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--lattice", choices=("reduced", "config"), default="reduced")
    ap.add_argument("--cases", default="B:400:max_lift,C:500:endurance")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--skip-tradespace", action="store_true")
    ap.add_argument("--skip-missions", action="store_true")
    args = ap.parse_args()
    ctx = context(args.lattice)
    bench_cycle(ctx)
    bench_table_error(ctx)
    if not args.skip_missions:
        cases = [(w, int(q), o) for w, q, o in (c.split(":") for c in args.cases.split(","))]
        bench_missions(ctx, cases)
    if not args.skip_tradespace:
        bench_tradespace(args.cores)


if __name__ == "__main__":
    main()
