"""Vehicle-model benchmarks: one cycle, the surrogate's error, fast vs direct missions, the
invariants, the whole trade space.

Prints (nothing is asserted; the machine may be shared, so CPU times are printed beside the wall
times):

1. wall time of one converged flapping cycle (FD structure) with the vehicle.yaml options and with
   the mission's ``cycle_overrides``, and their difference in lift and current;
2. the surrogate (simulation/surrogate.py) against direct solves at ``--points`` random points
   inside the trim bounds and random voltages between the cutoff and full charge: lift, current,
   and thrust normalised by the lift (and by the drag);
3. full missions by the fast path (the trim curves over the voltage on the surrogate, then the
   mission on them) and, unless ``--max-time 0``, the direct path (the continuous trim on direct
   solves at every step) for two cases: wall and CPU times, ratio, the differences in the trim
   objective and the end times;
4. invariants (a)-(d) on the fast path (the curves and the missions of ``--cases``);
5. the whole trade space (wings x capacities x objectives of config/mission.yaml) through
   Snakemake on 2 cores in a scratch directory, with synthetic-truth parameter files.

Usage::

    .venv/bin/python benchmarks/bench_vehicle.py [--box reduced|config] [--skip-tradespace]
        [--cases B:400:max_lift,C:500:endurance] [--cores 2] [--points 200] [--max-time 7200]
        [--direct-time 20]

``--box reduced`` (default) runs on the reduced trim box and surrogate grid of the tests
(simulation/trim.py ``REDUCED_TRIM``); ``config`` uses config/mission.yaml's.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
import io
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
from fwav_ident.simulation.mission import run_mission
from fwav_ident.simulation.trim import REDUCED_SURROGATE, REDUCED_TRIM, trim
from fwav_ident.simulation.trimtable import CurveTrimmer
from fwav_ident.synth.discharge import TRUTH as BATTERY
from fwav_ident.synth.dynamometer import TRUTH as SERVO
from fwav_ident.synth.geartrain import TRUTH as GEARTRAIN

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "tests"))
from dense_search import dense_search  # noqa: E402  (the tests' invariant (d) helper)


def context(box: str, reduced_surrogate=REDUCED_SURROGATE) -> tradespace.Context:
    """The synthetic lab's truths with the shipped config; ``box="reduced"``: the tests' reduced
    trim box with ``reduced_surrogate``'s grid."""
    vehicle = yaml.safe_load((REPO / "config/vehicle.yaml").read_text())["vehicle"]
    mission = copy.deepcopy(yaml.safe_load((REPO / "config/mission.yaml").read_text())["mission"])
    if box == "reduced":
        mission["trim"] = copy.deepcopy(REDUCED_TRIM)
        mission["surrogate"].update(copy.deepcopy(reduced_surrogate))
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


def filled_table(ctx, wing):
    t0, c0 = time.perf_counter(), time.process_time()
    table = tradespace.build_table(ctx, wing)
    print(f"  table of wing {wing}: {ctx.wing_grid(wing).size} grid nodes "
          f"{ctx.wing_grid(wing).shape}, {table.n_solves} cycle solves, "
          f"wall {time.perf_counter() - t0:.1f} s, cpu {time.process_time() - c0:.1f} s")
    return table


#: The previous release's shipped grid (airspeed axis, 5 x 4 x 4 x 4 over U 3-12 m/s, f 3-8 Hz):
#: its table cost is printed beside the current one's (``--box config``).
PREVIOUS_GRID = {"surrogate": {"nodes": {"airspeed_m_s": 5, "body_angle_rad": 4,
                                         "flap_frequency_Hz": 4, "amplitude_rad": 4},
                               "airspeed_axis": "airspeed"},
                 "flap_frequency_Hz": {"lo": 3.0, "hi": 8.0}}


def previous_table_cost(ctx, wing) -> None:
    """CPU time of the previous release's table of ``wing`` (:data:`PREVIOUS_GRID`)."""
    m = copy.deepcopy(dict(ctx.mission))
    m["surrogate"].update(copy.deepcopy(PREVIOUS_GRID["surrogate"]))
    m["trim"]["flap_frequency_Hz"] = dict(PREVIOUS_GRID["flap_frequency_Hz"])
    old = dataclasses.replace(ctx, mission=m)
    c0 = time.process_time()
    table = tradespace.build_table(old, wing, stream=io.StringIO())
    print(f"  previous grid {old.wing_grid(wing).shape} (airspeed axis, f 3-8 Hz) of wing {wing}: "
          f"{table.n_solves} cycle solves, cpu {time.process_time() - c0:.1f} s")


def _compare(ctx, sur, direct, X, V):
    """Direct and surrogate values at rows ``X`` and voltages ``V``."""
    rows = {"d": [], "s": []}
    for x, v in zip(X, V, strict=True):
        rows["d"].append(direct(x[None], v))
        rows["s"].append(sur(x[None], v))
    return tuple({k: np.array([r[k][0] for r in rows[w]]) for k in rows[w][0]} for w in "ds")


def bench_surrogate_error(ctx, sur, wing: str, n: int) -> None:
    """The surrogate against direct solves at ``n`` random points and voltages.

    Points uniform in the trim box, voltages uniform between the cutoff and full charge; the
    error is taken where both evaluators admit the command (converged feasible cycle and margin
    >= 0 at the voltage). On a Strouhal axis the surrogate admits nothing outside its domain, so
    the points are also drawn uniformly in the box and kept inside the domain (rejection); both
    figures are printed.
    """
    direct = tradespace.direct_points(ctx, wing)
    grid = sur.grid
    rng = np.random.default_rng(20261217)
    X = ctx.bounds.unscale(rng.random((40 * n, 4)))
    lo, hi = tradespace.voltage_range(ctx)
    V = rng.uniform(lo, hi, len(X))
    sets = [("uniform in the box", np.arange(n))]
    if grid.excursion_m is not None:
        st = X[:, 2] * grid.excursion_m * np.sin(X[:, 3]) / X[:, 0]
        inside = np.flatnonzero((st >= grid.axes[0][0]) & (st <= grid.axes[0][-1]))
        sets.append((f"uniform in the box, kept inside the Strouhal domain "
                     f"{grid.axes[0][0]:.2f}-{grid.axes[0][-1]:.2f}", inside[:n]))
    band = ctx.strouhal_bounds
    for label, rows in sets:
        d, f = _compare(ctx, sur, direct, X[rows], V[rows])
        ad, af = d["ok"] & (d["margin"] >= 0), f["ok"] & (f["margin"] >= 0)
        both = ad & af
        in_band = (d["strouhal"] >= band[0]) & (d["strouhal"] <= band[1])
        print(f"== surrogate vs direct, wing {wing}, {len(rows)} random points {label}, voltages "
              f"uniform {lo:.2f}-{hi:.2f} V; grid {grid.shape} "
              f"{ctx.mission['surrogate'].get('method', 'linear')} ==")
        print(f"   admitted (converged, feasible, margin >= 0): direct {ad.sum()}, surrogate "
              f"{af.sum()}, both {both.sum()}; admitted by the direct cycle only: "
              f"{int(np.sum(ad & ~af))} ({int(np.sum(ad & ~af & in_band))} with St in the trim's "
              f"band {band[0]}-{band[1]}); by the surrogate only: {int(np.sum(af & ~ad))}")
        if not both.any():
            continue
        L = np.abs(d["lift_N"][both])
        errs = (("lift", np.abs(f["lift_N"] - d["lift_N"])[both] / L),
                ("thrust / lift", np.abs(f["thrust_N"] - d["thrust_N"])[both] / L),
                ("thrust / drag", np.abs(f["thrust_N"] - d["thrust_N"])[both]
                 / np.abs(d["drag_N"][both])),
                ("current", np.abs(f["mean_current_A"] - d["mean_current_A"])[both]
                 / np.abs(d["mean_current_A"][both])))
        for name, e in errs:
            print(f"   {name:14s}: max {e.max() * 100:6.2f} %, 95th percentile "
                  f"{np.percentile(e, 95) * 100:6.2f} %, median {np.median(e) * 100:6.2f} %")
        vs_d = V[rows] * (1 - d["bandwidth_margin"])
        vs_f = V[rows] * (1 - f["bandwidth_margin"])
        ok = d["ok"] & f["ok"]
        print(f"   V_sat (where both converge, {ok.sum()} points): max |error| "
              f"{np.max(np.abs(vs_f - vs_d)[ok]):.3f} V, interpolated below the true one by up to "
              f"{max(0.0, float(np.max((vs_d - vs_f)[ok]))):.3f} V")


def bench_frequency_floor(ctx, sur, wing: str, freqs=(2.0, 2.25, 2.5, 2.75, 3.0)) -> None:
    """The best lift at full charge with the frequency held at each of ``freqs`` (the trim box
    otherwise; the 50 deg stroke, the Strouhal band and steady flight apply) against the wing's
    lightest trade-space weight: meant as the lower frequency bound's reason (below the frequency
    where it falls under that weight no trim of the wing flies). Caveat, measured: the
    held-frequency trim misses the optimum (wing D: 2.28 N at 2.5 Hz, while the free endurance
    trim of the shipped run holds 2.917 N at 2.59 Hz), so its numbers are a lower bound of the
    best lift, not the reason (docs/mission.md, "Bounds")."""
    q = min(ctx.mission["tradespace"]["capacities_mAh"])
    w = ctx.weight_N(wing, q)
    v = tradespace.voltage_range(ctx)[1]
    c = ctx.constraints("max_lift", w)
    print(f"== frequency floor, wing {wing}: best lift at {v:.2f} V with f held, against the "
          f"{q} mAh weight {w:.3f} N ==")
    for f0 in freqs:
        b = ctx.bounds
        lo, hi = list(b.lo), list(b.hi)
        lo[2], hi[2] = f0, f0 + 1e-3
        bb = dataclasses.replace(b, lo=tuple(lo), hi=tuple(hi))
        r = trim(sur, bb, c, v, K2=ctx.K2)
        print(f"  f {f0:.2f} Hz: lift {r.averages.lift_N:.3f} N ({r.status}), U "
              f"{r.point['airspeed_m_s']:.2f} m/s, A {r.point['amplitude_rad']:.3f} rad, St "
              f"{r.averages.strouhal:.3f}; {'+'.join(r.active)}")


def _summary(rec):
    h = rec["history"]
    fly = np.asarray(h["flying"], dtype=bool)
    obj = (float(np.nanmax(h["lift_N"])) if rec["objective"] == "max_lift"
           else float(np.nanmean(np.asarray(h["mean_power_W"])[fly])) if fly.any() else np.nan)
    return {"objective": obj, "discharge": rec["discharge_time_s"],
            "endurance": rec["endurance_s"], "steps": rec["n_steps"]}


def bench_missions(ctx, sur, cases, max_time, direct_time) -> list:
    """Fast path (trim curves over the voltage, then the mission on them) against the direct
    path (the continuous trim on direct cycle solves at every step) for ``cases``."""
    print(f"== missions, direct vs fast (dt {ctx.mission['dt_s']} s, max {max_time} s) ==")
    out = []
    for wing, q, obj in cases:
        t0, c0 = time.perf_counter(), time.process_time()
        volts, curves = tradespace.wing_curves(ctx, wing, sur[wing], [q], [obj])
        t_curve, c_curve = time.perf_counter() - t0, time.process_time() - c0
        res = curves[(obj, None if obj == "max_lift" else q)]
        trimmer = CurveTrimmer(volts, res, ctx.constraints(obj, ctx.weight_N(wing, q)))
        t0, c0 = time.perf_counter(), time.process_time()
        fast = tradespace.run_case(ctx, wing, q, obj, max_time_s=max_time, trimmer=trimmer)
        t_fast, c_fast = time.perf_counter() - t0, time.process_time() - c0
        print(f"  {wing} {q} mAh {obj}: curve of {len(volts)} nodes wall {t_curve:.1f} s cpu "
              f"{c_curve:.1f} s; mission on it wall {t_fast:.2f} s cpu {c_fast:.2f} s "
              f"({fast['n_steps']} steps, {fast['n_verified']} verification solves, max |lift| "
              f"{fast['verify_max_lift_rel'] * 100:.2f} %, max |current| "
              f"{fast['verify_max_current_rel'] * 100:.2f} %)")
        out.append(fast)
        if direct_time <= 0:
            continue
        # the direct path costs a trim of ~1000 cycle solves per step: truncated to direct_time
        t0, c0 = time.perf_counter(), time.process_time()
        direct = tradespace.run_case(ctx, wing, q, obj, max_time_s=direct_time)
        t_dir, c_dir = time.perf_counter() - t0, time.process_time() - c0
        short = tradespace.run_case(ctx, wing, q, obj, max_time_s=direct_time, trimmer=trimmer)
        n = min(direct["n_steps"], short["n_steps"])
        per_dir = c_dir / max(direct["n_steps"], 1)
        per_fast = (c_fast + c_curve) / max(fast["n_steps"], 1)
        print(f"    direct, first {direct_time:.0f} s: wall {t_dir:8.1f} s cpu {c_dir:8.1f} s "
              f"({direct['cycle_solves']} cycles, {direct['n_steps']} steps) | cpu per step "
              f"direct {per_dir:.3f} s, fast {per_fast:.4f} s (curve included): {per_dir / per_fast:.0f}x")
        name = "lift_N" if obj == "max_lift" else "mean_power_W"
        a = np.asarray(short["history"][name][:n], dtype=float)
        b = np.asarray(direct["history"][name][:n], dtype=float)
        print(f"      {name} over the {n} common steps: largest fast/direct - 1 "
              f"{np.max(np.abs(a / b - 1)) * 100:.2f} %; flying agrees at "
              f"{int(np.sum(np.equal(short['history']['flying'][:n], direct['history']['flying'][:n])))}"
              f"/{n} steps")
    return out


def bench_invariants(ctx, sur, records) -> None:
    """Invariants (a)-(d) on the fast path (the quantities the tests assert on the reduced box)."""
    print("== invariants ==")
    for wing in sorted({r["wing"] for r in records}):
        volts, curves = tradespace.wing_curves(ctx, wing, sur[wing], [], ["max_lift"])
        res = curves[("max_lift", None)]
        lifts = np.array([r.averages.lift_N for r in res])
        worst = float(np.max(lifts[1:] / lifts[:-1] - 1))
        print(f"  (a) wing {wing}: largest rise of the best lift as the voltage falls "
              f"{worst * 100:+.3f} % (tolerance 0.5 %) over {len(volts)} nodes "
              f"{volts[0]:.2f}-{volts[-1]:.2f} V; active at full charge: {'+'.join(res[0].active)}")
        pack = ctx.pack(600)
        probe = CurveTrimmer(volts, res, ctx.constraints("max_lift", 0.0))
        v0 = pack.voltage(1.0, 0.0, probe(pack.voltage(1.0, 0.0, 0.0)).averages.mean_current_A)
        c = ctx.constraints("max_lift", probe(v0).averages.lift_N + 0.01)
        m = run_mission(None, pack, ctx.bounds, c, ctx.settings(max_time_s=7200.0),
                        trimmer=CurveTrimmer(volts, res, c))
        print(f"  (b) wing {wing}: weight 0.01 N above the full-charge best lift flies at "
              f"{int(np.sum(m.history['flying']))} of {len(m.history['flying'])} steps (must be 0)")
        for obj in ("max_lift", "endurance"):
            worst = []
            for v, w in ((8.3, 3.0), (7.8, 3.2), (7.3, 3.1), (6.9, 3.0), (6.6, 2.9)):
                cc = ctx.constraints(obj, w)
                r = trim(sur[wing], ctx.bounds, cc, v, K2=ctx.K2)
                best = dense_search(sur[wing], ctx.bounds, cc, v)
                worst.append(best - (r.averages.lift_N - w) if obj == "max_lift"
                             else r.averages.mean_power_W / best - 1 if np.isfinite(best)
                             else 0.0)
            print(f"  (d) wing {wing} {obj}: dense search (20 per variable) better by at most "
                  f"{max(worst):+.4f} {'N' if obj == 'max_lift' else '(power ratio - 1)'} at 5 "
                  f"states (limits 0.005 N, 0.005)")
    for r in records:
        h = r["history"]
        lift = np.asarray(h["lift_N"], dtype=float)
        jump = np.abs(np.diff(lift)) / np.abs(lift[:-1])
        key = [f"{s}|{a}" for s, a in zip(h["status"], h["active"], strict=True)]
        bad = [k for k in np.flatnonzero(jump > 0.01) if key[k] == key[k + 1]]
        fly = np.asarray(h["flying"], dtype=bool)
        later = bool(not fly[0] and fly.any())
        print(f"  (c) {r['wing']} {r['capacity_mAh']} {r['objective']}: {int(np.sum(jump > 0.01))} "
              f"lift jumps > 1 %, {len(bad)} without a change of active constraints; (b) flies "
              f"later without flying at full charge: {later}")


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
        print(f"  wall time {wall:.1f} s ({wall / 60:.2f} min), exit {proc.returncode} (the machine "
              "may be shared: compare the CPU times below)")
        cpu = {}
        for b in sorted((work / "benchmarks/results/vehicle").glob("*.tsv")):
            row = dict(zip(*(line.split("\t") for line in b.read_text().splitlines()[:2]), strict=True))
            cpu[b.stem] = float(row["cpu_time"])
            if b.stem.startswith(("table_", "cases_")):
                print(f"  {b.stem}: wall {float(row['s']):.1f} s, cpu {cpu[b.stem]:.1f} s")
        total = sum(cpu.values())
        print(f"  all benchmarked jobs cpu {total:.0f} s -> {total / cores / 60:.2f} min on {cores} "
              f"free cores (the wall time above includes other users' load)")
        print((work / "results/sim/tradespace.csv").read_text() if proc.returncode == 0 else "")
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--box", choices=("reduced", "config"), default="reduced")
    ap.add_argument("--cases", default="C:600:max_lift,C:900:endurance")
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--points", type=int, default=200)
    ap.add_argument("--max-time", type=float, default=7200.0)
    ap.add_argument("--direct-time", type=float, default=0.0,
                    help="truncate the direct missions to this time [s] (0: skip them)")
    ap.add_argument("--skip-tradespace", action="store_true")
    ap.add_argument("--skip-missions", action="store_true")
    ap.add_argument("--frequency-floor", action="store_true",
                    help="the best lift at fixed low frequencies (the frequency bound's reason)")
    ap.add_argument("--only-tradespace", action="store_true",
                    help="run section 5 alone (the whole trade space through Snakemake)")
    args = ap.parse_args()
    if args.only_tradespace:
        bench_tradespace(args.cores)
        return
    ctx = context(args.box)
    bench_cycle(ctx)
    cases = [(w, int(q), o) for w, q, o in (c.split(":") for c in args.cases.split(","))]
    print("== per-wing tables ==")
    sur = {w: tradespace.surrogate(ctx, filled_table(ctx, w), w) for w in sorted({c[0] for c in cases})}
    if args.box == "config":
        previous_table_cost(ctx, cases[0][0])
    bench_surrogate_error(ctx, sur[cases[0][0]], cases[0][0], args.points)
    if args.frequency_floor:
        bench_frequency_floor(ctx, sur[cases[0][0]], cases[0][0])
    if not args.skip_missions:
        records = bench_missions(ctx, sur, cases, args.max_time, args.direct_time)
        bench_invariants(ctx, sur, records)
    if not args.skip_tradespace:
        bench_tradespace(args.cores)


if __name__ == "__main__":
    main()
