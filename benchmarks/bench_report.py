"""Benchmark: validation-report build time, and flight-analysis time per log.

Run:  .venv/bin/python benchmarks/bench_report.py [--params 40] [--figures 30] [--rows 200]

Fabricates a results tree in a temporary folder (inventory, QC records, parameter files, PNG
figures, a trade-space table, flight analyses) and times ``build_report`` on it; then times
``analyse_flight`` on a synthetic 10-minute flight log. Prints the figures; asserts nothing.
"""

from __future__ import annotations

import argparse
import json
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd


def fabricate(root: Path, n_params: int, n_figures: int, n_rows: int):
    from matplotlib.figure import Figure

    from fwav_ident.pipeline.report import ReportInputs

    res = root / "results"
    (res / "qc").mkdir(parents=True)
    rows = ["run_id\tkind\tpath\tsha256\tstatus\treason"]
    qc = []
    for i in range(n_rows):
        status = "rejected" if i % 17 == 0 else "accepted"
        rows.append(f"log{i}\tdischarge\traw_data/discharge/log{i}.csv\t{'0' * 64}\t{status}\t"
                    + ("text in a numeric column" if status == "rejected" else ""))
        p = res / "qc" / "discharge" / f"log{i}.json"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps({"run_id": f"log{i}", "kind": "discharge", "status": status, "problems": [],
                                 "metadata": {"synthetic": {"truth": {"battery": {"K1": 0.04}}}}}))
        qc.append(str(p))
    (res / "qc" / "inventory.tsv").write_text("\n".join(rows) + "\n")
    params, figs = [], []
    models = ("servo", "geartrain", "battery", "driveline")
    for i in range(n_params):
        model = models[i % 4]
        p = res / "params" / model / f"g{i}.json"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps({"model": model, "form": "default", "group": f"g{i}", "runs": [f"log{i}"],
                                 "parameters": {f"p{k}": {"value": 1.0 + k, "stderr": 0.1, "unit": "-"} for k in range(8)},
                                 "statistics": {"success": i % 9 != 0, "rmse": 0.01, "aic": -10.0, "bic": -9.0}}))
        params.append(str(p))
    for i in range(n_figures):
        fig = Figure(figsize=(5, 3.5))
        ax = fig.add_subplot()
        ax.plot(np.arange(100), np.sin(np.arange(100) / (3 + i)))
        ax.set_xlabel("time [s]")
        p = res / "figures" / models[i % 4] / f"g{i % n_params}" / f"fig{i}.png"
        p.parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(p, dpi=100)
        figs.append(str(p.parent))
    trade = res / "sim" / "tradespace.csv"
    trade.parent.mkdir(parents=True)
    trade.write_text("wing,capacity_mAh,objective,max_net_lift_N\n"
                     + "".join(f"{w},{c},max_lift,0.1\n" for w in "ABCD" for c in range(400, 1900, 100)))
    return ReportInputs(inventory=str(res / "qc" / "inventory.tsv"), qc=qc, params=params,
                        fit_figures=sorted(set(figs)), vehicle_tables=[str(trade)])


def synthetic_flight(duration_s: float, rng) -> pd.DataFrame:
    tp = np.arange(0, duration_s, 0.005)
    ts = np.arange(0, duration_s, 0.1)
    sig = {"plunge_left_rad": (tp, 0.4 * np.sin(8 * np.pi * tp) + 0.01 * rng.standard_normal(tp.size)),
           "plunge_right_rad": (tp, 0.4 * np.sin(8 * np.pi * tp) + 0.01 * rng.standard_normal(tp.size)),
           "airspeed_m_s": (ts, 5 + 0.1 * rng.standard_normal(ts.size)),
           "heading_rad": (ts, np.mod(0.3 * np.floor(ts / 60.0), 2 * np.pi)),
           "roll_rad": (ts, 0.02 * rng.standard_normal(ts.size)), "pitch_rad": (ts, 0.35 + 0 * ts),
           "climb_m_s": (ts, 0.05 * rng.standard_normal(ts.size)),
           "voltage_V": (ts, 7.4 + 0 * ts), "current_A": (ts, 3.4 + 0 * ts)}
    return pd.concat([pd.DataFrame({"time_s": t, "signal": n, "value": v}) for n, (t, v) in sig.items()],
                     ignore_index=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--params", type=int, default=40)
    ap.add_argument("--figures", type=int, default=30)
    ap.add_argument("--rows", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()

    import matplotlib

    matplotlib.use("Agg")
    from fwav_ident.pipeline.report import build_report
    from fwav_ident.signal.segments import SteadyBands
    from fwav_ident.validation.flight import PlungeOptions, analyse_flight

    info = {"created": "bench", "commit": "bench", "dirty": False, "versions": {}}
    with tempfile.TemporaryDirectory() as tmp:
        inputs = fabricate(Path(tmp), args.params, args.figures, args.rows)
        times = []
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            index = build_report(inputs, Path(tmp) / "reports" / "validation", info=info)
            times.append(time.perf_counter() - t0)
        size = index.stat().st_size
    print(f"report build: {args.params} parameter files, {args.figures} figures, {args.rows} inventory rows: "
          f"best {min(times):.3f} s, median {np.median(times):.3f} s over {args.repeat} runs; "
          f"index.html {size / 1024:.0f} KiB")

    rng = np.random.default_rng(1)
    table = synthetic_flight(600.0, rng)
    t0 = time.perf_counter()
    result, _ = analyse_flight(table, run_id="bench", mass_kg=0.375, semi_span_m=0.56, bands=SteadyBands(),
                               options=PlungeOptions())
    dt = time.perf_counter() - t0
    print(f"flight analysis: 600 s log, {len(table)} samples, {len(result['segments'])} segments: {dt:.3f} s")


if __name__ == "__main__":
    main()
