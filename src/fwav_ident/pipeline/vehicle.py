"""Vehicle stage: cycle tables, trade-space cases, bench, Fig. 13/14 data, tables and figures.

Each function takes explicit input and output paths and the loaded configuration (the Snakemake
``config`` with its ``vehicle`` and ``mission`` sections); outputs are written atomically. The
physics is in :mod:`fwav_ident.simulation`; this module only reads and writes files.
"""

from __future__ import annotations

import json
import logging
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident import atomic
from fwav_ident.fitting.paramfile import (
    constants,
    load_param_file,
    values,
)
from fwav_ident.progress import Progress, progress
from fwav_ident.simulation import tradespace
from fwav_ident.simulation.bandtable import BandwidthTable
from fwav_ident.validation import published

log = logging.getLogger(__name__)


def wing_files(paths, allow_failed: bool = False
               ) -> tuple[dict[str, dict[str, float]], dict[str, str]]:
    """``({wing: {parameter: value}}, {wing: basis})`` from ``results/params/wing/<wing>.json``.

    The basis is ``identified`` for a bench fit and ``flight_calibrated`` for a flight
    calibration (:func:`fwav_ident.pipeline.flight_wing.file_basis`). A flight calibration that
    failed is left out (the wing keeps its config values, ``wing_not_identified``; logged with
    the file's reason); a failed bench fit is refused unless ``allow_failed``.
    """
    from fwav_ident.pipeline.flight_wing import file_basis

    params, bases = {}, {}
    for p in paths:
        raw = json.loads(Path(p).read_text(encoding="utf-8"))
        if file_basis(raw) == "flight_calibrated" and not (raw.get("statistics") or {}).get(
                "success", False):
            log.warning("wing %s: flight calibration %s failed (%s); config values are used",
                        raw.get("group"), p, (raw.get("statistics") or {}).get("message", ""))
            continue
        d = load_param_file(p, allow_failed=allow_failed)
        wing = str(d["group"])
        params[wing] = {k: float(v) for k, v in values(d).items()
                        if k in ("GJ_Nm2", "gk_k2", "EI_Nm2") and v is not None}
        bases[wing] = file_basis(d)
    return params, bases


def wing_parameters(paths, allow_failed: bool = False) -> dict[str, dict[str, float]]:
    """``{wing: {parameter: value}}`` from ``results/params/wing/<wing>.json`` files."""
    return wing_files(paths, allow_failed)[0]


def load_context(servo_path, geartrain_path, battery_path, config: Mapping[str, Any],
                 wing_paths=()) -> tradespace.Context:
    """Read the parameter files and build a :class:`~fwav_ident.simulation.tradespace.Context`.

    ``wing_paths`` are the wings' files (config ``models: wing:``): bench fits and flight
    calibrations; a wing without one keeps its config values.
    """
    allow = bool(config.get("allow_failed_fits", False))
    servo = load_param_file(servo_path, allow_failed=allow)
    gear = load_param_file(geartrain_path, allow_failed=allow)
    batt = load_param_file(battery_path, allow_failed=allow)
    mission = config["mission"]
    n_s = constants(batt).get("n_s", mission.get("cells_series", 2))
    vehicle = config["vehicle"]
    wing_params, wing_bases = wing_files(wing_paths, allow)
    return tradespace.Context(servo=values(servo), geartrain=values(gear), battery=values(batt),
                              n_s=int(n_s), vehicle=vehicle, mission=mission,
                              wing_params=wing_params, wing_bases=wing_bases)


def _write_json(path, obj) -> None:
    atomic.write_json(path, obj)


def _write_csv(path, df: pd.DataFrame) -> None:
    atomic.write_csv(path, df, float_format="%.6g")


def _write_npz(path, arrays: Mapping[str, np.ndarray]) -> None:
    atomic.write_npz(path, arrays)


def load_table(path, ctx: tradespace.Context, wing: str) -> BandwidthTable:
    """A saved cycle table; entries it lacks are solved on demand (and counted)."""
    with np.load(path) as z:
        arrays = {k: z[k] for k in z.files}
    return BandwidthTable.from_arrays(arrays, tradespace.make_result_solver(ctx, ctx.wing(wing)))


def cycle_table(wing: str, servo_path, geartrain_path, battery_path, config, out_path,
                wing_paths=()) -> None:
    """Build and save the per-wing cycle table of the fast path."""
    ctx = load_context(servo_path, geartrain_path, battery_path, config, wing_paths)
    table = tradespace.build_table(ctx, wing)
    w = ctx.wing(wing)
    gk = ctx.cycle_options(wing)["aero"].get("gk_k2", np.nan)
    log.info("wing %s (%s, GJ_Nm2 %.4g, gk_k2 %.3g): %d cycles solved (%d reference cycles, %d "
             "saturated voltage nodes)", wing, ctx.wing_basis(wing), w.GJ_Nm2, gk,
             table.n_solves, table.n_points, len(table) - table.n_points)
    # the wing the table was solved for, beside the table (BandwidthTable.from_arrays ignores it)
    _write_npz(out_path, {**table.to_arrays(), "wing_basis": np.array(ctx.wing_basis(wing)),
                          "wing_params": np.array([w.GJ_Nm2, float(gk), w.EI_root_Nm2]),
                          "wing_param_names": np.array(["GJ_Nm2", "gk_k2", "EI_Nm2"])})


def case(wing: str, capacity_mAh: int, objective: str, table_path, servo_path, geartrain_path,
         battery_path, config, out_path, wing_paths=()) -> None:
    """Run one trade-space case and write its record (summary, initial trim, history)."""
    ctx = load_context(servo_path, geartrain_path, battery_path, config, wing_paths)
    path = ctx.mission.get("path", "fast")
    evaluator = (tradespace.surrogate(ctx, load_table(table_path, ctx, wing), wing) if path == "fast"
                 else None)
    rec = tradespace.run_case(ctx, wing, int(capacity_mAh), objective, evaluator=evaluator)
    rec["path"] = path
    log.info("case %s %s mAh %s: max net lift %.3f N, discharge %.1f s, endurance %.1f s (%s)",
             wing, capacity_mAh, objective, rec["max_net_lift_N"], rec["discharge_time_s"],
             rec["endurance_s"], rec["end_reason"])
    _write_json(out_path, rec)


def wing_cases(wing: str, table_path, servo_path, geartrain_path, battery_path, config,
               out_paths, wing_paths=()) -> None:
    """All trade-space cases of one wing in one job (fast path): the wing's trim curves over the
    voltage once, then every mission; one record per case written to the path among
    ``out_paths`` named ``<wing>_<capacity>_<objective>.json``."""
    ctx = load_context(servo_path, geartrain_path, battery_path, config, wing_paths)
    ts = ctx.mission["tradespace"]
    by_name = {Path(p).name: p for p in out_paths}
    want = [(int(q), o) for q in ts["capacities_mAh"] for o in ts["objectives"]
            if f"{wing}_{int(q)}_{o}.json" in by_name]
    if len(want) != len(by_name):
        raise ValueError(f"wing {wing}: outputs {sorted(by_name)} do not match the trade space's "
                         f"capacities and objectives (config/mission.yaml, mission.tradespace)")
    if ctx.mission.get("path", "fast") != "fast":
        for q, o in progress(want, f"trade space wing {wing} (direct path)", unit="cases"):
            case(wing, q, o, table_path, servo_path, geartrain_path, battery_path, config,
                 by_name[f"{wing}_{q}_{o}.json"], wing_paths)
        return
    sur = tradespace.surrogate(ctx, load_table(table_path, ctx, wing), wing)
    caps = sorted({q for q, _ in want})
    objs = [o for o in ts["objectives"] if any(o == w for _, w in want)]
    bar = Progress(len(want), f"trade space wing {wing}", unit="cases")
    for rec in tradespace.wing_cases(ctx, wing, sur, caps, objs):
        rec["path"] = "fast"
        log.info("case %s %s mAh %s: max net lift %.3f N, discharge %.1f s, endurance %.1f s "
                 "(%s)", wing, rec["capacity_mAh"], rec["objective"], rec["max_net_lift_N"],
                 rec["discharge_time_s"], rec["endurance_s"], rec["end_reason"])
        _write_json(by_name[f"{wing}_{rec['capacity_mAh']}_{rec['objective']}.json"], rec)
        bar.update()


def _read_records(paths) -> list[dict[str, Any]]:
    out = []
    for p in paths:
        r = json.loads(Path(p).read_text(encoding="utf-8"))
        for k in ("max_net_lift_N", "discharge_time_s", "endurance_s", "strouhal_min", "strouhal_max"):
            r[k] = np.nan if r.get(k) is None else r[k]
        out.append(r)
    return out


def collect(case_paths, tradespace_csv, table2_csv) -> None:
    """results/sim/tradespace.csv (contract columns) and the Table 2 analogue."""
    records = _read_records(case_paths)
    _write_csv(tradespace_csv, tradespace.collect(records))
    _write_csv(table2_csv, tradespace.table2(records))


def bench(servo_path, geartrain_path, battery_path, config, out_path, wing_paths=()) -> None:
    """Dry-ice bench endurance runs (docs/model-forms.md section 5) for the configured capacities."""
    ctx = load_context(servo_path, geartrain_path, battery_path, config, wing_paths)
    b = ctx.mission.get("bench", {})
    runs = [tradespace.bench_mission(ctx, b.get("wing", "C"), q)
            for q in b.get("capacities_mAh", [800, 850, 900])]
    _write_json(out_path, {"runs": runs})


def strouhal_sweep(table_path, servo_path, geartrain_path, battery_path, config, out_csv,
                   wing_paths=()) -> None:
    """Fig. 13 data: maximum lift trimmed at each Strouhal target, full charge."""
    ctx = load_context(servo_path, geartrain_path, battery_path, config, wing_paths)
    s = ctx.mission.get("strouhal_sweep", {})
    wing = s.get("wing", "C")
    t = s.get("targets", {})
    targets = np.linspace(float(t.get("lo", 0.30)), float(t.get("hi", 0.40)), int(t.get("n", 41)))
    df = tradespace.strouhal_sweep(ctx, tradespace.surrogate(ctx, load_table(table_path, ctx, wing), wing),
                                   wing, s.get("capacity_mAh", 850), targets)
    _write_csv(out_csv, df)


def bending(table_path, servo_path, geartrain_path, battery_path, config, out_path,
            wing_paths=()) -> None:
    """Fig. 14 data: spar bending over span and cycle for the configured stiffness factors."""
    ctx = load_context(servo_path, geartrain_path, battery_path, config, wing_paths)
    b = ctx.mission.get("bending", {})
    wing = b.get("wing", "C")
    runs = tradespace.bending_cases(ctx, tradespace.surrogate(ctx, load_table(table_path, ctx, wing), wing),
                                    wing,
                                    b.get("capacity_mAh", 850), float(b.get("strouhal", 0.32)),
                                    b.get("stiffness_factors", [1.0, 0.1]))
    _write_json(out_path, {"runs": runs})


def published_table(tradespace_csv, sweep_csv, bending_json, bench_json, case_paths, config,
                    out_csv, wing_paths=(), sensitivity_csv=None) -> None:
    """results/validation/published_comparison.csv ([Roberts2019]'s numbers beside ours); its
    ``mechanism`` column from ``sensitivity_csv`` (:func:`published_sensitivity`)."""
    ts = pd.read_csv(tradespace_csv)
    sweep = pd.read_csv(sweep_csv)
    bend = json.loads(Path(bending_json).read_text(encoding="utf-8"))["runs"]
    bench_runs = json.loads(Path(bench_json).read_text(encoding="utf-8"))["runs"]
    weights = {(r["wing"], r["capacity_mAh"]): r["weight_N"] for r in _read_records(case_paths)}
    wings, bases = wing_files(wing_paths, bool(config.get("allow_failed_fits", False)))
    sens = pd.read_csv(sensitivity_csv) if sensitivity_csv else None
    _write_csv(out_csv, published.comparison(ts, sweep, bend, bench_runs, weights, wings, sens,
                                             wing_bases=bases))


def published_sensitivity(table_paths, servo_path, geartrain_path, battery_path, tradespace_csv,
                          config, out_csv, out_png, wing_paths=()) -> None:
    """results/validation/published_sensitivity.csv and its figure: one-at-a-time sweeps of the
    comparison's quantities (:mod:`fwav_ident.validation.sensitivity`) on the trade space's
    tables (``table_paths``: ``results/sim/tables/<wing>.npz``)."""
    import time

    from fwav_ident.validation import sensitivity

    cpu0 = time.process_time()
    ctx = load_context(servo_path, geartrain_path, battery_path, config, wing_paths)
    evaluators = {Path(p).stem: tradespace.surrogate(ctx, load_table(p, ctx, Path(p).stem), Path(p).stem)
                  for p in table_paths}
    settings = dict(ctx.mission.get("sensitivity", {}))
    paper = {published.KEYS[k]: v for k, v in published.PAPER.items()}
    df = sensitivity.published_sensitivity(ctx, evaluators, pd.read_csv(tradespace_csv), settings,
                                           paper, published.KEYS)
    log.info("sensitivity: %d rows, %.1f s of CPU, %d cycles solved outside the tables",
             len(df), time.process_time() - cpu0,
             sum(int(getattr(e.table, "n_solves", 0)) for e in evaluators.values()))
    _write_csv(out_csv, df)
    from fwav_ident.plotting import sensitivity as plots

    atomic.save_figure(out_png, plots.sensitivity_figure(df), dpi=120, bbox_inches=None)


def figures(case_paths, tradespace_csv, sweep_csv, bending_json, out_dir) -> None:
    """Figures 9-16 analogues as PNG files in ``out_dir``."""
    from fwav_ident.plotting import vehicle as plots

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    records = _read_records(case_paths)
    ts = pd.read_csv(tradespace_csv)
    figs = plots.net_lift_figures(records)
    figs["fig13_lift_vs_strouhal_wingC"] = plots.lift_vs_strouhal(pd.read_csv(sweep_csv))
    figs["fig14_bending_wingC"] = plots.bending_surfaces(
        json.loads(Path(bending_json).read_text(encoding="utf-8"))["runs"])
    figs["fig15_discharge_time"] = plots.end_times(ts, "discharge_time_s", "Time to discharge [s]")
    figs["fig16_endurance"] = plots.end_times(ts, "endurance_s", "Flight endurance [s]")
    for name, fig in figs.items():
        atomic.save_figure(out / f"{name}.png", fig, dpi=120, bbox_inches=None)
