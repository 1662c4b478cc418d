"""Benchmark: the cost of the flight validation's predicted band, per log and per draw.

Run:  .venv/bin/python benchmarks/bench_flight_band.py [--draws 32] [--runs rr2_example_f1_tlog]

Needs a run's results (``results/flight/<run_id>.json``, ``results/params/servo.json``,
``geartrain.json`` and ``wing/<wing>.json``; ``make run``). Times ``validate_flight_log`` of each
log without the band and with it (config ``flight.validation.band``, the draws overridden by
``--draws``), in CPU seconds of this process, and prints the band's cost per draw and segment.
Writes to a temporary folder; asserts nothing.
"""

from __future__ import annotations

import argparse
import glob
import tempfile
import time
from pathlib import Path

import yaml


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--draws", type=int, default=None, help="draws (default: config)")
    ap.add_argument("--runs", nargs="*", default=None, help="flight run ids (default: all)")
    args = ap.parse_args()

    from fwav_ident.pipeline.flight import load_flight_config, validate_flight_log
    from fwav_ident.pipeline.flight_band import band_options

    flight_cfg = load_flight_config("config/flight.yaml")
    vehicle = yaml.safe_load(Path("config/vehicle.yaml").read_text(encoding="utf-8"))
    config = yaml.safe_load(Path("config/config.yaml").read_text(encoding="utf-8"))
    opts = band_options(flight_cfg, config.get("uncertainty"),
                        (config.get("fit") or {}).get("wing"))
    if opts is None:
        print("flight.validation.band is off in config/flight.yaml: nothing to time")
        return
    if args.draws:
        opts["draws"] = int(args.draws)
    paths = sorted(glob.glob("results/flight/*.json"))
    if args.runs:
        paths = [p for p in paths if Path(p).stem in args.runs]
    if not paths:
        print("no results/flight/<run_id>.json: run `make run` first")
        return
    wings = sorted(glob.glob("results/params/wing/*.json"))
    print(f"{'log':24s} {'segments':>8s} {'no band [s]':>12s} {'band [s]':>10s} "
          f"{'per draw x segment [ms]':>24s}")
    with tempfile.TemporaryDirectory() as tmp:
        for p in paths:
            times = []
            for band in (None, opts):
                t0 = time.process_time()
                v = validate_flight_log(p, "results/params/servo.json",
                                        "results/params/geartrain.json", flight_cfg,
                                        Path(tmp) / "v.json", vehicle_cfg=vehicle,
                                        wing_paths=wings, band=band)
                times.append(time.process_time() - t0)
            n = sum(r.get("status") == "compared" and r.get("role") == "prediction"
                    for r in v.get("segments") or [])
            extra = times[1] - times[0]
            per = 1e3 * extra / max(n * opts["draws"], 1)
            print(f"{Path(p).stem:24s} {n:8d} {times[0]:12.2f} {times[1]:10.2f} {per:24.1f}")
    print(f"draws: {opts['draws']}, level {opts['level']:.2f}, seed {opts['seed']} "
          f"({opts['method']})")


if __name__ == "__main__":
    main()
