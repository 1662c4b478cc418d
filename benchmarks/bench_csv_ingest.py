"""Speed and memory of ``io.csvlog.read_csv_log`` on a 1-hour 1 kHz discharge CSV (3.6 M rows).

Run:  .venv/bin/python benchmarks/bench_csv_ingest.py [--rows N] [--repeat K]

Prints rows/s and two memory figures:
- peak traced Python allocations during the read (``tracemalloc``; numpy and pandas buffers are
  traced, pyarrow's own memory pool is not), and
- the growth of the process's peak resident set (``resource.getrusage(RUSAGE_SELF).ru_maxrss``
  after the reads minus before them, in a fresh subprocess that has imported the package, so the
  writer's memory does not mask the reader's; the absolute figures are printed too).
Timings on a shared machine are noisy: the best and the median of ``--repeat`` reads are printed.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

CHILD = r"""
import resource, sys, time, tracemalloc
from fwav_ident.io.csvlog import read_csv_log
path = sys.argv[1]
sidecar = {"kind": "discharge", "battery": {"type": "bench", "cells_series": 2, "capacity_mAh": 370}}
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
walls = []
for _ in range(int(sys.argv[2])):
    t0 = time.perf_counter()
    res = read_csv_log(path, "discharge", sidecar)
    walls.append(time.perf_counter() - t0)
    del res.table
res = read_csv_log(path, "discharge", sidecar)
rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
res2 = read_csv_log(path, "discharge", sidecar)
_, peak = tracemalloc.get_traced_memory()
tracemalloc.stop()
n = res.info["n_samples"]
walls.sort()
print(f"{n} {walls[0]:.4f} {walls[len(walls) // 2]:.4f} {rss0} {rss1} {peak} {res.info['duration_s']:.3f} {len(res.problems)}")
"""


def write_log(path: Path, rows: int, rate_hz: float = 1000.0, seed: int = 20261213) -> None:
    """A discharge log: time_s, voltage_V, current_A, temperature_C with seeded noise."""
    rng = np.random.default_rng(seed)
    t = np.arange(rows) / rate_hz
    soc = 1.0 - t / (t[-1] * 1.05)
    v = 2 * (3.5 + 0.7 * soc) + rng.normal(0.0, 0.005, rows)
    i = 0.37 + rng.normal(0.0, 0.002, rows)
    temp = 25.0 + 5.0 * (1 - soc) + rng.normal(0.0, 0.05, rows)
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("# synthetic discharge log for the ingest benchmark\n")
        fh.write("time_s,voltage_V,current_A,temperature_C\n")
        chunk = 200_000
        for a in range(0, rows, chunk):
            block = np.column_stack([t[a:a + chunk], v[a:a + chunk], i[a:a + chunk], temp[a:a + chunk]])
            np.savetxt(fh, block, fmt=("%.3f", "%.5f", "%.5f", "%.3f"), delimiter=",")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", type=int, default=3_600_000)
    parser.add_argument("--repeat", type=int, default=3, help="timed reads (best and median printed)")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "discharge_1h_1kHz.csv"
        t0 = time.perf_counter()
        write_log(path, args.rows)
        print(f"wrote {args.rows} rows, {path.stat().st_size / 1e6:.1f} MB in {time.perf_counter() - t0:.1f} s")
        out = subprocess.run([sys.executable, "-c", CHILD, str(path), str(args.repeat)], capture_output=True, text=True, check=True)
        n, best, median, rss0, rss1, peak, duration, nprob = out.stdout.split()
        n, best, median = int(n), float(best), float(median)
        scale = 1024 if sys.platform != "darwin" else 1  # ru_maxrss is KiB on Linux, bytes on macOS
        print(f"read_csv_log: {n} rows ({float(duration):.0f} s of log), best of {args.repeat} {best:.2f} s -> "
              f"{n / best / 1e6:.2f} M rows/s; median {median:.2f} s -> {n / median / 1e6:.2f} M rows/s "
              f"({nprob} problems)")
        print(f"peak RSS (ru_maxrss) before read {int(rss0) * scale / 1e6:.0f} MB, after {int(rss1) * scale / 1e6:.0f} MB,"
              f" delta {(int(rss1) - int(rss0)) * scale / 1e6:.0f} MB")
        print(f"peak traced allocations (tracemalloc, second read) {int(peak) / 1e6:.0f} MB")



if __name__ == "__main__":
    main()
