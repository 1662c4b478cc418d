"""Gear-ratio and spring analyses of the default drive-line form ([ISMA2018, sec. 3.2.4]).

Efficiency at the adapted natural frequency against the gear ratio (Fig. 13), the spring
stiffness (Fig. 14) and on the gear x spring grid, under each configured rotor-inertia reading,
and the share of ``B_l`` that would have to sit on the motor side to put the optimum at a target
gear ratio. Pure: a parameter dict (:func:`fwav_ident.simulation.driveline.drive_parameters`)
and the ``driveline`` config section in, tables and a summary out;
``pipeline.driveline.sensitivity`` writes them and draws the figures.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident.simulation import driveline as sim


def limits(cfg: dict[str, Any]) -> dict[str, float]:
    """Current and stroke limits of the ``driveline`` config section. [A], [rad]"""
    return {"current_limit_A": float(cfg["current_limit_A"]),
            "stroke_limit_rad": float(np.radians(cfg["stroke_limit_deg"]))}


def readings(cfg) -> dict[str, float]:
    """Rotor inertia of each configured reading. [kg m^2]"""
    return {k: float(v) for k, v in cfg["motor_inertia"]["readings"].items()}


def _axis(spec) -> np.ndarray:
    return np.linspace(spec["min"], spec["max"], int(spec["n"]))



def sensitivity_default(p: dict[str, Any], cfg: dict[str, Any]
                        ) -> tuple[dict, pd.DataFrame, pd.DataFrame, pd.DataFrame, dict]:
    """All tables and the summary of the default-form sensitivity (no files written).

    Parameters
    ----------
    p : dict
        Drive parameters of the load (:func:`fwav_ident.simulation.driveline.drive_parameters`).
    cfg : dict
        The ``driveline`` config section.

    Returns
    -------
    (summary, gear_table, spring_table, grid_table, grid_arrays)
        ``grid_arrays`` holds ``N``, ``K_s`` [N m/rad], ``efficiency`` and ``feasible``.
    """
    chosen = cfg["motor_inertia"]["reading"]
    common = {"velocity_amplitude": cfg["sensitivity_velocity_m_s"], "r_ac": p["r_ac"],
              "J_L": p["J_L"], "B_l": p["B_l"], "B_aero": p["B_aero"], "K_t": p["K_t"], "R": p["R"],
              "N_ref": p["N"], "friction_motor_fraction": cfg["friction_motor_fraction"],
              "f_band_Hz": tuple(cfg["useful_band_Hz"]), **limits(cfg)}
    gears = np.asarray(cfg["gear_ratios"], dtype=float)
    springs = p["K_s"] * _axis(cfg["spring_factor"])
    gear_rows, spring_rows, summary = [], [], {"load": p["group"], "chosen_reading": chosen,
                                               "readings": {}, "timing_s": {}}
    t0 = time.perf_counter()
    for reading, J_m in readings(cfg).items():
        J_G = float(sim.gear_inertia(p["J_s"], p["J_L"], J_m, p["N"]))
        g = sim.resonant_efficiency(gears, p["K_s"], J_G=J_G, J_m=J_m, **common)
        s = sim.resonant_efficiency(p["N"], springs, J_G=J_G, J_m=J_m, **common)
        gear_rows.append(pd.DataFrame({"reading": reading, "chosen": reading == chosen,
                                       "gear_ratio": gears, **op_columns(g)}))
        spring_rows.append(pd.DataFrame({"reading": reading, "chosen": reading == chosen,
                                         "spring_Nm_per_rad": springs, **op_columns(s)}))
        n_best, e_best = sim.best_feasible(gears, g["efficiency"], g["feasible"])
        k_best, ek_best = sim.best_feasible(springs, s["efficiency"], s["feasible"])
        at = sim.resonant_efficiency(np.array([10.0, 13.0, 15.0]), p["K_s"], J_G=J_G, J_m=J_m,
                                     **common)
        eff_at = {f"{n:g}": float(e) for n, e in zip((10, 13, 15), at["efficiency"], strict=True)}
        feas_at = {f"{n:g}": bool(e) for n, e in zip((10, 13, 15), at["feasible"], strict=True)}
        feas_g, feas_s = g["feasible"].astype(bool), s["feasible"].astype(bool)
        summary["readings"][reading] = {
            "J_m_kg_m2": J_m, "J_G_kg_m2": J_G,
            "J_s_at_reference_N_kg_m2": float(sim.total_inertia(p["N"], p["J_L"], J_G, J_m)),
            "J_s_identified_kg_m2": p["J_s"],
            "consistent_with_reference_N": bool(p["J_s"] - p["J_L"] - p["N"] ** 2 * J_m >= 0),
            "best_gear_ratio": n_best, "best_gear_efficiency": e_best, "efficiency_at": eff_at,
            "feasible_at": feas_at,
            "gear_efficiency_range": _range(g["efficiency"], feas_g),
            "feasible_gear_ratios": gears[feas_g].tolist(),
            "best_spring_Nm_per_rad": k_best, "best_spring_efficiency": ek_best,
            "spring_efficiency_range": _range(s["efficiency"], feas_s)}
    summary["timing_s"]["gear_and_spring"] = time.perf_counter() - t0
    summary["motor_side_friction"] = friction_for_optimum(p, cfg, 13.0)
    t1 = time.perf_counter()
    J_m = readings(cfg)[chosen]
    J_G = float(sim.gear_inertia(p["J_s"], p["J_L"], J_m, p["N"]))
    n_grid = _axis(cfg["grid"]["gear_ratio"])
    k_grid = p["K_s"] * _axis(cfg["grid"]["spring_factor"])
    grid = sim.resonant_efficiency(n_grid[:, None], k_grid[None, :], J_G=J_G, J_m=J_m, **common)
    summary["timing_s"]["grid"] = time.perf_counter() - t1
    summary["grid_points"] = int(grid["efficiency"].size)
    ij = np.unravel_index(np.argmax(np.where(grid["feasible"], grid["efficiency"], -np.inf)),
                          grid["efficiency"].shape)
    summary["grid_best"] = {"gear_ratio": float(n_grid[ij[0]]),
                            "spring_Nm_per_rad": float(k_grid[ij[1]]),
                            "efficiency": float(grid["efficiency"][ij])}
    gdf = pd.DataFrame({"gear_ratio": np.repeat(n_grid, k_grid.size),
                        "spring_Nm_per_rad": np.tile(k_grid, n_grid.size),
                        **{k: v.ravel() for k, v in op_columns(grid).items()}})
    gear_df = pd.concat(gear_rows, ignore_index=True)
    spring_df = pd.concat(spring_rows, ignore_index=True)
    arrays = {"N": n_grid, "K_s": k_grid, "efficiency": grid["efficiency"],
              "feasible": grid["feasible"]}
    return summary, gear_df, spring_df, gdf, arrays


def friction_for_optimum(p: dict, cfg: dict, target_N: float) -> dict[str, Any]:
    """Share of ``B_l`` that would have to scale with ``N**2`` (motor-side friction) for the
    unconstrained efficiency optimum to sit at ``target_N`` (with constant ``B_l`` the efficiency
    at resonance rises monotonically with ``N``: copper loss falls as ``1/N**2``)."""
    fractions = np.linspace(0.0, 1.0, 201)[:, None]
    N = np.linspace(1.0, 80.0, 791)[None, :]
    J_m = readings(cfg)[cfg["motor_inertia"]["reading"]]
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


def op_columns(op: dict) -> dict[str, np.ndarray]:
    """Columns of a resonant operating point, named with their units, broadcast to one shape."""
    keys = {"f0_Hz": "f0_Hz", "amplitude_rad": "amplitude_rad",
            "current_amplitude_A": "current_amplitude_A",
            "voltage_amplitude_V": "voltage_amplitude_V", "P_el": "P_el_W", "P_aero": "P_aero_W",
            "P_copper": "P_copper_W", "efficiency": "efficiency", "feasible": "feasible"}
    shape = np.broadcast_shapes(*(np.shape(op[k]) for k in keys))
    return {v: np.broadcast_to(op[k], shape) for k, v in keys.items()}


def _range(eff, feasible) -> float | None:
    e = np.asarray(eff)[np.asarray(feasible, dtype=bool)]
    return float(e.max() - e.min()) if e.size else None
