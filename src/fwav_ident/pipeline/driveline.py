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
from fwav_ident.models.driveline import (
    damping_ratio,
    equivalent_damping,
    harmonic_response,
    peak_frequency,
    peak_frequency_linear,
)
from fwav_ident.signal.sinefit import dwell_sine_fits
from fwav_ident.simulation import driveline as sim

KIND = "driveline_sweep"


# ----------------------------------------------------------------------------------------- io
def _cfg(config: dict[str, Any]) -> dict[str, Any]:
    return config.get("driveline", config)


def _load(path, config) -> dict:
    return load_param_file(path, allow_failed=bool(config.get("allow_failed_fits", False)))


def _frequencies(cfg) -> np.ndarray:
    f = cfg["frequency_Hz"]
    return np.linspace(f["min"], f["max"], int(f["n"]))


def _limits(cfg) -> dict[str, float]:
    return {"current_limit_A": float(cfg["current_limit_A"]),
            "stroke_limit_rad": float(np.radians(cfg["stroke_limit_deg"]))}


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


def resonance_summary(p: dict, current_amplitude: float, f_grid) -> dict[str, Any]:
    """Natural and peak frequency of a load, and the peak shift against the damping ratio."""
    f_peak = peak_frequency(current_amplitude, p["J_s"], p["B_l"], p["B_aero"], p["K_s"], p["N"], p["K_t"])
    amp_pk, _ = harmonic_response(2 * np.pi * f_peak, current_amplitude, p["J_s"], p["B_l"],
                                  p["B_aero"], p["K_s"], p["N"], p["K_t"])
    b_eq = equivalent_damping(2 * np.pi * f_peak, amp_pk, p["B_l"], p["B_aero"])
    zeta = float(damping_ratio(b_eq, p["K_s"], p["J_s"]))
    return {"load": p["group"], "load_type": p.get("load_type"), "f0_Hz": p["f0_Hz"],
            "current_amplitude_A": current_amplitude, "f_peak_Hz": f_peak,
            "peak_amplitude_rad": float(amp_pk), "zeta_at_peak": zeta,
            "f_peak_predicted_Hz": float(peak_frequency_linear(p["K_s"], p["J_s"], b_eq)),
            "peak_below_f0": bool(f_peak < p["f0_Hz"])}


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
        amp, lag = harmonic_response(2 * np.pi * pts["frequency_Hz"].to_numpy(dtype=float),
                                     pts["current_amplitude_A"].to_numpy(dtype=float), p["J_s"],
                                     p["B_l"], p["B_aero"], p["K_s"], p["N"], p["K_t"])
        pts = pts.assign(load=p["group"], model_amplitude_rad=amp, model_phase_lag_rad=lag)
        i_full = float(pts["current_amplitude_A"].max()) if len(pts) else 0.1
        f = _frequencies(cfg)
        curve, _ = harmonic_response(2 * np.pi * f, i_full, p["J_s"], p["B_l"], p["B_aero"],
                                     p["K_s"], p["N"], p["K_t"])
        summ = resonance_summary(p, i_full, f)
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
        c = sim.constant_velocity_curves(f, vs, *args, **_limits(cfg))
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
def _readings(cfg) -> dict[str, float]:
    return {k: float(v) for k, v in cfg["motor_inertia"]["readings"].items()}


def _axis(spec) -> np.ndarray:
    return np.linspace(spec["min"], spec["max"], int(spec["n"]))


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
        save_figure(fig_losses, _note_figure("no converged quadratic-damping-motor fit of this load: the loss "
                                 "components are not split"))
    p = sim.drive_parameters(_load(param_path, config))
    chosen = cfg["motor_inertia"]["reading"]
    common = {"velocity_amplitude": cfg["sensitivity_velocity_m_s"], "r_ac": p["r_ac"],
              "J_L": p["J_L"], "B_l": p["B_l"], "B_aero": p["B_aero"], "K_t": p["K_t"], "R": p["R"],
              "N_ref": p["N"], "friction_motor_fraction": cfg["friction_motor_fraction"],
              "f_band_Hz": tuple(cfg["useful_band_Hz"]), **_limits(cfg)}
    gears = np.asarray(cfg["gear_ratios"], dtype=float)
    springs = p["K_s"] * _axis(cfg["spring_factor"])
    gear_rows, spring_rows, summary = [], [], {"load": p["group"], "chosen_reading": chosen,
                                               "readings": {}, "timing_s": {}}
    t0 = time.perf_counter()
    for reading, J_m in _readings(cfg).items():
        J_G = float(sim.gear_inertia(p["J_s"], p["J_L"], J_m, p["N"]))
        g = sim.resonant_efficiency(gears, p["K_s"], J_G=J_G, J_m=J_m, **common)
        s = sim.resonant_efficiency(p["N"], springs, J_G=J_G, J_m=J_m, **common)
        gear_rows.append(pd.DataFrame({"reading": reading, "chosen": reading == chosen,
                                       "gear_ratio": gears, **_op_columns(g)}))
        spring_rows.append(pd.DataFrame({"reading": reading, "chosen": reading == chosen,
                                         "spring_Nm_per_rad": springs, **_op_columns(s)}))
        n_best, e_best = sim.best_feasible(gears, g["efficiency"], g["feasible"])
        k_best, ek_best = sim.best_feasible(springs, s["efficiency"], s["feasible"])
        at = sim.resonant_efficiency(np.array([10.0, 13.0, 15.0]), p["K_s"], J_G=J_G, J_m=J_m, **common)
        eff_at = {f"{n:g}": float(e) for n, e in zip((10, 13, 15), at["efficiency"], strict=True)}
        feas_at = {f"{n:g}": bool(e) for n, e in zip((10, 13, 15), at["feasible"], strict=True)}
        feas_g, feas_s = g["feasible"].astype(bool), s["feasible"].astype(bool)
        summary["readings"][reading] = {
            "J_m_kg_m2": J_m, "J_G_kg_m2": J_G,
            "J_s_at_reference_N_kg_m2": float(sim.total_inertia(p["N"], p["J_L"], J_G, J_m)),
            "J_s_identified_kg_m2": p["J_s"],
            "consistent_with_reference_N": bool(p["J_s"] - p["J_L"] - p["N"] ** 2 * J_m >= 0),
            "best_gear_ratio": n_best, "best_gear_efficiency": e_best, "efficiency_at": eff_at, "feasible_at": feas_at,
            "gear_efficiency_range": _range(g["efficiency"], feas_g),
            "feasible_gear_ratios": gears[feas_g].tolist(),
            "best_spring_Nm_per_rad": k_best, "best_spring_efficiency": ek_best,
            "spring_efficiency_range": _range(s["efficiency"], feas_s)}
    summary["timing_s"]["gear_and_spring"] = time.perf_counter() - t0
    summary["motor_side_friction"] = _friction_for_optimum(p, cfg, 13.0)
    t1 = time.perf_counter()
    J_m = _readings(cfg)[chosen]
    J_G = float(sim.gear_inertia(p["J_s"], p["J_L"], J_m, p["N"]))
    n_grid = _axis(cfg["grid"]["gear_ratio"])
    k_grid = p["K_s"] * _axis(cfg["grid"]["spring_factor"])
    grid = sim.resonant_efficiency(n_grid[:, None], k_grid[None, :], J_G=J_G, J_m=J_m, **common)
    summary["timing_s"]["grid"] = time.perf_counter() - t1
    summary["grid_points"] = int(grid["efficiency"].size)
    ij = np.unravel_index(np.argmax(np.where(grid["feasible"], grid["efficiency"], -np.inf)),
                          grid["efficiency"].shape)
    summary["grid_best"] = {"gear_ratio": float(n_grid[ij[0]]), "spring_Nm_per_rad": float(k_grid[ij[1]]),
                            "efficiency": float(grid["efficiency"][ij])}
    gdf = pd.DataFrame({"gear_ratio": np.repeat(n_grid, k_grid.size),
                        "spring_Nm_per_rad": np.tile(k_grid, n_grid.size),
                        **{k: v.ravel() for k, v in _op_columns(grid).items()}})
    gear_df, spring_df = pd.concat(gear_rows, ignore_index=True), pd.concat(spring_rows, ignore_index=True)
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
    save_figure(fig_grid, grid_figure(n_grid, k_grid, grid["efficiency"], grid["feasible"]))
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
    from fwav_ident.pipeline.driveline_motor import sensitivity_motor
    from fwav_ident.plotting.driveline import grid_figure
    from fwav_ident.plotting.driveline_motor import gear_figure, loss_stack_figure, spring_figure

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


def _friction_for_optimum(p: dict, cfg: dict, target_N: float) -> dict[str, Any]:
    """Share of ``B_l`` that would have to scale with ``N**2`` (motor-side friction) for the
    unconstrained efficiency optimum to sit at ``target_N`` (with constant ``B_l`` the efficiency
    at resonance rises monotonically with ``N``: copper loss falls as ``1/N**2``)."""
    fractions = np.linspace(0.0, 1.0, 201)[:, None]
    N = np.linspace(1.0, 80.0, 791)[None, :]
    J_m = _readings(cfg)[cfg["motor_inertia"]["reading"]]
    J_G = float(sim.gear_inertia(p["J_s"], p["J_L"], J_m, p["N"]))
    b_l = p["B_l"] * ((1 - fractions) + fractions * (N / p["N"]) ** 2)
    op = sim.resonant_efficiency(N, p["K_s"], cfg["sensitivity_velocity_m_s"], p["r_ac"], p["J_L"],
                                 J_G, J_m, b_l, p["B_aero"], p["K_t"], p["R"])
    n_opt = N[0, np.argmax(op["efficiency"], axis=1)]
    inside = (n_opt > N[0, 0]) & (n_opt < N[0, -1])
    f = fractions[:, 0]
    ok = inside & np.isfinite(n_opt)
    frac = (float(np.interp(target_N, n_opt[ok][::-1], f[ok][::-1]))
            if ok.any() and n_opt[ok].min() <= target_N <= n_opt[ok].max() else None)
    return {"target_gear_ratio": target_N, "fraction_for_target": frac,
            "fractions": f[::20].tolist(), "optimum_gear_ratio": n_opt[::20].tolist()}


def _op_columns(op: dict) -> dict[str, np.ndarray]:
    keys = {"f0_Hz": "f0_Hz", "amplitude_rad": "amplitude_rad", "current_amplitude_A": "current_amplitude_A",
            "voltage_amplitude_V": "voltage_amplitude_V", "P_el": "P_el_W", "P_aero": "P_aero_W",
            "P_copper": "P_copper_W", "efficiency": "efficiency", "feasible": "feasible"}
    shape = np.broadcast_shapes(*(np.shape(op[k]) for k in keys))
    return {v: np.broadcast_to(op[k], shape) for k, v in keys.items()}


def _range(eff, feasible) -> float | None:
    e = np.asarray(eff)[np.asarray(feasible, dtype=bool)]
    return float(e.max() - e.min()) if e.size else None


# ----------------------------------------------------------------------------- conclusions
def conclusions(extrema_csv: str, summary_csv: str, torque_json: str, sensitivity_json: str,
                out_csv: str, config: dict[str, Any]) -> pd.DataFrame:
    """The paper's claims beside our numbers (``results/validation/driveline_conclusions.csv``,
    docs/data-contract.md section 5), each with the ``basis`` of the loss terms it rests on."""
    from fwav_ident.pipeline.driveline_claims import build_claims

    cfg = _cfg(config)
    ext = pd.read_csv(extrema_csv)
    summ = pd.read_csv(summary_csv)
    torque = json.loads(Path(torque_json).read_text(encoding="utf-8"))
    sens = json.loads(Path(sensitivity_json).read_text(encoding="utf-8"))
    df = build_claims(ext, summ, torque, sens, cfg)
    write_csv(out_csv, df)
    return df
