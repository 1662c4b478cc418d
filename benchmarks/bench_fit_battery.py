"""Wall time of the joint battery fit on the example data (target < 10 s) and on the Enertech logs.

Run: ``.venv/bin/python benchmarks/bench_fit_battery.py`` (prints; asserts nothing).
The example logs are generated into a temporary folder and read through the CSV reader, as the
pipeline does; the Enertech logs are read from ``raw_data/discharge``. Only the fit calls are
timed (best and median of ``REPEAT``), per form and for the default call (all forms). Also timed:
one model evaluation (``simulate_discharge``) on a one-hour 20 Hz log.
"""

from __future__ import annotations

import hashlib
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from fwav_ident.fitting.battery import ALTERNATIVE_FORMS, fit_battery
from fwav_ident.fitting.paramfile import RunData
from fwav_ident.io.csvlog import read_csv_log
from fwav_ident.io.sidecar import load_sidecar
from fwav_ident.models.battery import simulate_discharge
from fwav_ident.synth.discharge import write_discharge_examples

REPEAT = 3
SEED = 0
REPO = Path(__file__).resolve().parents[1]


def load(paths):
    runs = []
    for p in paths:
        meta, _, _ = load_sidecar(p, "discharge", {})
        table = read_csv_log(p, "discharge", meta).table
        runs.append(RunData(p.stem, table, meta, str(p), hashlib.sha256(p.read_bytes()).hexdigest()))
    return runs


def timed(fn, *args, repeat=REPEAT):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args)
        times.append(time.perf_counter() - t0)
    return min(times), statistics.median(times), out


def report(label, runs):
    n = sum(len(r.table) for r in runs)
    print(f"\n{label}: {len(runs)} logs, {n} samples")
    for forms in ([], *[[f] for f in ALTERNATIVE_FORMS], list(ALTERNATIVE_FORMS)):
        best, med, out = timed(fit_battery, runs, {"alternative_forms": forms})
        name = "+".join(["rate-kernel", *forms])
        last = out[forms[-1]] if forms else out["rate-kernel"]
        st = last["statistics"]
        print(f"  {name:32s} best {best:6.2f} s  median {med:6.2f} s   "
              f"(last form: nfev {st['nfev']}, rmse {1000 * st['rmse']:.2f} mV)")
    for form, d in out.items():
        for run_id, st in d["statistics"]["per_run"].items():
            print(f"    {form:12s} {run_id:40s} RMSE {1000 * st['rmse_V']:6.2f} mV   "
                  f"time to cutoff {st['time_to_cutoff_measured_s']:8.1f} s measured, "
                  f"{st['time_to_cutoff_model_s']:8.1f} s model ({100 * st['time_to_cutoff_error']:+.3f} %)")


def main():
    t = np.cumsum(np.full(72_000, 0.05))
    i = 3.0 * (1 + 0.35 * np.sin(8 * np.pi * t))
    best, med, _ = timed(lambda: simulate_discharge(t, i, 0.37, 2, 1.0, 0.012, 1.25, 25.0, 0.008),
                         repeat=20)
    best_j, med_j, _ = timed(lambda: simulate_discharge(t + 1e-4 * np.sin(t), i, 0.37, 2, 1.0,
                                                        0.012, 1.25, 25.0, 0.008), repeat=20)
    print(f"simulate_discharge, 72 000 samples: uniform {1000 * best:.2f} ms (median {1000 * med:.2f}),"
          f" non-uniform {1000 * best_j:.2f} ms (median {1000 * med_j:.2f})")
    with tempfile.TemporaryDirectory() as tmp:
        report("example data (synth.discharge, seed 0)", load(write_discharge_examples(tmp, SEED)))
    enertech = sorted((REPO / "raw_data" / "discharge").glob("enertech-*.csv"))
    report("Enertech real data (1 C, 2 C)", load(enertech))


if __name__ == "__main__":
    main()
