"""Cost of the uncertainty stage: the per-group Fisher and held-out jobs, and the sampler.

Run after the workflow (``make run``): ``.venv/bin/python benchmarks/bench_uncertainty.py``.
Prints, from Snakemake's benchmark files ``benchmarks/results/uncertainty/<model>/<group>.tsv``,
the wall and CPU time of every group job, their sums, and the wall time they add to a 2-core
run (at best their CPU time over 2 cores, at least the longest job). The wall times depend on
what else the machine runs (``mean_load``); the CPU time is the cost. Then times 64 draws of the
joint distribution of the selected parameter files. Asserts nothing.

The propagation (docs/uncertainty.md section 4): the jobs ``propagation/<wing>_<m>`` and
``attribution/<wing>`` appear in the job table when the workflow ran them. Then one wing draw of
the design (the shipped ``uncertainty.propagation``, 8 x 8 = 64 wing-and-servo x battery draws
of all 120 cases; ``--design W S K`` another) is timed in-process (wing ``--wing``, default C:
its table, expanded and re-derived for each of the ``S`` wing-and-servo draws with their trim
curves, then the missions of all 30 cases for each of the ``K`` battery draws, marched
together), split into tables, trim curves and missions, with the per-draw cost and the
extrapolation to the full design;
``--full`` runs the whole design instead, one process per wing draw on ``--processes`` workers
(default 2), and prints its wall and CPU time. ``--attribution`` times the variance attribution of
every wing's representative case the same way (its own 10-minute budget), on the trade space's
tables and the wing step tables of the run when present. The job table's last line is the
propagation stage by part: the wing step tables (rule ``uncertainty_wing_steps``), the
propagation jobs and the attribution jobs, and the attribution's own cost with the step tables.
``--expansion`` checks the wing table expansion of ``--wing`` on the shipped fits against a table
built at a draw two standard deviations away.
"""

from __future__ import annotations

import csv
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CORES = 2


def job_times() -> list[tuple[str, float, float]]:
    out = []
    for p in sorted((REPO / "benchmarks/results/uncertainty").rglob("*.tsv")):
        with open(p, newline="") as fh:
            row = list(csv.DictReader(fh, delimiter="\t"))[-1]
        out.append((str(p.relative_to(REPO / "benchmarks/results/uncertainty"))[:-4],
                    float(row["s"]), float(row["cpu_time"])))
    return out


def _setup():
    """Config, context and parameter blocks of the shipped fits (``None`` before a run)."""
    import yaml

    from fwav_ident.pipeline.uncertainty import load_blocks
    from fwav_ident.pipeline.vehicle import load_context

    cfg: dict = {}
    for f in ("config/config.yaml", "config/vehicle.yaml", "config/mission.yaml"):
        cfg.update(yaml.safe_load((REPO / f).read_text(encoding="utf-8")))
    params = {m: REPO / f"results/params/{m}.json" for m in ("servo", "geartrain", "battery")}
    wings = sorted((REPO / "results/params/wing").glob("*.json"))
    if not all(p.is_file() for p in params.values()):
        return None
    ctx = load_context(params["servo"], params["geartrain"], params["battery"], cfg, wings)
    blocks, _ = load_blocks([str(p) for p in (*params.values(), *wings)], cfg)
    return cfg, ctx, blocks


def _wing_draw_job(args) -> tuple[str, int, float, float, int, dict]:
    """One wing draw of the design in a worker: ``(wing, w, cpu, wall, rows, counts)``; as the
    workflow's propagation job, on the run's trade-space table and (wing drawn with the servo)
    the wing's step tables when present."""
    wing, w, design = args
    from fwav_ident.pipeline.propagation import load_expansion
    from fwav_ident.pipeline.vehicle import load_table
    from fwav_ident.uncertainty.propagation import nested_draws, propagate_wing
    from fwav_ident.uncertainty.sampler import JointSampler

    t0, c0 = time.perf_counter(), time.process_time()
    cfg, ctx, blocks = _setup()
    u = cfg["uncertainty"]
    sampler = JointSampler(blocks, seed=int(u["seed"]), method=str(u.get("method", "sobol")))
    wings, servos, batteries = nested_draws(sampler, wing, design)
    table_p = REPO / f"results/sim/tables/{wing}.npz"
    steps_p = REPO / f"results/sim/uncertainty/wing_steps/{wing}.npz"
    table = expansion = None
    if design.draws_wing == 0 and table_p.is_file():
        table = load_table(table_p, ctx, wing)
        if design.wing_with_servo and steps_p.is_file() and table.n_rederivable:
            expansion = load_expansion(table, steps_p)
    rows, counts = propagate_wing(ctx, wing, w, wings[w], servos, batteries, design,
                                  table=table, expansion=expansion, histories=[])
    return wing, w, time.process_time() - c0, time.perf_counter() - t0, len(rows), counts


def time_design(wing: str, design_wsk: tuple[int, int, int] | None, full: bool,
                processes: int) -> None:
    """The full design (``--full``: every wing draw of every wing, ``processes`` workers) or one
    wing draw of wing ``wing`` extrapolated to it, with the per-draw cost. The design is the
    shipped one (config ``uncertainty.propagation``) unless ``design_wsk`` gives ``W S K``
    (``W = 0`` keeps the shipped ``wing_with_servo``)."""
    import dataclasses
    import resource
    from concurrent.futures import ProcessPoolExecutor

    from fwav_ident.uncertainty.propagation import Design

    setup = _setup()
    if setup is None:
        print("no fitted parameter files (run the workflow first)")
        return
    cfg = setup[0]
    design = Design.from_config(cfg)
    if design_wsk:
        w_, s_, k_ = design_wsk
        design = dataclasses.replace(design, draws_wing=w_, draws_servo=s_, draws_battery=k_,
                                     wing_with_servo=design.wing_with_servo and w_ == 0)
    n_cases = len(design.wings) * len(design.capacities) * len(design.objectives)
    todo = [(w, m, design) for w in design.wings for m in range(design.n_wing_tables)]
    import os

    load = f"{os.getloadavg()[0]:.2f}" if hasattr(os, "getloadavg") else "?"
    t0 = time.perf_counter()
    if full:
        with ProcessPoolExecutor(max_workers=processes) as ex:
            done = list(ex.map(_wing_draw_job, todo))
    else:
        done = [_wing_draw_job((wing, 0, design))]
    wall = time.perf_counter() - t0
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    for w, m, cpu, jw, n, c in done:
        print(f"wing {w} draw {m}: {cpu:.1f} s CPU (tables {c['cpu_tables_s']:.1f}, trim curves "
              f"{c['cpu_curves_s']:.1f}, missions {c['cpu_missions_s']:.1f}), {jw:.1f} s wall, "
              f"{n} case-draws, {c['cycle_solves']} cycle solves")
    cpu = sum(d[2] for d in done)
    n_rows = sum(d[4] for d in done)
    per_job = cpu / len(done)
    total = cpu if full else per_job * len(todo)
    label = "measured" if full else "extrapolated from one wing draw"
    print(f"design {design.label} = {design.n_draws} draws x {n_cases} cases, "
          f"{len(todo)} jobs ({design.n_wing_tables} per wing); load average {load} at the start")
    print(f"per draw (all {n_cases} cases): {total / design.n_draws:.2f} s CPU; per case-draw: "
          f"{total / (design.n_draws * n_cases) * 1000:.1f} ms CPU ({n_rows} case-draws run)")
    if full:
        print(f"full design: measured {total:.0f} s CPU in the jobs "
              f"({children.ru_utime + children.ru_stime:.0f} s CPU of the worker processes, "
              f"imports included), wall {wall:.0f} s with {processes} processes "
              f"({wall / 60:.1f} min; budget 10 min on {CORES} cores)")
    else:
        print(f"full design: {label} {total:.0f} s CPU, >= {total / CORES / 60:.1f} min on "
              f"{CORES} cores (budget 10 min)")


def time_attribution(processes: int) -> None:
    """The attribution of every wing's representative case in-process (its 10-minute budget)."""
    from concurrent.futures import ProcessPoolExecutor

    setup = _setup()
    if setup is None:
        print("no fitted parameter files (run the workflow first)")
        return
    wings = setup[0]["mission"]["tradespace"]["wings"]
    t0 = time.perf_counter()
    with ProcessPoolExecutor(max_workers=processes) as ex:
        done = list(ex.map(_attribution_job, wings))
    wall = time.perf_counter() - t0
    for w, cpu, jw, n in done:
        print(f"attribution wing {w}: {cpu:.1f} s CPU, {jw:.1f} s wall, {n} outer models")
    cpu = sum(d[1] for d in done)
    print(f"attribution, {len(wings)} wings: {cpu:.0f} s CPU, wall {wall:.0f} s with "
          f"{processes} processes (budget 10 min on {CORES} cores)")


def check_expansion(wing: str) -> None:
    """The wing's table expansion on the shipped fits against a table built at a draw of
    ``+2 sd`` in ``GJ_Nm2`` and ``-2 sd`` in ``gk_k2`` (the run's trade-space table and step
    tables; one cycle table built here, its CPU time printed)."""
    from fwav_ident.pipeline.propagation import load_expansion
    from fwav_ident.pipeline.vehicle import load_table
    from fwav_ident.simulation import tradespace
    from fwav_ident.uncertainty.wingtable import stepped, table_differences, wing_values

    setup = _setup()
    table_p = REPO / f"results/sim/tables/{wing}.npz"
    steps_p = REPO / f"results/sim/uncertainty/wing_steps/{wing}.npz"
    if setup is None or not (table_p.is_file() and steps_p.is_file()):
        print("no trade-space table or step tables of wing", wing, "(run the workflow first)")
        return
    cfg, ctx, blocks = setup
    exp = load_expansion(load_table(table_p, ctx, wing), steps_p)
    if exp is None:
        print(f"wing {wing}: no expansion (prior-drawn or held)")
        return
    sd = {n: h / float(cfg["uncertainty"].get("wing_steps", {}).get("step_sd", 1.0))
          for n, (h, _) in exp.steps.items()}
    draw = {"GJ_Nm2": 2.0, "gk_k2": -2.0}
    drawn = ctx
    for n in sd:
        drawn = stepped(drawn, wing, n, draw.get(n, 0.0) * sd[n])
    values = wing_values(drawn, wing)
    c0 = time.process_time()
    fresh = tradespace.build_table(drawn, wing)
    cpu = time.process_time() - c0
    table = exp.table(values)
    rel = {n: f"{sd[n] / abs(exp.base[n]):.2e}" for n in sd}
    print(f"wing {wing}: relative sd {rel}; step tables {[n for n in exp.steps]}; exact table at "
          f"the draw {cpu:.1f} s CPU; {table.n_expanded} of {exp.nominal.n_points} points "
          "expanded")
    err = table_differences(fresh, table)
    moved = table_differences(fresh, exp.nominal)
    print("  expanded vs exact (largest over the points): "
          + ", ".join(f"{k} {v:.2e}" for k, v in err.items() if k not in ("flags", "compared"))
          + f"; flags differing {err['flags']} of {2 * err['compared']} lookups")
    print("  nominal vs exact (what the draw moves): "
          + ", ".join(f"{k} {moved[k]:.2e}" for k in ("lift_N", "lift_N_median",
                                                       "mean_current_A", "v_sat")))


def _attribution_job(wing: str) -> tuple[str, float, float, int]:
    import tempfile

    from fwav_ident.pipeline.propagation import attribution_job

    t0, c0 = time.perf_counter(), time.process_time()
    cfg, ctx, blocks = _setup()
    params = [str(REPO / f"results/params/{m}.json") for m in ("servo", "geartrain", "battery")]
    wings = sorted(str(p) for p in (REPO / "results/params/wing").glob("*.json"))
    table = REPO / f"results/sim/tables/{wing}.npz"
    steps = REPO / f"results/sim/uncertainty/wing_steps/{wing}.npz"
    with tempfile.TemporaryDirectory() as d:
        # on the trade space's table and the wing's step tables when the workflow made them
        # (the shipped run: no cycle table built here), else building the three tables
        df = attribution_job(wing, *params, wings, params + wings, cfg, f"{d}/a.csv",
                             table_path=table if table.is_file() else None,
                             steps_path=steps if steps.is_file() and table.is_file() else None)
    n = int(df["n_outer_models"].iloc[0])
    return wing, time.process_time() - c0, time.perf_counter() - t0, n


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wing", default="C")
    ap.add_argument("--design", type=int, nargs=3, metavar=("W", "S", "K"),
                    help="wing x servo-geartrain x battery draws (default: the shipped config)")
    ap.add_argument("--full", action="store_true", help="run the whole design (not one wing draw)")
    ap.add_argument("--processes", type=int, default=CORES)
    ap.add_argument("--attribution", action="store_true",
                    help="time the attribution of every wing instead")
    ap.add_argument("--jobs-only", action="store_true", help="only the Snakemake job table")
    ap.add_argument("--expansion", action="store_true",
                    help="check the wing table expansion of --wing against an exact table")
    args = ap.parse_args()
    rows = job_times()
    if not rows:
        print("no benchmark files under benchmarks/results/uncertainty (run the workflow first)")
    else:
        print(f"{'job':40s} {'wall [s]':>9s} {'cpu [s]':>9s}")
        for name, wall, cpu in rows:
            print(f"{name:40s} {wall:9.1f} {cpu:9.1f}")
        walls = [r[1] for r in rows]
        cpus = [r[2] for r in rows]
        print(f"{'sum':40s} {sum(walls):9.1f} {sum(cpus):9.1f}")
        by_model: dict[str, float] = {}
        for name, _, cpu in rows:
            by_model[name.split("/")[0]] = by_model.get(name.split("/")[0], 0.0) + cpu
        print("cpu by model [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in by_model.items()))
        print(f"added wall time on {CORES} cores, from CPU time: "
              f">= {max(sum(cpus) / CORES, max(cpus)):.1f} s")
        # the attribution's own cost: its jobs and the wing step tables it shares with the
        # propagation (both 0 when the run made none)
        att = by_model.get("attribution", 0.0)
        steps = by_model.get("wing_steps", 0.0)
        prop = by_model.get("propagation", 0.0)
        print(f"propagation stage: wing step tables {steps:.1f} s CPU, propagation "
              f"{prop:.1f} s CPU, attribution {att:.1f} s CPU; attribution with the step tables "
              f"{att + steps:.1f} s CPU, >= {(att + steps) / CORES:.1f} s wall on {CORES} cores "
              "(budget 10 min)")
    from fwav_ident.fitting.paramfile import load_param_file
    from fwav_ident.uncertainty.distribution import block_from_paramfile
    from fwav_ident.uncertainty.sampler import JointSampler

    files = [REPO / f"results/params/{m}.json" for m in ("servo", "geartrain", "battery")]
    files += sorted((REPO / "results/params/wing").glob("*.json"))
    blocks = [block_from_paramfile(load_param_file(f), where=str(f)) for f in files if f.is_file()]
    if blocks:
        t = time.perf_counter()
        draws = JointSampler(blocks, seed=20190101).draws(64)
        dt = time.perf_counter() - t
        dims = sum(len(b.drawn) for b in blocks)
        print(f"sampler: {len(draws)} draws of {len(blocks)} blocks ({dims} dimensions) "
              f"in {dt * 1000:.1f} ms")
    if args.expansion:
        check_expansion(args.wing)
    elif args.attribution:
        time_attribution(args.processes)
    elif not args.jobs_only:
        time_design(args.wing, tuple(args.design) if args.design else None, args.full,
                    args.processes)


if __name__ == "__main__":
    main()
