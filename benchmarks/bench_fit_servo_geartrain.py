"""Wall time of the servo and geartrain fits on the example data (target < 2 s each).

Run: ``.venv/bin/python benchmarks/bench_fit_servo_geartrain.py`` (prints; asserts nothing).
The example logs are generated into a temporary folder and read through the CSV reader, as the
pipeline does; only the fit calls are timed (best and median of ``REPEAT``).
"""

from __future__ import annotations

import hashlib
import statistics
import tempfile
import time
from pathlib import Path

from fwav_ident.fitting.geartrain import fit_geartrain
from fwav_ident.fitting.paramfile import RunData
from fwav_ident.fitting.servo import fit_servo
from fwav_ident.io.csvlog import read_csv_log
from fwav_ident.io.sidecar import load_sidecar
from fwav_ident.synth.dynamometer import write_dynamometer_examples
from fwav_ident.synth.geartrain import write_geartrain_examples

REPEAT = 5
SEED = 1


def load(paths, kind):
    runs = []
    for p in paths:
        meta, _, _ = load_sidecar(p, kind, {})
        table = read_csv_log(p, kind, meta).table
        runs.append(RunData(p.stem, table, meta, str(p), hashlib.sha256(p.read_bytes()).hexdigest()))
    return runs


def timed(fn, *args):
    times = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        fn(*args)
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times)


def main():
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        t0 = time.perf_counter()
        dyn = write_dynamometer_examples(tmp / "dynamometer", SEED)
        gts = write_geartrain_examples(tmp / "geartrain_sweep", SEED)
        t_synth = time.perf_counter() - t0
        t0 = time.perf_counter()
        dyn_runs, gt_runs = load(dyn, "dynamometer"), load(gts, "geartrain_sweep")
        t_read = time.perf_counter() - t0
        n_dyn = sum(len(r.table) for r in dyn_runs)
        n_gt = sum(len(r.table) for r in gt_runs)
        print(f"synthetic examples written in {t_synth:.3f} s, read in {t_read:.3f} s")
        best, med = timed(fit_servo, dyn_runs, {})
        print(f"fit_servo      ({len(dyn_runs)} logs, {n_dyn} samples, both forms): "
              f"best {best:.3f} s, median {med:.3f} s  (target < 2 s)")
        best, med = timed(fit_geartrain, gt_runs, {})
        print(f"fit_geartrain  ({len(gt_runs)} log, {n_gt} samples): "
              f"best {best:.3f} s, median {med:.3f} s  (target < 2 s)")


if __name__ == "__main__":
    main()
