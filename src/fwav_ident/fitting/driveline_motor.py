"""Fit of the drive line with motor-side losses, form ``quadratic-damping-motor``.

Fitted on the same dwell points as the default form
(:func:`fwav_ident.fitting.driveline.sweep_points`,
same mask, same residual: the complex first harmonic of the stroke normalised by the measured
amplitude), so the AIC/BIC of the two forms compare like with like.

* Sweeps of one ``load.name`` at **two or more gear ratios**: ``J_load, J_m, B_load, B_m, T_c``
  and (wings) ``C_D`` are identified jointly; ``J_s`` and ``f0_Hz`` of every gear ratio are
  derived (``J_s_N13``, ``f0_Hz_N13``, ...), with ``J_s``/``f0_Hz`` at the file's reference ratio
  (the ``N`` of ``constants``, the first run's).
* **One gear ratio**: ``B_m`` and ``T_c`` are not separable from ``B_load``, nor ``J_m`` from
  ``J_load``: ``T_c = K_t*I_nl`` from the sidecar's ``drive.no_load_current_A`` (basis
  ``datasheet``; ``T_c = 0``, basis ``assumed``, without it), ``B_m = 0`` (``assumed``) and ``J_m``
  the option ``single_gear_J_m`` (``datasheet``), all fixed and flagged ``not_identified``.

``w_eps`` is fixed at 0.02 x the smallest measured stroke-speed amplitude of the dwells used
(docs/model-forms.md section 7) and stored in ``constants``. The file's top-level ``basis`` maps
each loss and inertia term to ``identified``, ``datasheet`` or ``assumed``.

References
----------
docs/model-forms.md section 7; [ISMA2018, eq. 1] and [ISMA2018, section 2.2.2] (identification by
constant-current sweeps).
"""

from __future__ import annotations

from typing import Any

import lmfit
import numpy as np

from fwav_ident.fitting.paramfile import constant_entry, from_lmfit
from fwav_ident.models import driveline_motor as dm

FORM = "quadratic-damping-motor"
UNITS = {
    "J_load": "kg m^2",
    "J_m": "kg m^2",
    "B_load": "N m s/rad",
    "B_m": "N m s/rad",
    "T_c": "N m",
    "C_D": "-",
    "J_s": "kg m^2",
    "f0_Hz": "Hz",
}
#: Rotor inertia used when the sweeps have one gear ratio: [ISMA2018, section 2.2.2] under the
#: 0.5 g mm^2 reading (config ``driveline.motor_inertia``). [kg m^2]
SINGLE_GEAR_J_M = 5.0e-10
LOSS_TERMS = ("J_load", "J_m", "B_load", "B_m", "T_c", "C_D")


def _tag(n: float) -> str:
    return f"N{n:g}".replace(".", "p")


def model_response(points, mask, p: dict[str, float], w_eps: float, *, method="harmonic-balance"):
    """Model amplitude and lag at the masked dwells for parameter values ``p``."""
    t = points.table
    omega = 2 * np.pi * t["frequency_Hz"].to_numpy()[mask]
    N = points.N[mask]
    J_s = dm.total_inertia(N, p["J_load"], p["J_m"])
    args = (
        omega,
        t["current_amplitude_A"].to_numpy()[mask],
        J_s,
        p["B_load"],
        p["B_m"],
        p["T_c"],
        w_eps,
        points.aero_per_CD[mask] * p["C_D"],
        points.K_s[mask],
        N,
        points.K_t[mask],
    )
    if method == "time-integration":
        return dm.steady_response_integrated(*args)
    if method == "multi-harmonic":
        return dm.harmonic_response_multi(*args)
    return dm.harmonic_response(*args)


def _residual(params, points, mask, w_eps, method, use_phase):
    amp, lag = model_response(points, mask, params.valuesdict(), w_eps, method=method)
    t = points.table[mask]
    a_m, lag_m = t["amplitude_rad"].to_numpy(), t["phase_lag_rad"].to_numpy()
    if not use_phase:
        return (amp - a_m) / a_m
    z = (amp * np.exp(-1j * lag) - a_m * np.exp(-1j * lag_m)) / a_m
    return np.concatenate([z.real, z.imag])


def smoothing_speed(points, mask) -> float:
    """``w_eps = 0.02 x`` the smallest measured stroke-speed amplitude of the dwells. [rad/s]"""
    t = points.table[mask]
    v = 2 * np.pi * t["frequency_Hz"].to_numpy() * t["amplitude_rad"].to_numpy()
    return float(dm.W_EPS_FRACTION * np.min(v))


def _start(points, mask, default: dict[str, float], gears: np.ndarray) -> dict[str, float]:
    """Start values: per-gear-ratio ``J_s`` of the default form's phase crossing regressed on
    ``N**2``; the default fit's ``B_l`` split half and half between load and motor at the mean
    ``N**2``, a Coulomb torque of 10 % of that damping at the mean stroke speed."""
    from fwav_ident.fitting.driveline import initial_guess

    if gears.size >= 2:
        js = np.array([initial_guess(points, mask & np.isclose(points.N, n))["J_s"] for n in gears])
        slope, icpt = np.polyfit(gears**2, js, 1)
        j_m = slope if slope > 0 else 1e-3 * float(np.mean(js)) / float(np.mean(gears**2))
        j_load = float(np.mean(js - gears**2 * j_m))
    else:
        j_m, j_load = np.nan, np.nan
    t = points.table[mask]
    v_mean = float(np.mean(2 * np.pi * t["frequency_Hz"] * t["amplitude_rad"]))
    n2 = float(np.mean(points.N[mask] ** 2))
    b = max(default["B_l"], 1e-9)
    return {
        "J_load": j_load,
        "J_m": j_m,
        "B_load": 0.5 * b,
        "B_m": 0.5 * b / n2,
        "T_c": 0.1 * b * v_mean / float(np.mean(points.N[mask])),
        "C_D": default["C_D"],
    }


def fit_motor(points, mask: np.ndarray, default: dict[str, float], options: dict[str, Any]) -> dict:
    """Fit the form on the dwell points of the default fit; returns the parameter-file dict.

    Parameters
    ----------
    points : fwav_ident.fitting.driveline.SweepPoints
        Dwell points and per-dwell constants of the group.
    mask : numpy.ndarray of bool
        Dwells used (the default fit's mask: stroke-limit dwells left out).
    default : dict
        Fitted ``J_s, B_l, C_D`` of the default form (start values).
    options : dict
        ``fit.driveline`` options (``motor_model_amplitude``, ``use_phase``, ``method``,
        ``C_D_max``, ``single_gear_J_m``).
    """
    gears = np.array(sorted({float(x) for x in np.round(points.N[mask], 9)}))
    c = points.constants
    K_s, K_t = float(c["K_s"]["value"]), float(c["K_t"]["value"])
    N_ref = float(c["N"]["value"])
    I_nl = c.get("I_nl", {}).get("value")
    w_eps = smoothing_speed(points, mask)
    wing = points.aero_per_CD[mask].max() > 0
    g = _start(points, mask, default, gears)
    basis: dict[str, str] = {k: "identified" for k in LOSS_TERMS}
    flags: list[dict] = []
    params = lmfit.Parameters()
    J_L = float(c["J_L"]["value"])
    if gears.size >= 2:
        params.add("J_load", value=max(g["J_load"], 1.01 * J_L), min=J_L, max=1e3 * J_L)
        params.add("J_m", value=max(g["J_m"], 1e-14), min=0.0, max=10.0 * J_L)
        params.add("B_load", value=g["B_load"], min=0.0, max=1.0)
        # upper bounds far above any small motor's (1e-4 N m s/rad, 0.1 N m) yet tight enough that
        # the generic at-bound test (1e-6 of the span) does not flag a value of a few 1e-9
        params.add("B_m", value=g["B_m"], min=0.0, max=1e-4)
        params.add("T_c", value=max(g["T_c"], 1e-9), min=0.0, max=0.1)
    else:
        j_m = float(options.get("single_gear_J_m", SINGLE_GEAR_J_M))
        t_c = K_t * float(I_nl) if I_nl is not None else 0.0
        params.add(
            "J_load", value=max(default["J_s"] - N_ref**2 * j_m, 1.01 * J_L), min=J_L, max=1e3 * J_L
        )
        params.add("J_m", value=j_m, vary=False)
        params.add("B_load", value=max(default["B_l"], 1e-9), min=0.0, max=1.0)
        params.add("B_m", value=0.0, vary=False)
        params.add("T_c", value=t_c, vary=False)
        basis.update(
            {
                "J_m": "datasheet",
                "B_m": "assumed",
                "T_c": "datasheet" if I_nl is not None else "assumed",
            }
        )
        one = f"one gear ratio (N = {gears[0]:g}) in the group"
        flags += [
            {
                "parameter": "T_c",
                "code": "not_identified",
                "message": (
                    f"{one}: T_c = K_t*I_nl = {t_c:.4g} N m from the datasheet no-load current "
                    f"{I_nl:g} A (fixed; it also holds the motor's viscous loss at no-load speed)"
                    if I_nl is not None
                    else f"{one} and no drive.no_load_current_A in the sidecar: "
                    "T_c = 0 assumed (fixed)"
                ),
            },
            {
                "parameter": "B_m",
                "code": "not_identified",
                "message": f"{one}: B_m = 0 assumed (fixed); the viscous loss is all in B_load",
            },
            {
                "parameter": "J_m",
                "code": "not_identified",
                "message": f"{one}: J_m = {j_m:.3g} kg m^2 from the datasheet reading (fixed)",
            },
        ]
    cd0 = default["C_D"] if wing and np.isfinite(default["C_D"]) and default["C_D"] > 0 else 1.0
    params.add(
        "C_D",
        value=min(cd0, 0.9 * options["C_D_max"]) if wing else 0.0,
        min=0.0,
        max=options["C_D_max"],
        vary=bool(wing),
    )
    if not wing:
        basis["C_D"] = "assumed"
    units = dict(UNITS)
    params.add("J_s", expr=f"J_load + {N_ref**2!r}*J_m")
    params.add("f0_Hz", expr=f"sqrt({K_s!r}/J_s)/(2*pi)")
    for n in gears:
        params.add(f"J_s_{_tag(n)}", expr=f"J_load + {float(n) ** 2!r}*J_m")
        params.add(f"f0_Hz_{_tag(n)}", expr=f"sqrt({K_s!r}/J_s_{_tag(n)})/(2*pi)")
        units[f"J_s_{_tag(n)}"], units[f"f0_Hz_{_tag(n)}"] = "kg m^2", "Hz"
    method = options.get("motor_model_amplitude", "harmonic-balance")
    result = lmfit.minimize(
        _residual,
        params,
        args=(points, mask, w_eps, method, options["use_phase"]),
        method=options["method"],
    )
    p = result.params.valuesdict()
    coulomb = float(np.max(p["T_c"] / (K_t * points.table["current_amplitude_A"].to_numpy()[mask])))
    if coulomb > dm.HB_COULOMB_VALIDITY and method == "harmonic-balance":
        method = "multi-harmonic"
        flags.append(
            {
                "parameter": "T_c",
                "code": "coulomb_dominant",
                "message": f"the Coulomb torque reaches {coulomb:.0%} of the drive torque, beyond "
                f"the {dm.HB_COULOMB_VALIDITY:.0%} up to which the first-harmonic balance is "
                "within 1 % of time integration: refitted with eight harmonics",
            }
        )
        result = lmfit.minimize(
            _residual,
            result.params,
            args=(points, mask, w_eps, method, options["use_phase"]),
            method=options["method"],
        )
        p = result.params.valuesdict()
    amp, lag = model_response(points, mask, p, w_eps, method=method)
    a_m = points.table["amplitude_rad"].to_numpy()[mask]
    res = amp - a_m
    r2 = 1.0 - float(np.sum(res**2) / np.sum((a_m - a_m.mean()) ** 2))
    lag_res = np.angle(np.exp(1j * (lag - points.table["phase_lag_rad"].to_numpy()[mask])))
    constants = dict(c)
    constants["w_eps"] = constant_entry(w_eps, "rad/s")
    constants["gear_ratios"] = constant_entry([float(n) for n in gears], "-")
    coulomb = float(np.max(p["T_c"] / (K_t * points.table["current_amplitude_A"].to_numpy()[mask])))
    if coulomb >= 0.5:
        flags.append(
            {
                "parameter": "T_c",
                "code": "coulomb_beyond_checked_range",
                "message": f"the Coulomb torque reaches {coulomb:.0%} of the drive torque: the "
                "harmonic balance is checked against time integration only below 50 %",
            }
        )
    flags += [
        f
        for f in points.flags
        if not (
            f["code"] == "constants_differ"
            and gears.size >= 2
            and "constants ['N'] differ" in f["message"]
        )
    ]
    d = from_lmfit(
        "driveline",
        FORM,
        result,
        units,
        residual=res,
        constants=constants,
        r2=r2,
        extra_flags=flags,
        extra_statistics={
            "n_dwells": int(mask.sum()),
            "rmse_phase_rad": float(np.sqrt(np.mean(lag_res**2))),
            "model_amplitude": method,
            "n_gear_ratios": int(gears.size),
            "coulomb_over_drive_max": coulomb,
        },
        extra={"basis": basis},
    )
    return d
