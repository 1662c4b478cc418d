"""Which flight segments calibrate the flown wing and which validate it, and the verdicts.

Every number of the flight validation is either a **calibration** (used to fit a parameter) or a
**prediction** (docs/model-forms.md section 6, "Calibration and prediction are kept apart"). The
flown wing's parameters come from, in this order:

1. its wing-bench fit ``results/params/wing/<wing>.json`` (basis ``identified``): every flight
   segment is a prediction;
2. else, when ``flight.validation.calibration.enabled``, the first ``segments`` steady cruise
   segments of the log (basis ``flight_calibrated``): the wing's torsional stiffness ``GJ_Nm2``
   is fitted to their lift (from climb and weight) and pack current; those segments are marked
   ``calibration`` and left out of the wing's validation metrics and verdicts;
3. else the config values (basis ``wing_not_identified``): every segment is a prediction of a
   model whose wing was chosen, not identified, and the file says so.

One lift and one current per segment cannot separate ``GJ_Nm2`` from ``gk_k2``: the flight
calibration fits ``GJ_Nm2`` only, ``gk_k2`` and ``EI_Nm2`` stay at config (the result says so).

The verdict of a prediction compares it with the measurement against a stated relative tolerance
per quantity (``flight.validation.tolerance``; lift, pack current and plunge amplitude 10 % by
default, config/flight.yaml).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

ROLES = ("calibration", "prediction")
BASES = ("identified", "flight_calibrated", "wing_not_identified")

#: Relative tolerances of the verdicts (``flight.validation.tolerance``).
DEFAULT_TOLERANCE: dict[str, float] = {"lift_rel": 0.10, "current_rel": 0.10,
                                       "plunge_amplitude_rel": 0.10}
#: ``flight.validation.calibration`` defaults.
DEFAULT_CALIBRATION: dict[str, Any] = {"enabled": True, "segments": 1,
                                       "GJ_bounds_Nm2": [0.01, 1.0], "xatol_rel": 2e-3,
                                       "max_evaluations": 25}
#: Measured / predicted keys of a validation row, per verdict quantity.
QUANTITIES: dict[str, tuple[str, str, str]] = {
    "lift_rel": ("lift", "lift_measured_N", "lift_predicted_N"),
    "current_rel": ("current", "current_measured_A", "current_predicted_A"),
    "plunge_amplitude_rel": ("plunge_amplitude", "plunge_amplitude_measured_rad",
                             "plunge_amplitude_simulated_rad"),
}


def wing_basis(wing_params: dict[str, float] | None, n_segments: int,
               calibration: dict[str, Any] | None = None) -> str:
    """Where the flown wing's parameters come from (see the module docstring).

    Parameters
    ----------
    wing_params : dict or None
        Identified values from the wing's bench fit, None when there is none.
    n_segments : int
        Steady segments of the log with the conditions a model run needs.
    calibration : dict, optional
        ``flight.validation.calibration`` (:data:`DEFAULT_CALIBRATION`).
    """
    cal = {**DEFAULT_CALIBRATION, **(calibration or {})}
    if wing_params:
        return "identified"
    if cal["enabled"] and n_segments >= 1 and int(cal["segments"]) >= 1:
        return "flight_calibrated"
    return "wing_not_identified"


def segment_roles(n_segments: int, basis: str,
                  calibration: dict[str, Any] | None = None) -> list[str]:
    """``calibration`` or ``prediction`` for each of ``n_segments`` usable segments, in order.

    Only a ``flight_calibrated`` wing has calibration segments: the first
    ``calibration.segments`` of the log (all of them when the log has no more).
    """
    if basis not in BASES:
        raise ValueError(f"wing basis {basis!r}: expected one of {BASES}")
    cal = {**DEFAULT_CALIBRATION, **(calibration or {})}
    k = int(cal["segments"]) if basis == "flight_calibrated" else 0
    return ["calibration" if i < k else "prediction" for i in range(n_segments)]


def calibrate_gj(lift_measured: Sequence[float], current_measured: Sequence[float | None],
                 predict: Callable[[float], list[tuple[float, float]]],
                 calibration: dict[str, Any] | None = None) -> dict[str, Any]:
    """Fit ``GJ_Nm2`` to the lift and pack current of the calibration segments.

    Minimises ``sum(((L_model - L) / L)^2 + ((I_model - I) / I)^2)`` over ``log(GJ)`` inside
    ``GJ_bounds_Nm2`` (bounded scalar minimisation; a current that was not measured is left out).

    Parameters
    ----------
    lift_measured, current_measured : sequence of float
        Per calibration segment: lift from climb and weight [N], mean pack current [A] (None:
        not measured).
    predict : callable
        ``predict(GJ_Nm2) -> [(lift_N, current_A), ...]``, the coupled model at each calibration
        segment's measured conditions.
    calibration : dict, optional
        :data:`DEFAULT_CALIBRATION` overrides.

    Returns
    -------
    dict
        ``GJ_Nm2``, ``cost`` at the optimum, ``at_bound`` (the optimum sits on a bound: the
        segments do not pin it inside them), ``evaluations``, and the model's lift and current at
        the optimum.

    Raises
    ------
    ValueError
        When no calibration segment has a measured lift.
    """
    from scipy.optimize import minimize_scalar

    cal = {**DEFAULT_CALIBRATION, **(calibration or {})}
    lift = np.asarray(lift_measured, dtype=float)
    cur = np.array([np.nan if c is None else float(c) for c in current_measured])
    if lift.size == 0 or not np.all(np.isfinite(lift)):
        raise ValueError("flight calibration: every calibration segment needs a measured lift, "
                         f"found {lift.tolist()}")
    lo, hi = (float(np.log(b)) for b in cal["GJ_bounds_Nm2"])
    seen: dict[float, tuple[float, list]] = {}

    def cost(x: float) -> float:
        pred = predict(float(np.exp(x)))
        lm = np.array([p[0] for p in pred], dtype=float)
        im = np.array([p[1] for p in pred], dtype=float)
        r = (lm - lift) / lift
        ok = np.isfinite(cur)
        c = float(np.sum(r**2) + np.sum(((im[ok] - cur[ok]) / cur[ok]) ** 2))
        c = c if np.isfinite(c) else 1e30
        seen[x] = (c, pred)
        return c

    res = minimize_scalar(cost, bounds=(lo, hi), method="bounded",
                          options={"xatol": float(cal["xatol_rel"]),
                                   "maxiter": int(cal["max_evaluations"])})
    x = float(res.x)
    if x not in seen:
        cost(x)
    c, pred = seen[x]
    span = hi - lo
    return {"GJ_Nm2": float(np.exp(x)), "cost": c, "evaluations": len(seen),
            "at_bound": bool(min(x - lo, hi - x) < 0.01 * span),
            "lift_model_N": [float(p[0]) for p in pred],
            "current_model_A": [float(p[1]) for p in pred],
            "held": {"gk_k2": "config", "EI_Nm2": "config"}}


def verdicts(row: dict[str, Any], tolerance: dict[str, float] | None = None) -> dict[str, Any]:
    """Per-quantity relative error and ``pass`` / ``fail`` of one prediction row.

    A quantity without a measurement or a prediction gets ``not_compared``; a calibration row
    gets ``calibration`` for every quantity (it was fitted, so it cannot validate).
    """
    tol = {**DEFAULT_TOLERANCE, **(tolerance or {})}
    out: dict[str, Any] = {}
    for key, (name, meas, pred) in QUANTITIES.items():
        m, p = row.get(meas), row.get(pred)
        if row.get("role") == "calibration":
            out[name] = "calibration"
        elif m is None or p is None or not np.isfinite(m) or not np.isfinite(p) or m == 0:
            out[name] = "not_compared"
        else:
            err = (float(p) - float(m)) / abs(float(m))
            row[f"{name}_error_rel"] = err
            out[name] = "pass" if abs(err) <= float(tol[key]) else "fail"
    return out


def summary(rows: list[dict[str, Any]], tolerance: dict[str, float] | None = None) -> dict:
    """Counts of pass / fail per quantity over the prediction rows, with the tolerances."""
    tol = {**DEFAULT_TOLERANCE, **(tolerance or {})}
    out: dict[str, Any] = {"tolerance": tol}
    for _key, (name, _m, _p) in QUANTITIES.items():
        v = [r.get("verdict", {}).get(name) for r in rows if r.get("role") == "prediction"]
        out[name] = {"pass": v.count("pass"), "fail": v.count("fail"),
                     "not_compared": v.count("not_compared") + v.count(None)}
    out["n_calibration"] = sum(r.get("role") == "calibration" for r in rows)
    out["n_prediction"] = sum(r.get("role") == "prediction" for r in rows)
    return out
