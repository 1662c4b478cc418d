"""Cost of the uncertainty stage: the per-group Fisher and held-out jobs, and the sampler.

Run after the workflow (``make run``): ``.venv/bin/python benchmarks/bench_uncertainty.py``.
Prints, from Snakemake's benchmark files ``benchmarks/results/uncertainty/<model>/<group>.tsv``,
the wall and CPU time of every group job, their sums, and the wall time they add to a 2-core
run (at best their CPU time over 2 cores, at least the longest job). The wall times depend on
what else the machine runs (``mean_load``); the CPU time is the cost. Then times 64 draws of the
joint distribution of the selected parameter files. Asserts nothing.

The propagation (docs/uncertainty.md section 4): the jobs ``propagation/<wing>_<m>`` and
``attribution/<wing>`` appear in the job table when the workflow ran them. Then one outer draw of
the full design is timed in-process (wing ``--wing``, default C: its cycle table, the max_lift
curve and one endurance curve per capacity, then the missions of all 30 cases for ``--inner``
battery draws), with the per-draw cost and the extrapolation to the full design (120 cases x 64
draws, 8 x 8); ``--full`` runs the full design instead of extrapolating it (about an hour of CPU).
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


def time_outer_draw(wing: str, inner: int, full: bool) -> None:
    """Time one outer draw (or the full design) of the propagation in-process."""
    import yaml

    from fwav_ident.pipeline.uncertainty import load_blocks
    from fwav_ident.pipeline.vehicle import load_context
    from fwav_ident.uncertainty.propagation import (
        Design,
        build_outer,
        context_with,
        full_charge_voltage,
        nested_draws,
        run_inner,
    )
    from fwav_ident.uncertainty.sampler import JointSampler

    cfg: dict = {}
    for f in ("config/config.yaml", "config/vehicle.yaml", "config/mission.yaml"):
        cfg.update(yaml.safe_load((REPO / f).read_text(encoding="utf-8")))
    params = {m: REPO / f"results/params/{m}.json" for m in ("servo", "geartrain", "battery")}
    wings = sorted((REPO / "results/params/wing").glob("*.json"))
    if not all(p.is_file() for p in params.values()):
        print("no fitted parameter files (run the workflow first)")
        return
    ctx = load_context(params["servo"], params["geartrain"], params["battery"], cfg, wings)
    blocks, _ = load_blocks([str(p) for p in (*params.values(), *wings)], cfg)
    ts = cfg["mission"]["tradespace"]
    design = Design(8, inner, tuple(ts["wings"]), tuple(ts["capacities_mAh"]),
                    tuple(ts["objectives"]))
    sampler = JointSampler(blocks, seed=int(cfg["uncertainty"]["seed"]))
    n_cases = len(design.capacities) * len(design.objectives)
    todo = [(w, m) for w in design.wings for m in range(design.draws_wing_servo)] if full \
        else [(wing, 0)]
    t_outer = t_inner = 0.0
    n_missions = 0
    for w, m in todo:
        outer, inner_draws = nested_draws(sampler, w, design)
        octx = context_with(ctx, outer[m], w)
        bats = [d["battery"] for d in inner_draws]
        t0 = time.process_time()
        model = build_outer(octx, w, design.capacities, design.objectives,
                            v_top=full_charge_voltage(octx, bats))
        t1 = time.process_time()
        for b in bats:
            for q in design.capacities:
                for o in design.objectives:
                    run_inner(model, b, q, o)
                    n_missions += 1
        t_outer += t1 - t0
        t_inner += time.process_time() - t1
        print(f"wing {w} outer draw {m}: table + {len(model.curves)} trim curves "
              f"{t1 - t0:.1f} s CPU ({model.cycle_solves} cycle solves), "
              f"{len(bats)} x {n_cases} missions {time.process_time() - t1:.1f} s CPU")
    per_outer = t_outer / len(todo)
    per_mission = t_inner / max(n_missions, 1)
    n_outer_full = len(design.wings) * design.draws_wing_servo
    total = n_outer_full * per_outer + 64 * 120 * per_mission
    print(f"per outer draw (one wing, all cases): {per_outer:.1f} s CPU; per mission "
          f"(one case, one draw): {per_mission * 1000:.0f} ms CPU; per case-draw of the full "
          f"design: {total / (64 * 120) * 1000:.0f} ms CPU")
    label = "measured" if full else "extrapolated"
    print(f"full design (120 cases x 64 draws = {n_outer_full} outer x 8 inner): {label} "
          f"{total:.0f} s CPU, >= {total / CORES / 60:.1f} min wall on {CORES} cores "
          f"(budget 10 min)")


def main() -> None:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--wing", default="C")
    ap.add_argument("--inner", type=int, default=8)
    ap.add_argument("--full", action="store_true")
    ap.add_argument("--jobs-only", action="store_true", help="only the Snakemake job table")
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
    if not args.jobs_only:
        time_outer_draw(args.wing, args.inner, args.full)


if __name__ == "__main__":
    main()
