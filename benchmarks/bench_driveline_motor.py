"""Benchmarks of the form quadratic-damping-motor: joint-fit time, HB vs time integration.

Run from the repository root::

    .venv/bin/python benchmarks/bench_driveline_motor.py [--quick]

1. Ingests the shipped gear-swap sweeps (raw_data/driveline_sweep/wing*_gears_*) and times the
   joint fit of each load over its gear ratios (whole ``fit_driveline`` call: sine fits, default
   form, motor form; and the motor form's least squares alone), with the recovery against the
   sidecars' truths. Target: <= 5 s per load.
2. Times harmonic balance (first harmonic, and eight harmonics) and time integration on the
   same sweep (the dwells of one sweep at the identified parameters) and prints their agreement.
   Target: HB >= 20x faster at 1 % in amplitude and 2 deg in phase.
3. Prints both balances' agreement and speed-up against the ratio of Coulomb to drive torque.
4. Prints the gear-ratio analysis: best N, binding limit at each N.

Nothing is asserted; the figures go into docs/driveline.md.
"""

from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from fwav_ident.fitting.driveline import DEFAULT_OPTIONS, fit_driveline, fit_points, sweep_points
from fwav_ident.fitting.driveline_motor import fit_motor, model_response
from fwav_ident.fitting.paramfile import RunData
from fwav_ident.models import driveline as dl
from fwav_ident.models import driveline_motor as dm
from fwav_ident.pipeline.ingest import ingest_log
from fwav_ident.simulation.driveline_motor_sensitivity import sensitivity_motor

REPO = Path(__file__).resolve().parents[1]
RAW = REPO / "raw_data" / "driveline_sweep"
KIND = "driveline_sweep"
TERMS = ("J_load", "J_m", "B_load", "B_m", "T_c", "C_D")


def _timed(fn, *args, repeat=1, **kw):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn(*args, **kw)
        best = min(best, time.perf_counter() - t)
    return best, out


def ingest(res: Path) -> dict[str, list[RunData]]:
    groups: dict[str, list[RunData]] = {}
    for csv in sorted(RAW.glob("wing*_gears_*.csv")):
        qc, table = res / f"{csv.stem}.json", res / f"{csv.stem}.parquet"
        rec = ingest_log(
            str(csv), KIND, csv.stem, {"air": {"density_kg_m3": 1.225}}, str(table), str(qc)
        )
        groups.setdefault(rec["metadata"]["load"]["name"], []).append(
            RunData(csv.stem, pd.read_parquet(table), rec["metadata"], rec["path"], rec["sha256"])
        )
    return groups


def bench_fits(groups) -> dict[str, dict]:
    print("== joint fit per load over its gear ratios (target <= 5 s per load) ==")
    print(
        f"{'load':22s} {'fit_driveline [s]':>17s} {'motor lsq [s]':>13s} {'nfev':>5s}  "
        + "  ".join(f"{k:>7s}" for k in TERMS)
        + "   corr(B_load,B_m)  dAIC"
    )
    out = {}
    for name, runs in groups.items():
        t_all, forms = _timed(fit_driveline, runs, {})
        pts = sweep_points(runs, DEFAULT_OPTIONS)
        res, mask = fit_points(pts, DEFAULT_OPTIONS)
        t_m, d = _timed(fit_motor, pts, mask, res.params.valuesdict(), DEFAULT_OPTIONS)
        truth = runs[0].metadata["synthetic"]["truth"]["driveline"]
        err = [100 * (d["parameters"][k]["value"] / truth[k] - 1) for k in TERMS]
        d_aic = (
            forms["quadratic-damping-motor"]["statistics"]["aic"]
            - forms["quadratic-damping"]["statistics"]["aic"]
        )
        print(
            f"{name:22s} {t_all:17.2f} {t_m:13.2f} {d['statistics']['nfev']:5d}  "
            + "  ".join(f"{x:+6.2f}%" for x in err)
            + f"   {d['correlation'].get('B_load,B_m', float('nan')):+.3f}          {d_aic:.0f}"
        )
        out[name] = dict(forms["quadratic-damping-motor"], group=name)
        out[name]["_points"] = (pts, mask)
    return out


def bench_hb_vs_ti(d: dict) -> None:
    print("\n== harmonic balance vs time integration, same sweep (target HB >= 20x faster) ==")
    pts, mask = d.pop("_points")
    p = {k: v["value"] for k, v in d["parameters"].items()}
    w_eps = d["constants"]["w_eps"]["value"]
    runs = pts.table["run_id"].to_numpy()
    for run in sorted(set(runs[mask]))[:2]:
        sel = mask & (runs == run)
        t_ti, (a_ti, l_ti) = _timed(model_response, pts, sel, p, w_eps, method="time-integration")
        for label, method, rep in (
            ("HB (1st harmonic)", "harmonic-balance", 20),
            ("HB (8 harmonics) ", "multi-harmonic", 3),
        ):
            t_hb, (a_hb, l_hb) = _timed(
                model_response, pts, sel, p, w_eps, method=method, repeat=rep
            )
            print(
                f"{run:20s} {int(sel.sum())} dwells: {label} {1e3 * t_hb:8.2f} ms, "
                f"TI {t_ti:6.2f} s, "
                f"ratio {t_ti / t_hb:7.0f}x; "
                f"max |dA/A| {100 * np.max(np.abs(a_hb / a_ti - 1)):.3f} %, "
                f"max |d phase| {np.degrees(np.max(np.abs(l_hb - l_ti))):.3f} deg"
            )


def bench_coulomb_scan(fractions) -> None:
    print(
        "\n== HB vs integration against the ratio of Coulomb to drive torque (wing 4, N = 13, "
        "0.30 A, 16-26 Hz in 0.5 Hz steps) =="
    )
    K_s, K_t, N = 9.815e-3, 8.1e-4, 13.0
    J_s = dm.total_inertia(N, 3.64e-7 + 1.846e-7, 5e-10)
    B_aero = float(dl.aero_damping(1.225, 0.0633, 0.020, 0.57, 3.4, 2))
    w = 2 * np.pi * np.arange(16.0, 26.01, 0.5)
    for frac in fractions:
        t_c = frac * K_t * 0.3
        eps = 0.02 * float(
            np.min(
                w * dm.harmonic_response(w, 0.3, J_s, 1e-6, 5e-9, t_c, 1.0, B_aero, K_s, N, K_t)[0]
            )
        )
        args = (w, 0.3, J_s, 1e-6, 5e-9, t_c, eps, B_aero, K_s, N, K_t)
        t_ti, ti = _timed(dm.steady_response_integrated, *args)
        t1, hb = _timed(dm.harmonic_response, *args, repeat=5)
        t8, hm = _timed(dm.harmonic_response_multi, *args, repeat=2)
        print(
            f"T_c/(K_t I) = {frac:4.2f}: "
            f"1st harmonic {100 * np.max(np.abs(hb[0] / ti[0] - 1)):6.3f} % "
            f"{np.degrees(np.max(np.abs(hb[1] - ti[1]))):6.3f} deg ({t_ti / t1:6.0f}x faster); "
            f"8 harmonics {100 * np.max(np.abs(hm[0] / ti[0] - 1)):6.3f} % "
            f"{np.degrees(np.max(np.abs(hm[1] - ti[1]))):6.3f} deg ({t_ti / t8:4.0f}x faster); "
            f"TI {t_ti:.1f} s"
        )


def bench_analysis(d: dict) -> None:
    cfg = yaml.safe_load((REPO / "config" / "driveline.yaml").read_text())["driveline"]
    t, (summary, *_rest) = _timed(sensitivity_motor, d, cfg)
    print(
        f"\n== gear-ratio and spring analyses of {d['group']} ({t:.2f} s; 50 x 50 grid "
        f"{1e3 * summary['timing_s']['grid']:.1f} ms) =="
    )
    for case, c in summary["cases"].items():
        print(
            f"{case} spring: best feasible N = {c['best_gear_ratio']:g} (efficiency "
            f"{c['best_gear_efficiency']:.3f}); efficiency at {c['efficiency_at']}"
        )
    u = summary["unconstrained_optimum"]
    print(
        f"optimum without limits: N = {u['gear_ratio']:.2f} (efficiency {u['efficiency']:.3f}); "
        f"spring range at N = {summary['spring_gear_ratio']:g}: "
        f"{summary['spring_efficiency_range']:.2e}"
    )
    print("\n".join(summary["binding"]))


def main() -> None:
    quick = "--quick" in sys.argv
    with tempfile.TemporaryDirectory() as tmp:
        groups = ingest(Path(tmp))
        fits = bench_fits(groups)
        first = next(iter(fits.values()))
        bench_analysis({k: v for k, v in first.items() if k != "_points"})
        bench_hb_vs_ti(first)
    bench_coulomb_scan((0.08, 0.5) if quick else (0.04, 0.08, 0.15, 0.25, 0.3, 0.4, 0.5))


if __name__ == "__main__":
    main()
