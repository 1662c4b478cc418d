"""Gear-ratio and spring analyses with the identified motor-side losses (no files written).

From the ``quadratic-damping-motor`` group file of the sensitivity load
(``results/params/driveline/<load>.quadratic-damping-motor.json``, as a dict) it builds the
gear-ratio table (fixed and adapted spring), the spring table at a fixed gear ratio, the gear x
spring grid and the summary (best feasible gear ratio, binding limit at each N, the basis of each
loss term); ``pipeline.driveline.sensitivity_with_motor`` writes them and the figures.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident.simulation import driveline_motor as sm

#: Gear ratios whose efficiency the summary lists (seed's recommendation and range, our sweeps).
LISTED_GEAR_RATIOS = (10.0, 13.0, 15.0, 16.0)
_POWER_COLS = {
    "P_el": "P_el_W",
    "P_aero": "P_aero_W",
    "P_copper": "P_copper_W",
    "P_load": "P_load_W",
    "P_motor_viscous": "P_motor_viscous_W",
    "P_motor_coulomb": "P_motor_coulomb_W",
    "P_motor_mech": "P_motor_mech_W",
}


def _columns(op: dict) -> dict[str, np.ndarray]:
    keys = {
        "f_Hz": "f_Hz",
        "f0_Hz": "f0_Hz",
        "J_s": "J_s_kg_m2",
        "amplitude_rad": "amplitude_rad",
        "current_amplitude_A": "current_amplitude_A",
        "voltage_amplitude_V": "voltage_amplitude_V",
        **_POWER_COLS,
        "efficiency": "efficiency",
        **{f"ratio_{k}": f"ratio_{k}" for k in sm.LIMITS},
        "binding_limit": "binding_limit",
        "feasible": "feasible",
    }
    shape = np.broadcast_shapes(*(np.shape(op[k]) for k in keys))
    return {v: np.broadcast_to(op[k], shape).ravel() for k, v in keys.items()}


def limits(cfg: dict, p: dict) -> dict[str, Any]:
    """Feasibility limits: config current and stroke limits, useful band, and the supply voltage
    (the sidecar's ``drive.supply_voltage_V`` when the fit carries it, else config)."""
    v_sup = p.get("V_supply")
    return {
        "current_limit_A": float(cfg["current_limit_A"]),
        "stroke_limit_rad": float(np.radians(cfg["stroke_limit_deg"])),
        "supply_voltage_V": float(v_sup if v_sup is not None else cfg["supply_voltage_V"]),
        "f_band_Hz": tuple(cfg["useful_band_Hz"]),
    }


def _axis(spec) -> np.ndarray:
    return np.linspace(spec["min"], spec["max"], int(spec["n"]))


def gear_table(p: dict, cfg: dict) -> pd.DataFrame:
    """Operation at the adapted resonance vs gear ratio, with the rig's (``fixed``) spring and with
    the spring re-chosen per gear ratio to hold the rig's natural frequency at the reference N
    (``adapted``)."""
    lim = limits(cfg, p)
    gears = np.asarray(cfg["gear_ratios"], dtype=float)
    v = cfg["sensitivity_velocity_m_s"]
    drive = sm.MotorDrive.from_parameters(p)
    f_ref = float(
        sm.natural_frequency(p["K_s"], sm.dm.total_inertia(p["N_ref"], p["J_load"], p["J_m"]))
    )
    springs = {
        "fixed": np.full(gears.shape, p["K_s"]),
        "adapted": sm.adapted_spring(gears, p["J_load"], p["J_m"], f_ref),
    }
    frames = []
    for case, ks in springs.items():
        op = sm.at_resonance(gears, ks, v, p["r_ac"], drive, **lim)
        frames.append(
            pd.DataFrame(
                {"spring_case": case, "gear_ratio": gears, "spring_Nm_per_rad": ks, **_columns(op)}
            )
        )
    return pd.concat(frames, ignore_index=True)


def spring_table(p: dict, cfg: dict) -> pd.DataFrame:
    """Efficiency vs spring at the fixed gear ratio ``spring_gear_ratio``: at each spring's adapted
    resonance, and at the fixed frequency of the rig spring's resonance."""
    lim = limits(cfg, p)
    N = float(cfg.get("spring_gear_ratio", p["N_ref"]))
    ks = p["K_s"] * _axis(cfg["spring_factor"])
    v = cfg["sensitivity_velocity_m_s"]
    drive = sm.MotorDrive.from_parameters(p)
    res = sm.at_resonance(N, ks, v, p["r_ac"], drive, **lim)
    J_s = float(sm.dm.total_inertia(N, p["J_load"], p["J_m"]))
    w_fix = 2 * np.pi * float(sm.natural_frequency(p["K_s"], J_s))
    fix = sm.operating_point(w_fix, v, p["r_ac"], N, ks, drive, **lim)
    return pd.concat(
        [
            pd.DataFrame(
                {
                    "case": "adapted resonance",
                    "gear_ratio": N,
                    "spring_Nm_per_rad": ks,
                    **_columns(res),
                }
            ),
            pd.DataFrame(
                {
                    "case": "fixed frequency",
                    "gear_ratio": N,
                    "spring_Nm_per_rad": ks,
                    **_columns(fix),
                }
            ),
        ],
        ignore_index=True,
    )


def _case_summary(df: pd.DataFrame) -> dict[str, Any]:
    n_best, e_best = sm.best_feasible(
        df["gear_ratio"].to_numpy(), df["efficiency"].to_numpy(), df["feasible"].to_numpy()
    )
    feas = df["feasible"].astype(bool)
    listed = df[df["gear_ratio"].isin(LISTED_GEAR_RATIOS)]
    return {
        "best_gear_ratio": n_best,
        "best_gear_efficiency": e_best,
        "efficiency_at": {
            f"{n:g}": float(e)
            for n, e in zip(listed["gear_ratio"], listed["efficiency"], strict=True)
        },
        "feasible_at": {
            f"{n:g}": bool(f) for n, f in zip(listed["gear_ratio"], listed["feasible"], strict=True)
        },
        "feasible_gear_ratios": df["gear_ratio"][feas].tolist(),
        "binding_limit": {
            f"{n:g}": str(b) for n, b in zip(df["gear_ratio"], df["binding_limit"], strict=True)
        },
        "gear_efficiency_range": (
            float(df["efficiency"][feas].max() - df["efficiency"][feas].min())
            if feas.any()
            else None
        ),
    }


def binding_lines(gear: pd.DataFrame) -> list[str]:
    """One printable line per spring case and gear ratio: efficiency, feasibility, and the limit
    with the largest ratio (binding when infeasible, the closest one otherwise)."""
    lines = []
    for _, r in gear.iterrows():
        ratios = ", ".join(f"{k} {r[f'ratio_{k}']:.2f}" for k in sm.LIMITS)
        state = "feasible, closest limit" if r["feasible"] else "infeasible, binding limit"
        lines.append(
            f"{r['spring_case']:7s} spring  N = {r['gear_ratio']:5g}: "
            f"efficiency {r['efficiency']:.3f}, "
            f"{state} {r['binding_limit']} (ratios to the limits: {ratios})"
        )
    return lines


def sensitivity_motor(
    d: dict, cfg: dict
) -> tuple[dict, pd.DataFrame, pd.DataFrame, pd.DataFrame, dict]:
    """All tables and the summary of the motor-form sensitivity (no files written).

    Returns
    -------
    (summary, gear_table, spring_table, grid_table, grid_arrays)
    """
    t0 = time.perf_counter()
    p = sm.motor_parameters(d)
    gear = gear_table(p, cfg)
    spring = spring_table(p, cfg)
    t1 = time.perf_counter()
    lim = limits(cfg, p)
    n_grid = _axis(cfg["grid"]["gear_ratio"])
    k_grid = p["K_s"] * _axis(cfg["grid"]["spring_factor"])
    drive = sm.MotorDrive.from_parameters(p)
    v = cfg["sensitivity_velocity_m_s"]
    grid = sm.at_resonance(n_grid[:, None], k_grid[None, :], v, p["r_ac"], drive, **lim)
    t_grid = time.perf_counter() - t1
    gdf = pd.DataFrame(
        {
            "gear_ratio": np.repeat(n_grid, k_grid.size),
            "spring_Nm_per_rad": np.tile(k_grid, n_grid.size),
            **_columns(grid),
        }
    )
    ij = np.unravel_index(
        np.argmax(np.where(grid["feasible"], grid["efficiency"], -np.inf)), grid["efficiency"].shape
    )
    n_opt, e_opt = sm.unconstrained_optimum(1.0, 80.0, v, p["r_ac"], p["K_s"], drive)
    spring_res = spring[spring["case"] == "adapted resonance"]
    feas_s = spring_res["feasible"].astype(bool)
    summary = {
        "load": p["group"],
        "form": d.get("form"),
        "basis": p["basis"],
        "fit": {
            "aic": d["statistics"].get("aic"),
            "bic": d["statistics"].get("bic"),
            "n_gear_ratios": d["statistics"].get("n_gear_ratios"),
            "correlation_B_load_B_m": d.get("correlation", {}).get("B_load,B_m"),
            "comparison": list(d.get("comparison") or []),
        },
        "parameters": {k: p[k] for k in ("J_load", "J_m", "B_load", "B_m", "T_c", "C_D", "w_eps")},
        "limits": {
            **{k: v_ for k, v_ in lim.items() if k != "f_band_Hz"},
            "f_band_Hz": list(lim["f_band_Hz"]),
            "supply_voltage_source": "sidecar" if p.get("V_supply") is not None else "config",
        },
        "velocity_amplitude_m_s": v,
        "cases": {c: _case_summary(gear[gear["spring_case"] == c]) for c in ("fixed", "adapted")},
        "unconstrained_optimum": {"gear_ratio": n_opt, "efficiency": e_opt},
        "spring_gear_ratio": float(spring["gear_ratio"].iloc[0]),
        "spring_efficiency_range": (
            float(spring_res["efficiency"][feas_s].max() - spring_res["efficiency"][feas_s].min())
            if feas_s.any()
            else None
        ),
        "spring_efficiency_range_fixed_frequency": float(
            spring[spring["case"] == "fixed frequency"]["efficiency"].max()
            - spring[spring["case"] == "fixed frequency"]["efficiency"].min()
        ),
        "grid_points": int(grid["efficiency"].size),
        "grid_best": {
            "gear_ratio": float(n_grid[ij[0]]),
            "spring_Nm_per_rad": float(k_grid[ij[1]]),
            "efficiency": float(grid["efficiency"][ij]),
        },
        "binding": binding_lines(gear),
        "timing_s": {"gear_and_spring": t1 - t0, "grid": t_grid},
    }
    arrays = {
        "N": n_grid,
        "K_s": k_grid,
        "efficiency": grid["efficiency"],
        "feasible": grid["feasible"],
    }
    return summary, gear, spring, gdf, arrays
