"""Fit of the drive line, form ``quadratic-damping``, to constant-current sweeps (docs/model-forms.md section 4).

Each sweep is reduced to one point per dwell (steady stroke amplitude and phase lag, current
amplitude; :func:`fwav_ident.signal.sinefit.dwell_sine_fits`). The model is driven with each
dwell's *measured* current amplitude, and ``J_s, B_l, C_D`` are fitted jointly over all sweeps of
one ``load.name`` by least squares on the complex first harmonic of the stroke, normalised by the
measured amplitude (relative amplitude error and phase error in radians, with equal weight).
``C_D`` is fixed at 0 for inertia beams; ``f0_Hz = sqrt(K_s/J_s)/(2 pi)`` is derived.

The model amplitude comes from harmonic balance (default, closed loop of a few hundred
microseconds) or, with ``options["model_amplitude"] = "time-integration"``, from a vectorised
time integration of one steady cycle per dwell (:func:`steady_response_integrated`), kept for
comparison (benchmarks/bench_driveline.py).

References
----------
[ISMA2018, sec. 2.2.2] (identification procedure); docs/equations.md section 4.4; docs/model-forms.md section 4.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import lmfit
import numpy as np
import pandas as pd

from fwav_ident.exceptions import FitError
from fwav_ident.fitting.paramfile import RunData, constant_entry, from_lmfit
from fwav_ident.models.driveline import (
    aero_damping,
    harmonic_response,
    natural_frequency,
    steady_response_integrated,
)
from fwav_ident.progress import Progress
from fwav_ident.signal.sinefit import dwell_sine_fits

FORM = "quadratic-damping"
UNITS = {"J_s": "kg m^2", "B_l": "N m s/rad", "C_D": "-", "f0_Hz": "Hz"}
WING_TYPES = ("wing_1dof", "wing_2dof")
DEFAULT_AIR_DENSITY = 1.225

#: Options of ``fit.driveline`` (schemas/fit_driveline.json) and their defaults.
DEFAULT_OPTIONS: dict[str, Any] = {
    "model_amplitude": "harmonic-balance",   # or "time-integration"
    "use_phase": True,                       # fit amplitude and phase (False: amplitude only)
    "settle_fraction": 0.5,                  # part of each dwell discarded as transient
    "exclude_near_limit": True,              # drop dwells flagged near the 90 deg stroke limit
    "limit_fraction": 0.9,                   # near-limit threshold as a fraction of 90 deg
    "C_D_initial": 2.0,
    "C_D_max": 10.0,
    "method": "leastsq",
    "single_gear_J_m": 5.0e-10,              # rotor inertia of the motor form with one gear ratio
    "motor_model_amplitude": "harmonic-balance",  # model amplitude of the motor form
}


@dataclass
class SweepPoints:
    """Dwell points of all sweeps of one group, with the per-dwell constants (arrays)."""

    table: pd.DataFrame          # run_id, frequency_Hz, current_amplitude_A, amplitude_rad, ...
    K_s: np.ndarray
    N: np.ndarray
    K_t: np.ndarray
    aero_per_CD: np.ndarray      # B_aero per unit C_D [kg m^2]
    constants: dict[str, dict]
    load_type: str
    flags: list[dict]


def run_constants(meta: dict[str, Any]) -> dict[str, Any]:
    """The drive-line constants of one sidecar, by docs/model-forms.md names (SI)."""
    load, drive = meta.get("load") or {}, meta.get("drive") or {}
    c = {"K_s": drive.get("spring_Nm_per_rad"), "N": drive.get("gear_ratio"),
         "K_t": drive.get("torque_constant_Nm_per_A"), "R": drive.get("motor_resistance_ohm"),
         "J_L": load.get("inertia_kg_m2"),
         "rho": (meta.get("air") or {}).get("density_kg_m3", DEFAULT_AIR_DENSITY),
         "R_w": load.get("length_m"), "c_mean": load.get("mean_chord_m"),
         "r3_hat": load.get("r3_hat"), "n_wings": load.get("n_wings"),
         "load_type": load.get("type"), "load_name": load.get("name"),
         "I_nl": drive.get("no_load_current_A"), "V_supply": drive.get("supply_voltage_V")}
    return c


CONSTANT_UNITS = {"K_s": "N m/rad", "N": "-", "K_t": "N m/A", "R": "ohm", "J_L": "kg m^2",
                  "rho": "kg/m^3", "R_w": "m", "c_mean": "m", "r3_hat": "-", "n_wings": "-",
                  "load_type": "-", "load_name": "-", "I_nl": "A", "V_supply": "V"}


def sweep_points(runs: list[RunData], options: dict[str, Any], *,
                 bar: Progress | None = None) -> SweepPoints:
    """Per-dwell sine fits of every run, with per-dwell constants (``bar`` counts each run).

    Raises
    ------
    FitError
        If a required sidecar constant is missing, the runs mix load types, or no dwell is usable.
    """
    frames, Ks, Ns, Kts, aero, flags, hows = [], [], [], [], [], [], []
    first = None
    for run in runs:
        c = run_constants(run.metadata)
        missing = [k for k in ("K_s", "N", "K_t", "R", "J_L", "load_type") if c[k] is None]
        if c["load_type"] in WING_TYPES:
            missing += [k for k in ("R_w", "c_mean", "r3_hat", "n_wings") if c[k] is None]
        if missing:
            raise FitError(f"{run.path or run.run_id}: sidecar lacks {missing} (load/drive keys of "
                           "docs/data-contract.md section 3)")
        if first is None:
            first = c
        elif c["load_type"] != first["load_type"]:
            raise FitError(f"{run.run_id}: load type {c['load_type']!r} differs from "
                           f"{first['load_type']!r} of {runs[0].run_id} in the same group")
        else:
            diff = [k for k in ("K_s", "N", "K_t", "R", "J_L", "R_w", "c_mean", "r3_hat", "n_wings",
                                "I_nl", "V_supply")
                    if c[k] is not None and first[k] is not None and not np.isclose(c[k], first[k])]
            if diff:
                flags.append({"parameter": None, "code": "constants_differ",
                              "message": f"{run.run_id}: sidecar constants {diff} differ from "
                                         f"{runs[0].run_id}; each run is modelled with its own, "
                                         "the file lists the first run's"})
        dwell_s = (run.metadata.get("excitation") or {}).get("dwell_s")
        d = dwell_sine_fits(run.table, dwell_s=dwell_s, settle_fraction=options["settle_fraction"],
                            limit_fraction=options["limit_fraction"])
        hows.append(d.attrs.get("segmentation", ""))
        if bar is not None:
            bar.update(note=f"dwell fits of {run.run_id}")
        if d.empty:
            continue
        d.insert(0, "run_id", run.run_id)
        frames.append(d)
        n = len(d)
        Ks.append(np.full(n, c["K_s"]))
        Ns.append(np.full(n, c["N"]))
        Kts.append(np.full(n, c["K_t"]))
        per_cd = (float(aero_damping(c["rho"], c["R_w"], c["c_mean"], c["r3_hat"], 1.0, c["n_wings"]))
                  if c["load_type"] in WING_TYPES else 0.0)
        aero.append(np.full(n, per_cd))
    if not frames:
        raise FitError(f"no usable dwells in runs {[r.run_id for r in runs]} (each dwell needs "
                       "at least 5 steady drive periods)")
    table = pd.concat(frames, ignore_index=True)
    table.attrs["segmentation"] = ",".join(sorted(set(hows)))
    constants = {k: constant_entry(first[k], CONSTANT_UNITS[k]) for k in CONSTANT_UNITS
                 if first[k] is not None}
    return SweepPoints(table, np.concatenate(Ks), np.concatenate(Ns), np.concatenate(Kts),
                       np.concatenate(aero), constants, first["load_type"], flags)


def model_response(points: SweepPoints, J_s, B_l, C_D, *, method="harmonic-balance", mask=None):
    """Model amplitude and phase lag at the dwells of ``points`` (measured current amplitudes)."""
    sel = slice(None) if mask is None else mask
    t = points.table
    omega = 2 * np.pi * t["frequency_Hz"].to_numpy()[sel]
    args = (omega, t["current_amplitude_A"].to_numpy()[sel], J_s, B_l, points.aero_per_CD[sel] * C_D,
            points.K_s[sel], points.N[sel], points.K_t[sel])
    if method == "time-integration":
        return steady_response_integrated(*args)
    if method != "harmonic-balance":
        raise ValueError(f"fit.driveline.model_amplitude {method!r}: expected 'harmonic-balance' "
                         "or 'time-integration'")
    return harmonic_response(*args)


def initial_guess(points: SweepPoints, mask: np.ndarray) -> dict[str, float]:
    """Data-driven start: f0 from the 90 deg phase crossing (else the amplitude peak), damping
    from the amplitude at the dwell nearest f0 (split 30/70 between friction and drag for wings)."""
    t = points.table[mask].sort_values("frequency_Hz")
    f, lag, amp = (t[c].to_numpy() for c in ("frequency_Hz", "phase_lag_rad", "amplitude_rad"))
    cross = np.flatnonzero((lag[:-1] < np.pi / 2) & (lag[1:] >= np.pi / 2))
    if cross.size:
        k = cross[0]
        f0 = f[k] + (np.pi / 2 - lag[k]) * (f[k + 1] - f[k]) / (lag[k + 1] - lag[k])
    else:
        f0 = f[np.argmax(amp)]
    K_s = float(np.median(points.K_s))
    J_s = K_s / (2 * np.pi * f0) ** 2
    k = int(np.argmin(np.abs(f - f0)))
    idx = t.index[k]
    w = 2 * np.pi * f[k]
    b_eq = points.N[idx] * points.K_t[idx] * t["current_amplitude_A"].iloc[k] * np.sin(
        np.clip(lag[k], 0.05, np.pi - 0.05)) / (w * amp[k])
    if points.load_type in WING_TYPES and points.aero_per_CD[idx] > 0:
        return {"J_s": J_s, "B_l": 0.3 * b_eq,
                "C_D": 0.7 * b_eq / (8 / (3 * np.pi) * points.aero_per_CD[idx] * w * amp[k])}
    return {"J_s": J_s, "B_l": b_eq, "C_D": 0.0}


def _residual(params, points, mask, method, use_phase):
    p = params.valuesdict()
    amp, lag = model_response(points, p["J_s"], p["B_l"], p["C_D"], method=method, mask=mask)
    t = points.table[mask]
    a_m, lag_m = t["amplitude_rad"].to_numpy(), t["phase_lag_rad"].to_numpy()
    if not use_phase:
        return (amp - a_m) / a_m
    z = amp * np.exp(-1j * lag) - a_m * np.exp(-1j * lag_m)
    z = z / a_m
    return np.concatenate([z.real, z.imag])


def fit_points(points: SweepPoints, options: dict[str, Any]) -> tuple[lmfit.minimizer.MinimizerResult, np.ndarray]:
    """Least-squares fit of ``J_s, B_l, C_D`` to the dwell points; returns (result, dwell mask)."""
    mask = np.ones(len(points.table), dtype=bool)
    if options["exclude_near_limit"]:
        mask &= ~points.table["near_limit"].to_numpy(dtype=bool)
    if mask.sum() < 4:
        raise FitError(f"only {int(mask.sum())} dwells below the stroke limit; at least 4 are needed")
    g = initial_guess(points, mask)
    K_s = float(points.constants["K_s"]["value"])
    J_L = float(points.constants["J_L"]["value"])
    params = lmfit.Parameters()
    params.add("J_s", value=max(g["J_s"], 1.01 * J_L), min=J_L, max=100 * g["J_s"])
    params.add("B_l", value=max(g["B_l"], 1e-9), min=0.0, max=1.0)
    wing = points.load_type in WING_TYPES
    params.add("C_D", value=(g["C_D"] if np.isfinite(g["C_D"]) and g["C_D"] > 0 else
                             options["C_D_initial"]) if wing else 0.0,
               min=0.0, max=options["C_D_max"], vary=wing)
    params["C_D"].value = min(params["C_D"].value, 0.9 * options["C_D_max"]) if wing else 0.0
    params.add("f0_Hz", expr=f"sqrt({K_s!r}/J_s)/(2*pi)")
    result = lmfit.minimize(_residual, params, args=(points, mask, options["model_amplitude"],
                                                     options["use_phase"]),
                            method=options["method"])
    return result, mask


def fit_driveline(runs: list[RunData], options: dict[str, Any] | None = None) -> dict[str, dict]:
    """Joint fit of the drive line over the sweeps of one ``load.name``.

    Parameters
    ----------
    runs : list of RunData
        Accepted ``driveline_sweep`` logs of one group (canonical tables, sidecars as used).
    options : dict, optional
        ``fit.driveline`` of the config (schemas/fit_driveline.json); missing keys take
        :data:`DEFAULT_OPTIONS`.

    Returns
    -------
    dict
        ``{"quadratic-damping": parameter-file dict, "quadratic-damping-motor": ...}``
        (docs/data-contract.md section 5): ``J_s, B_l, C_D`` with stderr and bounds, ``f0_Hz``
        derived, the sidecar constants, statistics on the stroke amplitude [rad], flags
        (stroke-limit dwells, generic identifiability flags); the motor-loss form of
        :func:`fwav_ident.fitting.driveline_motor.fit_motor` on the same dwells.

    Raises
    ------
    FitError
        If no usable dwells exist or the sidecars lack a drive-line constant.
    """
    opts = {**DEFAULT_OPTIONS, **(options or {})}
    plural = "s" if len(runs) != 1 else ""
    bar = Progress(len(runs) + 2, f"fit driveline ({len(runs)} sweep{plural}: dwell fits, 2 forms)",
                   unit="steps")
    points = sweep_points(runs, opts, bar=bar)
    result, mask = fit_points(points, opts)
    bar.update(note="quadratic-damping")
    p = result.params.valuesdict()
    amp, lag = model_response(points, p["J_s"], p["B_l"], p["C_D"], method=opts["model_amplitude"],
                              mask=mask)
    a_m = points.table["amplitude_rad"].to_numpy()[mask]
    res = amp - a_m
    r2 = 1.0 - float(np.sum(res**2) / np.sum((a_m - a_m.mean()) ** 2))
    flags = list(points.flags)
    n_lim = int(points.table["near_limit"].sum())
    if n_lim:
        flags.append({"parameter": None, "code": "near_stroke_limit",
                      "message": f"{n_lim} dwell(s) reach {opts['limit_fraction']:.0%} of the 90 deg "
                                 "stroke limit" + (" and were left out" if opts["exclude_near_limit"]
                                                   else "")})
    lag_res = np.angle(np.exp(1j * (lag - points.table["phase_lag_rad"].to_numpy()[mask])))
    d = from_lmfit("driveline", FORM, result, UNITS, residual=res, constants=points.constants,
                   r2=r2, extra_flags=flags,
                   extra_statistics={"n_dwells": int(mask.sum()),
                                     "rmse_phase_rad": float(np.sqrt(np.mean(lag_res**2))),
                                     "model_amplitude": opts["model_amplitude"],
                                     "segmentation": points.table.attrs.get("segmentation", "")})
    from fwav_ident.fitting.driveline_motor import FORM as MOTOR_FORM
    from fwav_ident.fitting.driveline_motor import fit_motor

    motor = fit_motor(points, mask, p, opts)
    bar.update(note="quadratic-damping-motor")
    return {FORM: d, MOTOR_FORM: motor}


def natural_frequency_Hz(d: dict) -> float:
    """``f0`` of a parameter-file dict (recomputed from ``J_s`` and the constant ``K_s``). [Hz]"""
    return float(natural_frequency(d["constants"]["K_s"]["value"], d["parameters"]["J_s"]["value"]))
