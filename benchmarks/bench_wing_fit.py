"""Wing fit benchmark: wall time of the torsion-gk fit of the shipped wing-bench logs.

Run from the repository root::

    .venv/bin/python benchmarks/bench_wing_fit.py [--per-run] [WING ...]

It reads raw_data/wing_bench (through each sidecar's column mapping; the ingest stage's reader is
not needed for a timing), reduces every log to its dwells, and fits one wing (C) and then all the
wings given (default A-D), printing the wall and CPU time of each fit (dwell extraction
included), the fitted values against the sidecar truth, the number of model evaluations and the
flags. Nothing is asserted (goal: <= 20 s wall per wing). On a loaded machine the CPU time is the
figure to compare.

``--per-run`` adds what the workflow's ``fit_wing_<wing>`` job does after the joint fit: one fit
per log, started from the joint optimum and warm started from its cycles (pipeline/wing.py), each
printed with its CPU time and model evaluations, and the job's total.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from fwav_ident.fitting.wing import fit_wing
from fwav_ident.models.cycle import cycle_options_from_config
from fwav_ident.signal.dwells import dwell_records
from fwav_ident.vehicle_config import wing_from_config

REPO = Path(__file__).resolve().parents[1]
RAW = REPO / "raw_data" / "wing_bench"
CFG = yaml.safe_load((REPO / "config" / "vehicle.yaml").read_text(encoding="utf-8"))


def read_log(path: Path) -> tuple[dict, pd.DataFrame]:
    """Sidecar and canonical table (``time_s, lift_N, thrust_N, angle_rad``) of a bench log."""
    side = yaml.safe_load(path.with_suffix(".yaml").read_text(encoding="utf-8"))
    cols = side["columns"]
    raw = pd.read_csv(path, comment="#")

    def col(key):
        v = raw[cols[key]["name"]].to_numpy(float) * float(cols[key].get("scale", 1.0))
        return np.deg2rad(v) if cols[key].get("unit") == "deg" else v

    return side, pd.DataFrame({"time_s": col("time"), "lift_N": col("lift"),
                               "thrust_N": col("thrust"), "angle_rad": col("angle")})


def fit_one(name: str, per_run: bool = False) -> dict:
    t0 = time.perf_counter()
    c0 = time.process_time()
    logs, truth = {}, {}
    for p in sorted(RAW.glob(f"wing{name}_*.csv")):
        side, table = read_log(p)
        truth = side["synthetic"]["truth"]["wing"]
        logs[p.name] = dwell_records(table, airspeed_m_s=side["stand"]["airspeed_m_s"],
                                     mount_angle_rad=side["stand"]["mount_angle_rad"],
                                     source=p.name)
    recs = [d for ds in logs.values() for d in ds]
    wing, cyc, warm = wing_from_config(name, CFG), cycle_options_from_config(CFG), {}
    out = fit_wing(recs, wing, cyc, warm=warm)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    p = out["parameters"]
    print(f"wing {name}: {len(recs)} dwells, fit {wall:.1f} s wall ({cpu:.1f} s CPU), "
          f"{out['statistics']['model_evaluations']} model evaluations on the fit grid + "
          f"{out['statistics'].get('model_evaluations_coarse', 0)} on the start stage's; "
          f"GJ {p['GJ_Nm2']['value']:.4f} (truth {truth['GJ_Nm2']}, "
          f"{p['GJ_Nm2']['value'] / truth['GJ_Nm2'] - 1:+.1%}), "
          f"gk_k2 {p['gk_k2']['value']:.3f} (truth {truth['gk_k2']}, "
          f"{p['gk_k2']['value'] / truth['gk_k2'] - 1:+.1%}); "
          f"flags {[f['code'] for f in out['flags']]}", flush=True)
    if per_run:
        start = {n: p[n]["value"] for n in ("GJ_Nm2", "gk_k2")}
        for log, ds in logs.items():
            c1 = time.process_time()
            one = fit_wing(ds, wing, cyc, warm=warm, start=start)
            q, st = one["parameters"], one["statistics"]
            print(f"  per-run {log}: {time.process_time() - c1:.1f} s CPU, "
                  f"{st['model_evaluations']} + {st.get('model_evaluations_coarse', 0)} model "
                  f"evaluations; GJ {q['GJ_Nm2']['value'] / truth['GJ_Nm2'] - 1:+.1%}, gk_k2 "
                  f"{q['gk_k2']['value'] / truth['gk_k2'] - 1:+.1%}; flags "
                  f"{[f['code'] for f in one['flags']]}", flush=True)
        print(f"  wing {name} job (joint + {len(logs)} per-run fits): "
              f"{time.perf_counter() - t0:.1f} s wall ({time.process_time() - c0:.1f} s CPU)",
              flush=True)
    return {"wall_s": wall}


def main(wings: list[str], per_run: bool = False) -> None:
    t0 = time.perf_counter()
    c0 = time.process_time()
    for w in wings:
        fit_one(w, per_run)
    print(f"all {len(wings)} wing(s): {time.perf_counter() - t0:.1f} s wall "
          f"({time.process_time() - c0:.1f} s CPU; goal <= 20 s wall per wing)")


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a != "--per-run"]
    main(args or ["A", "B", "C", "D"], per_run="--per-run" in sys.argv[1:])
