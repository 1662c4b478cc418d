"""Fast vs direct path per mission: wall and CPU times, their ratio, the objective and end times.

For each case (default ``C:850:max_lift`` and ``B:1300:endurance``, the synthetic lab's servo,
geartrain and battery, config wing values):

* **fast path** (as the trade space runs it): the wing's table (one reference cycle per node of
  the surrogate grid; shared by the 30 cases of a wing in the trade space, so printed apart),
  the trim curve over the voltage on the surrogate (``mission.trim_curve.voltage_step_V`` nodes),
  then the whole mission on it (with its direct verification solves);
* **direct path**: the continuous trim on direct cycle solves
  (:func:`fwav_ident.simulation.tradespace.direct_points`). A direct trim costs hundreds of cycle
  solves, so the whole mission with a direct trim at every step (hundreds of steps) is not run:
  the direct trims are solved at a documented **subsample** of voltage nodes
  (``--direct-step`` apart, from full charge to below the cutoff, the same downward/upward sweep
  as the fast curve), and the direct mission is marched on the curve of those trims. The
  per-trim cost then gives the whole direct mission's cost (one trim per mission step), and the
  ratio to the fast path's measured cost is printed.

Differences printed: the trimmed objective (``max_lift``: lift; ``endurance``: electrical power)
of the direct trim at each subsample node against the fast path's trim at the same voltage, and
the end times (time to discharge, endurance) of the fast mission against the direct mission on
the subsample curve. To separate the surrogate's error from the coarser voltage interpolation of
the subsample, the fast path is also run on the subsample nodes.

Usage::

    nice -n 10 .venv/bin/python benchmarks/bench_mission_paths.py [--box reduced|config]
        [--cases C:850:max_lift,B:1300:endurance] [--direct-step 0.4] [--out FILE]

``--box reduced`` (default): the reduced trim box of the tests with the cubic 7 x 4 x 4 x 4 grid
that meets the surrogate's stated error (``REDUCED_SURROGATE_STATED``); ``config``:
config/mission.yaml's box and grid (direct trims there cost several times more).
Results of a run: benchmarks/results/bench_mission_paths.txt.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from fwav_ident.simulation import tradespace
from fwav_ident.simulation.trim import REDUCED_SURROGATE_STATED
from fwav_ident.simulation.trimtable import CurveTrimmer, solve_curve, voltage_nodes

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "benchmarks"))
import bench_vehicle  # noqa: E402  (its context(): the same lab and config)


def context(box: str) -> tradespace.Context:
    """:func:`bench_vehicle.context` with the cubic grid that meets the stated error."""
    return bench_vehicle.context(box, REDUCED_SURROGATE_STATED)


class _Clock:
    def __enter__(self):
        self.w, self.c = time.perf_counter(), time.process_time()
        return self

    def __exit__(self, *exc):
        self.wall, self.cpu = time.perf_counter() - self.w, time.process_time() - self.c


def _objective(res, obj):
    a = res.averages
    return a.lift_N if obj == "max_lift" else a.mean_power_W


def _mission(ctx, wing, q, obj, volts, curve):
    c = ctx.constraints(obj, ctx.weight_N(wing, q))
    return tradespace.run_case(ctx, wing, q, obj, trimmer=CurveTrimmer(volts, curve, c))


def _fmt(x, unit="s"):
    return "nan" if x is None or not np.isfinite(x) else f"{x:.1f} {unit}"


def run_case(ctx, wing, q, obj, direct_step, out):
    p = lambda s="": print(s, file=out, flush=True)  # noqa: E731
    p(f"== {wing} {q} mAh {obj} ==")
    with _Clock() as t_tab:
        table = tradespace.build_table(ctx, wing)
    sur = tradespace.surrogate(ctx, table, wing)
    p(f"  table: {ctx.wing_grid(wing).shape} nodes, {table.n_solves} cycle solves, "
      f"wall {t_tab.wall:.1f} s cpu {t_tab.cpu:.1f} s (shared by the 30 cases of the wing: "
      f"{t_tab.cpu / 30:.2f} s cpu each)")
    # fast path, as the trade space runs it
    with _Clock() as t_curve:
        volts, curves = tradespace.wing_curves(ctx, wing, sur, [q], [obj])
    curve = curves[(obj, None if obj == "max_lift" else q)]
    with _Clock() as t_mis:
        fast = _mission(ctx, wing, q, obj, volts, curve)
    fast_wall, fast_cpu = t_curve.wall + t_mis.wall, t_curve.cpu + t_mis.cpu
    p(f"  fast: curve of {len(volts)} nodes ({volts[0]:.2f}-{volts[-1]:.2f} V) wall "
      f"{t_curve.wall:.1f} s cpu {t_curve.cpu:.1f} s; mission wall {t_mis.wall:.2f} s cpu "
      f"{t_mis.cpu:.2f} s, {fast['n_steps']} steps, {fast['n_verified']} verification solves "
      f"(max |lift| {fast['verify_max_lift_rel'] * 100:.2f} %, |current| "
      f"{fast['verify_max_current_rel'] * 100:.2f} %)")
    p(f"        whole mission (curve + mission): wall {fast_wall:.1f} s cpu {fast_cpu:.1f} s; "
      f"with the table's own cost: wall {fast_wall + t_tab.wall:.1f} s cpu "
      f"{fast_cpu + t_tab.cpu:.1f} s")
    # direct path on the subsample of voltage nodes
    lo, hi = tradespace.voltage_range(ctx)
    sub = voltage_nodes(hi, lo - direct_step, direct_step)
    c = ctx.constraints(obj, ctx.weight_N(wing, ctx_ref_capacity(obj, q)))
    direct = tradespace.direct_points(ctx, wing)
    with _Clock() as t_dir:
        dcurve = solve_curve(direct, ctx.bounds, c, sub, K2=ctx.K2)
    per_trim_wall, per_trim_cpu = t_dir.wall / len(sub), t_dir.cpu / len(sub)
    evals = sum(r.n_evals for r in dcurve)
    p(f"  direct: {len(sub)} subsample nodes ({sub[0]:.2f}-{sub[-1]:.2f} V, step "
      f"{direct_step} V), {direct.n_solves} cycle solves, {evals} points evaluated, wall "
      f"{t_dir.wall:.1f} s cpu {t_dir.cpu:.1f} s: {per_trim_wall:.1f} s wall, {per_trim_cpu:.1f} s "
      f"cpu per node trim (downward and upward sweeps included)")
    whole_wall, whole_cpu = per_trim_wall * fast["n_steps"], per_trim_cpu * fast["n_steps"]
    p(f"        whole direct mission (a trim per step, {fast['n_steps']} steps), from that cost: "
      f"wall {whole_wall:.0f} s cpu {whole_cpu:.0f} s ({whole_cpu / 3600:.2f} h)")
    p(f"  ratio direct / fast, whole mission: wall {whole_wall / fast_wall:.0f}x, cpu "
      f"{whole_cpu / fast_cpu:.0f}x (table included: wall "
      f"{whole_wall / (fast_wall + t_tab.wall):.0f}x, cpu "
      f"{whole_cpu / (fast_cpu + t_tab.cpu):.0f}x)")
    # the objective at each subsample node
    cf = ctx.constraints(obj, ctx.weight_N(wing, q))
    fast_at = CurveTrimmer(volts, curve, cf)
    name = "lift" if obj == "max_lift" else "power"
    rel = []
    p(f"  trimmed {name} at the subsample nodes, fast (curve interpolated) vs direct:")
    for v, d in zip(sub, dcurve, strict=True):
        f = fast_at(v)
        fo, do = _objective(f, obj), _objective(d, obj)
        both = f.status == d.status == "ok" or (obj == "max_lift" and f.status in (
            "ok", "below_weight") and d.status in ("ok", "below_weight"))
        # a subsample node below the fast curve's last node (one step below the cutoff) is
        # never flown; the curve trimmer would return its last node there, not a trim
        inside = v >= volts[-1] - 1e-9
        r = fo / do - 1 if both and inside else np.nan
        rel.append(r)
        note = "" if inside else "  (below the fast curve and the cutoff: not compared)"
        p(f"    {v:5.2f} V: fast {fo:8.4f} ({f.status}, {'+'.join(f.active)}) direct {do:8.4f} "
          f"({d.status}, {'+'.join(d.active)}){'' if np.isnan(r) else f'  {r * 100:+.3f} %'}"
          f"{note}")
    rel = np.asarray(rel)
    worst = np.nanmax(np.abs(rel)) if np.isfinite(rel).any() else np.nan
    p(f"    largest |fast/direct - 1| in {name}: {worst * 100:.3f} % over "
      f"{int(np.isfinite(rel).sum())} of {len(sub)} nodes where both trims are admissible "
      f"and the fast curve reaches")
    # end times: the fast mission, the direct mission on the subsample, the fast on the subsample
    dm = _mission(ctx, wing, q, obj, sub, dcurve)
    fcurve = solve_curve(sur, ctx.bounds, c, sub, K2=ctx.K2)
    fm = _mission(ctx, wing, q, obj, sub, fcurve)
    for key in ("discharge_time_s", "endurance_s"):
        a, b, s = fast[key], dm[key], fm[key]
        p(f"  {key}: fast {_fmt(a)}, direct on the subsample {_fmt(b)} "
          f"({(a / b - 1) * 100:+.2f} %), fast on the subsample {_fmt(s)} "
          f"({(s / b - 1) * 100:+.2f} % against the direct on the same nodes)")
    p()
    return {"ratio_cpu": whole_cpu / fast_cpu, "worst_objective": worst}


def ctx_ref_capacity(obj, q):
    """The max_lift curve is solved with the reference capacity's weight (its argmax does not
    depend on the weight); endurance with the case's own."""
    return tradespace.REFERENCE_CAPACITY_mAh if obj == "max_lift" else q


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--box", choices=("reduced", "config"), default="reduced")
    ap.add_argument("--cases", default="C:850:max_lift,B:1300:endurance")
    ap.add_argument("--direct-step", type=float, default=0.4,
                    help="voltage step of the direct trims' subsample [V]")
    ap.add_argument("--out", default="-", help="also write the output here")
    args = ap.parse_args()
    ctx = context(args.box)

    class Tee:
        def __init__(self, *f):
            self.f = f

        def write(self, s):
            for f in self.f:
                f.write(s)

        def flush(self):
            for f in self.f:
                f.flush()

    fh = open(args.out, "w", encoding="utf-8") if args.out != "-" else None  # noqa: SIM115
    out = Tee(sys.stdout, fh) if fh else sys.stdout
    print(f"# bench_mission_paths --box {args.box} --cases {args.cases} --direct-step "
          f"{args.direct_step}; trim box {ctx.mission['trim']['airspeed_m_s']} m/s ...; grid "
          f"{ctx.wing_grid(args.cases.split(':')[0]).shape} {ctx.mission['surrogate']['method']}; "
          f"dt {ctx.mission['dt_s']} s",
          file=out)
    for spec in args.cases.split(","):
        w, q, o = spec.split(":")
        run_case(ctx, w, int(q), o, args.direct_step, out)
    if fh:
        fh.close()


if __name__ == "__main__":
    main()
