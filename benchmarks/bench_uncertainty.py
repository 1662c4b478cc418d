"""Cost of the uncertainty stage: the per-group Fisher and held-out jobs, and the sampler.

Run after the workflow (``make run``): ``.venv/bin/python benchmarks/bench_uncertainty.py``.
Prints, from Snakemake's benchmark files ``benchmarks/results/uncertainty/<model>/<group>.tsv``,
the wall and CPU time of every group job, their sums, and the wall time they add to a 2-core
run (at best their CPU time over 2 cores, at least the longest job). The wall times depend on
what else the machine runs (``mean_load``); the CPU time is the cost. Then times 64 draws of the
joint distribution of the selected parameter files. Asserts nothing.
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


def main() -> None:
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


if __name__ == "__main__":
    main()
