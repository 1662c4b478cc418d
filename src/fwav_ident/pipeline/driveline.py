"""Drive-line analysis stage: fitted loads -> tables and figures of [ISMA2018, sec. 3].

Each stage function takes explicit paths and the workflow config (its ``driveline`` section, see
``config/driveline.yaml`` and ``schemas/config_driveline.json``), reads only parameter files
``results/params/driveline/<load>.json`` (and, for the measured frequency response, the ingested
tables of the runs a file lists), and writes atomically.
"""

from __future__ import annotations

import json
import time
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident.atomic import save_figure, write_csv, write_json
from fwav_ident.fitting.paramfile import load_param_file
from fwav_ident.signal.sinefit import dwell_sine_fits
from fwav_ident.simulation import driveline as sim
from fwav_ident.simulation.driveline_sensitivity import limits, sensitivity_default

KIND = "driveline_sweep"


# ----------------------------------------------------------------------------------------- io
def _cfg(config: dict[str, Any]) -> dict[str, Any]:
    return config.get("driveline", config)


def _load(path, config) -> dict:
    return load_param_file(path, allow_failed=bool(config.get("allow_failed_fits", False)))


def _frequencies(cfg) -> np.ndarray:
    f = cfg["frequency_Hz"]
    return np.linspace(f["min"], f["max"], int(f["n"]))


# ----------------------------------------------------------------------- frequency response
def several_gear_ratios(d: dict) -> bool:
    """Whether a default-form group file pools sweeps at several gear ratios (flag
    ``constants_differ`` naming ``N``): its single ``J_s`` and the first run's ``N`` cannot draw
    every sweep, so the default-form analyses leave it out (the motor form covers it)."""
    return any(f.get("code") == "constants_differ" and "'N'" in f.get("message", "")
               for f in d.get("flags", []))


def _run_files(qc_paths: list[str], table_paths: list[str]) -> dict[str, tuple[str, str]]:
    """``{run_id: (qc, table)}`` of the declared inputs (a QC file is named after its run id)."""
    return {Path(q).stem: (q, t) for q, t in zip(qc_paths, table_paths, strict=True)}


def _measured_points(d: dict, files: dict[str, tuple[str, str]]) -> pd.DataFrame:
    frames = []
    for run_id in d.get("runs", []):
        qc, table = files[run_id]
        rec = json.loads(Path(qc).read_text(encoding="utf-8"))
        dw = dwell_sine_fits(pd.read_parquet(table),
                             dwell_s=(rec["metadata"].get("excitation") or {}).get("dwell_s"))
        dw.insert(0, "run_id", run_id)
        frames.append(dw)
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(
        columns=["run_id", "frequency_Hz", "current_amplitude_A", "amplitude_rad", "near_limit"])


def frequency_response(param_paths: list[str], qc_paths: list[str], table_paths: list[str],
                       out_points: str, out_summary: str, out_figure: str,
                       config: dict[str, Any]) -> None:
    """Amplitude vs frequency, measured and model, per load type ([ISMA2018, Figs. 7–9]).

    Writes the dwell table with model amplitudes (``out_points``), one summary row per load
    (``out_summary``: f0, model peak frequency at the sweep's full current, damping ratio at the
    peak and the linear prediction ``f0 sqrt(1 - 2 zeta**2)``) and the figure.
    """
    from fwav_ident.plotting.driveline import frequency_response_figure

    cfg = _cfg(config)
    files = _run_files(qc_paths, table_paths)
    loads, rows, pts_all = [], [], []
    for path in param_paths:
        d = _load(path, config)
        if several_gear_ratios(d):
            continue
        p = sim.drive_parameters(d)
        pts = _measured_points(d, files)
        amp, lag = sim.load_response(p, pts["frequency_Hz"].to_numpy(dtype=float),
                                     pts["current_amplitude_A"].to_numpy(dtype=float))
        pts = pts.assign(load=p["group"], model_amplitude_rad=amp, model_phase_lag_rad=lag)
        i_full = float(pts["current_amplitude_A"].max()) if len(pts) else 0.1
        f = _frequencies(cfg)
        curve, _ = sim.load_response(p, f, i_full)
        summ = sim.resonance_summary(p, i_full)
        rows.append(summ)
        pts_all.append(pts)
        loads.append({"name": p["group"], "load_type": p.get("load_type"), "points": pts,
                      "curve_f_Hz": f, "curve_amplitude_rad": curve, "f0_Hz": p["f0_Hz"],
                      "f_peak_Hz": summ["f_peak_Hz"]})
    write_csv(out_points, pd.concat(pts_all, ignore_index=True) if pts_all else pd.DataFrame())
    write_csv(out_summary, pd.DataFrame(rows))
    save_figure(out_figure, frequency_response_figure(loads))


# -------------------------------------------------------------- power and efficiency (10–11)
def analysis_loads(param_paths: list[str], config) -> list[dict]:
    """Parameter sets of the loads the power analyses use (``analysis_load_types``, wing geometry,
    one gear ratio per group)."""
    types = set(_cfg(config)["analysis_load_types"])
    out = []
    for path in param_paths:
        d = _load(path, config)
        if several_gear_ratios(d):
            continue
        p = sim.drive_parameters(d)
        if p.get("load_type") in types and np.isfinite(p["r_ac"]):
            out.append(p)
    return out


def power_efficiency(param_paths: list[str], out_curves: str, out_extrema: str, fig_power: str,
                     fig_efficiency: str, config: dict[str, Any]) -> dict[str, float]:
    """Input power and efficiency along constant wing-velocity curves (Figs. 10–11), and the
    frequency of minimum power / maximum efficiency of each curve beside f0. Returns wall times."""
    from fwav_ident.plotting.driveline import constant_velocity_figure

    cfg = _cfg(config)
    t0 = time.perf_counter()
    f = _frequencies(cfg)
    vs = np.asarray(cfg["velocity_amplitudes_m_s"], dtype=float)
    curves, ext = [], []
    for p in analysis_loads(param_paths, config):
        args = (p["r_ac"], p["J_s"], p["B_l"], p["B_aero"], p["K_s"], p["N"], p["K_t"], p["R"])
        c = sim.constant_velocity_curves(f, vs, *args, **limits(cfg))
        curves.append(pd.DataFrame({
            "load": p["group"], "velocity_amplitude_m_s": c["velocity_amplitude_m_s"].ravel(),
            "frequency_Hz": c["frequency_Hz"].ravel(), "amplitude_rad": c["amplitude_rad"].ravel(),
            "current_amplitude_A": c["current_amplitude_A"].ravel(),
            "voltage_amplitude_V": c["voltage_amplitude_V"].ravel(), "P_el_W": c["P_el"].ravel(),
            "P_aero_W": c["P_aero"].ravel(), "P_copper_W": c["P_copper"].ravel(),
            "efficiency": c["efficiency"].ravel(), "feasible": c["feasible"].ravel(),
            "f0_Hz": p["f0_Hz"]}))
        f_min = sim.extremum_frequency(vs, *args, quantity="P_el")
        f_eff = sim.extremum_frequency(vs, *args, quantity="efficiency")
        for v, a, b in zip(vs, f_min, f_eff, strict=True):
            ext.append({"load": p["group"], "velocity_amplitude_m_s": v, "f0_Hz": p["f0_Hz"],
                        "f_min_power_Hz": a, "f_max_efficiency_Hz": b,
                        "min_power_rel_dev": a / p["f0_Hz"] - 1, "max_efficiency_rel_dev": b / p["f0_Hz"] - 1})
    cdf = pd.concat(curves, ignore_index=True) if curves else pd.DataFrame(
        columns=["load", "velocity_amplitude_m_s", "frequency_Hz", "P_el_W", "efficiency",
                 "feasible", "f0_Hz"])
    t_compute = time.perf_counter() - t0
    write_csv(out_curves, cdf)
    write_csv(out_extrema, pd.DataFrame(ext))
    save_figure(fig_power,
                constant_velocity_figure(cdf, "P_el_W", "electrical input power <V_m i> [W]",
                                         "Input power at constant wing-velocity amplitude (Fig. 10)"))
    save_figure(fig_efficiency,
                constant_velocity_figure(cdf, "efficiency", "efficiency P_aero/P_el [-]",
                                         "Efficiency at constant wing-velocity amplitude (Fig. 11)"))
    return {"compute_s": t_compute, "total_s": time.perf_counter() - t0}


# ------------------------------------------------------------------------- torques (Fig. 12)
def torque_contributions(param_path: str, out_csv: str, out_json: str, out_figure: str,
                         config: dict[str, Any]) -> dict[str, Any]:
    """Torques over one steady time-integrated cycle at f0 and off resonance (Fig. 12).

    The current amplitude of each case holds the configured wing velocity (harmonic balance);
    the cycle itself is integrated in time. Returns the summary written to ``out_json``.
    """
    from fwav_ident.plotting.driveline import torque_figure

    cfg = _cfg(config)
    p = sim.drive_parameters(_load(param_path, config))
    factors = [1.0, *cfg["off_resonance_factors"]]
    f = p["f0_Hz"] * np.asarray(factors)
    r_ac = p["r_ac"] if np.isfinite(p["r_ac"]) else 1.0
    op = sim.operating_point(2 * np.pi * f, cfg["torque_velocity_m_s"], r_ac, p["J_s"], p["B_l"],
                             p["B_aero"], p["K_s"], p["N"], p["K_t"], p["R"])
    tb = sim.torque_breakdown(f, op["current_amplitude_A"], p["J_s"], p["B_l"], p["B_aero"],
                              p["K_s"], p["N"], p["K_t"])
    names = ["inertial", "spring", "friction", "aero", "motor"]
    frames, summary = [], {"load": p["group"], "velocity_amplitude_m_s": cfg["torque_velocity_m_s"],
                           "cases": []}
    for k, fac in enumerate(factors):
        case = "at f0" if fac == 1.0 else f"{fac:g} x f0"
        frames.append(pd.DataFrame({"load": p["group"], "case": case, "frequency_Hz": f[k],
                                    "time_s": tb["time_s"][k], "angle_rad": tb["angle_rad"][k],
                                    **{f"{n}_Nm": tb[n][k] for n in names}}))
        summary["cases"].append({"case": case, "frequency_Hz": f[k],
                                 "current_amplitude_A": op["current_amplitude_A"][k],
                                 "harmonic_amplitude_Nm": {n: tb["harmonic"][n][k] for n in names},
                                 "spring_inertia_residual": tb["spring_inertia_residual"][k],
                                 "inertial_over_damping": tb["harmonic"]["inertial"][k]
                                 / (tb["harmonic"]["friction"][k] + tb["harmonic"]["aero"][k])})
    df = pd.concat(frames, ignore_index=True)
    write_csv(out_csv, df)
    write_json(out_json, summary)
    save_figure(out_figure, torque_figure(df))
    return summary


# ----------------------------------------------------------------- sensitivity (Figs. 13–14)
def sensitivity(param_path: str, out_gear: str, out_spring: str, out_grid: str, out_json: str,
                fig_gear: str, fig_spring: str, fig_grid: str, config: dict[str, Any], *,
                motor_path: str | None = None, fig_losses: str | None = None) -> dict[str, Any]:
    """Efficiency at the adapted natural frequency vs gear ratio (Fig. 13), spring (Fig. 14) and
    the gear × spring grid; returns the summary (also written to ``out_json``, with wall times).

    With ``motor_path``, a converged ``quadratic-damping-motor`` file, the analyses use the
    identified motor-side losses (:func:`sensitivity_with_motor`); otherwise the default form
    under each rotor-inertia reading, and ``fig_losses`` gets a figure saying why it is empty.
    """
    from fwav_ident.plotting.driveline import grid_figure, sensitivity_figure

    if motor_path is not None:
        d_motor = load_param_file(motor_path, allow_failed=True)
        if d_motor["statistics"].get("success"):
            return sensitivity_with_motor(d_motor, out_gear, out_spring, out_grid, out_json,
                                          fig_gear, fig_spring, fig_grid, fig_losses, config)
    cfg = _cfg(config)
    if fig_losses is not None:
        save_figure(fig_losses, _note_figure("no converged quadratic-damping-motor fit of this "
                                             "load: the loss components are not split"))
    p = sim.drive_parameters(_load(param_path, config))
    summary, gear_df, spring_df, gdf, arr = sensitivity_default(p, cfg)
    n_grid, k_grid = arr["N"], arr["K_s"]
    write_csv(out_gear, gear_df)
    write_csv(out_spring, spring_df)
    write_csv(out_grid, gdf)
    write_json(out_json, summary)
    save_figure(fig_gear,
                sensitivity_figure(gear_df, "gear_ratio", "gear ratio N [-]",
                                   f"{p['group']}: efficiency vs gear ratio at the adapted f0 (Fig. 13)",
                                   cfg["useful_band_Hz"]))
    save_figure(fig_spring,
                sensitivity_figure(spring_df.assign(spring_mNm=spring_df["spring_Nm_per_rad"] * 1e3),
                                   "spring_mNm", "spring stiffness [mN m/rad]",
                                   f"{p['group']}: efficiency vs spring stiffness at the adapted f0 (Fig. 14)",
                                   cfg["useful_band_Hz"]))
    save_figure(fig_grid, grid_figure(n_grid, k_grid, arr["efficiency"], arr["feasible"]))
    return summary


def _note_figure(text: str):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6, 1.5))
    fig.text(0.5, 0.5, text, ha="center", va="center", fontsize=8, wrap=True)
    return fig


def sensitivity_with_motor(d: dict, out_gear: str, out_spring: str, out_grid: str, out_json: str,
                           fig_gear: str, fig_spring: str, fig_grid: str, fig_losses: str | None,
                           config: dict[str, Any]) -> dict[str, Any]:
    """The gear-ratio and spring analyses with the identified motor-side losses: writes the tables,
    the summary (with the binding limit at each gear ratio, also printed) and the figures."""
    from fwav_ident.plotting.driveline import grid_figure
    from fwav_ident.plotting.driveline_motor import gear_figure, loss_stack_figure, spring_figure
    from fwav_ident.simulation.driveline_motor_sensitivity import sensitivity_motor

    cfg = _cfg(config)
    summary, gear, spring, grid, arr = sensitivity_motor(d, cfg)
    for line in summary["binding"]:
        print(line)
    write_csv(out_gear, gear)
    write_csv(out_spring, spring)
    write_csv(out_grid, grid)
    write_json(out_json, summary)
    load = summary["load"]
    v = summary["velocity_amplitude_m_s"]
    save_figure(fig_gear, gear_figure(gear, f"{load}: efficiency and input power vs gear ratio at the adapted "
                                  f"resonance, {v:g} m/s (Fig. 13; identified motor-side losses)"))
    save_figure(fig_spring, spring_figure(spring, f"{load}: efficiency vs spring stiffness at N = "
                                      f"{summary['spring_gear_ratio']:g}, {v:g} m/s (Fig. 14)"))
    save_figure(fig_grid, grid_figure(arr["N"], arr["K_s"], arr["efficiency"], arr["feasible"]))
    if fig_losses is not None:
        save_figure(fig_losses, loss_stack_figure(gear[gear["spring_case"] == "fixed"],
                                      f"{load}: where the input power goes at the adapted resonance "
                                      f"(rig spring), {v:g} m/s"))
    return summary
