"""Drive-line benchmarks: fit wall time, harmonic-balance vs time-integration fit, analysis times.

Run from the repository root::

    .venv/bin/python benchmarks/bench_driveline.py

It ingests the shipped example sweeps (raw_data/driveline_sweep) into a temporary folder, fits every
load by harmonic balance and by time integration on the same data, prints the wall times, the speed
ratio and the parameter differences, then runs each analysis stage and prints its wall time.
Nothing is asserted: the figures are for the closing note (targets: HB fit >= 20x faster than the
time-integration fit, each analysis < 5 s, the 50 x 50 gear x spring grid < 10 s).
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from fwav_ident.fitting.driveline import DEFAULT_OPTIONS, fit_driveline, fit_points, sweep_points
from fwav_ident.fitting.paramfile import RunData, write_param_file
from fwav_ident.pipeline import driveline as pdl
from fwav_ident.pipeline.ingest import ingest_log
from fwav_ident.pipeline.validate import driveline_conclusions
from fwav_ident.simulation import driveline as sim

REPO = Path(__file__).resolve().parents[1]
RAW = REPO / "raw_data" / "driveline_sweep"
KIND = "driveline_sweep"


def _timed(fn, *args, repeat=1, **kw):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn(*args, **kw)
        best = min(best, time.perf_counter() - t)
    return best, out


def ingest_all(res: Path) -> dict[str, list[RunData]]:
    groups: dict[str, list[RunData]] = {}
    for csv in sorted(RAW.glob("*.csv")):
        if "_gears_" in csv.stem:      # the gear-swap sweeps: benchmarks/bench_driveline_motor.py
            continue
        qc, table = res / "qc" / KIND / f"{csv.stem}.json", res / "ingest" / KIND / f"{csv.stem}.parquet"
        rec = ingest_log(str(csv), KIND, csv.stem, {"air": {"density_kg_m3": 1.225}}, str(table), str(qc))
        run = RunData(csv.stem, pd.read_parquet(table), rec["metadata"], rec["path"], rec["sha256"])
        groups.setdefault(rec["metadata"]["load"]["name"], []).append(run)
    return groups


def bench_fits(groups, res: Path) -> list[str]:
    print("\n== fits: harmonic balance (default) vs time integration, same dwell data ==")
    print(f"{'load':15s} {'HB [s]':>8s} {'TI [s]':>8s} {'ratio':>7s}   "
          "dJ_s [%]  dB_l [%]  dC_D [%]  | HB vs truth: J_s, B_l, C_D [%]")
    paths, t_hb_all, t_ti_all = [], 0.0, 0.0
    for name, runs in groups.items():
        t_hb, hb = _timed(fit_driveline, runs, {}, repeat=3)
        t_ti, ti = _timed(fit_driveline, runs, {"model_amplitude": "time-integration"})
        hb, ti = hb["quadratic-damping"], ti["quadratic-damping"]
        t_hb_all += t_hb
        t_ti_all += t_ti
        truth = runs[0].metadata["synthetic"]["truth"]["driveline"]
        diff = [100 * (ti["parameters"][k]["value"] / hb["parameters"][k]["value"] - 1)
                if hb["parameters"][k]["value"] else 0.0 for k in ("J_s", "B_l", "C_D")]
        err = [100 * (hb["parameters"][k]["value"] / truth[k] - 1) if truth[k] else 0.0
               for k in ("J_s", "B_l", "C_D")]
        print(f"{name:15s} {t_hb:8.3f} {t_ti:8.2f} {t_ti / t_hb:7.0f}x  "
              + "  ".join(f"{x:+8.3f}" for x in diff) + "  | " + ", ".join(f"{x:+.3f}" for x in err))
        d = dict(hb, group=name, runs=[r.run_id for r in runs])
        path = res / "params" / "driveline" / f"{name}.json"
        write_param_file(d, path)
        paths.append(str(path))
    print(f"{'all loads':15s} {t_hb_all:8.3f} {t_ti_all:8.2f} {t_ti_all / t_hb_all:7.0f}x")
    print("\n-- least-squares part only (dwell sine fits done once, shared by both) --")
    print(f"{'load':15s} {'sine fits [s]':>13s} {'HB lsq [s]':>10s} {'TI lsq [s]':>10s} {'ratio':>7s} {'nfev HB/TI':>11s}")
    for name, runs in groups.items():
        t_sf, pts = _timed(sweep_points, runs, DEFAULT_OPTIONS)
        t_hb, (r_hb, _) = _timed(fit_points, pts, DEFAULT_OPTIONS, repeat=3)
        t_ti, (r_ti, _) = _timed(fit_points, pts, {**DEFAULT_OPTIONS, "model_amplitude": "time-integration"})
        print(f"{name:15s} {t_sf:13.3f} {t_hb:10.4f} {t_ti:10.2f} {t_ti / t_hb:7.0f}x {r_hb.nfev:5d}/{r_ti.nfev:<5d}")
    return paths


def bench_analyses(paths, res: Path, config) -> None:
    print("\n== analyses (wall time of each stage, figures included; compute-only in brackets) ==")
    sim_dir, fig = res / "sim", res / "fig"
    ref = next(p for p in paths if "wing4" in p)
    qc = sorted(str(p) for p in (res / "qc" / "driveline_sweep").glob("*.json"))
    tables = [q.replace("/qc/", "/ingest/").replace(".json", ".parquet") for q in qc]
    t, _ = _timed(pdl.frequency_response, paths, qc, tables, str(sim_dir / "pts.csv"),
                  str(sim_dir / "sum.csv"), str(fig / "fr.png"), config)
    print(f"frequency response (Figs. 7-9)        {t:6.2f} s")
    t, tm = _timed(pdl.power_efficiency, paths, str(sim_dir / "curves.csv"), str(sim_dir / "ext.csv"),
                   str(fig / "p.png"), str(fig / "e.png"), config)
    print(f"power + efficiency (Figs. 10-11)      {t:6.2f} s  [{tm['compute_s']:.3f} s]")
    t, _ = _timed(pdl.torque_contributions, ref, str(sim_dir / "tq.csv"), str(sim_dir / "tq.json"),
                  str(fig / "tq.png"), config)
    print(f"torque breakdown (Fig. 12)            {t:6.2f} s")
    t, s = _timed(pdl.sensitivity, ref, str(sim_dir / "g.csv"), str(sim_dir / "s.csv"),
                  str(sim_dir / "grid.csv"), str(sim_dir / "sens.json"), str(fig / "g.png"),
                  str(fig / "s.png"), str(fig / "grid.png"), config)
    print(f"sensitivity (Figs. 13-14 + grid)      {t:6.2f} s  [gear+spring {s['timing_s']['gear_and_spring']:.4f} s, "
          f"{s['grid_points']}-point grid {s['timing_s']['grid']:.4f} s]")
    t, df = _timed(driveline_conclusions, str(sim_dir / "ext.csv"), str(sim_dir / "sum.csv"),
                   str(sim_dir / "tq.json"), str(sim_dir / "sens.json"), str(sim_dir / "concl.csv"), config)
    print(f"conclusions table                     {t:6.2f} s")
    p = sim.drive_parameters(__import__("json").loads(Path(ref).read_text()))
    n = np.linspace(2, 40, 50)[:, None]
    k = p["K_s"] * np.linspace(0.5, 2, 50)[None, :]
    J_G = float(sim.gear_inertia(p["J_s"], p["J_L"], 5e-10, p["N"]))
    t, _ = _timed(sim.resonant_efficiency, n, k, 3.0, p["r_ac"], p["J_L"], J_G, 5e-10, p["B_l"],
                  p["B_aero"], p["K_t"], p["R"], repeat=20)
    print(f"50 x 50 gear x spring grid alone      {1e3 * t:6.2f} ms")
    with pd.option_context("display.max_colwidth", 140, "display.width", 220):
        print("\n== results/validation/driveline_conclusions.csv (default form) ==")
        print(df[["claim", "ours", "agrees"]].to_string(index=False))


def main() -> None:
    config = yaml.safe_load((REPO / "config" / "driveline.yaml").read_text())
    with tempfile.TemporaryDirectory() as tmp:
        res = Path(tmp)
        t, groups = _timed(ingest_all, res)
        print(f"ingest of {sum(len(v) for v in groups.values())} shipped sweeps: {t:.2f} s")
        paths = bench_fits(groups, res)
        bench_analyses(paths, res, config)


if __name__ == "__main__":
    main()
