"""Joint fit of the servo bandwidth and current model to dynamometer logs (docs/model-forms.md section 1).

Which samples constrain what:

- the bandwidth ``a0, a1, b0, b1`` is fitted on *boundary* samples only, jointly over every
  voltage of every log: ``tau = (a0 + a1*V) * (1 - |omega|/(b0 + b1*V))``, with ``V`` the logged
  supply voltage of each sample;
- the current model ``i0, k_tau`` (and ``i0_v`` of form ``linear-bandwidth-i0v``) on every sample.

Boundary samples are those with ``saturated == 1``. When a log has no ``saturated`` column they
are **detected** per voltage cluster (samples of a log whose sorted voltages have no gap wider
than ``voltage_gap_V``): an upper envelope of speed against torque is fitted (the 95th percentile
of ``|omega|`` in 20 torque bins, a straight line through those), and a sample is on the boundary
when ``|omega| >= (1 - boundary_tolerance) * omega_line(|tau|) - 3*sigma_speed_rad_s``; select and
refit the line on the selected samples, three passes. Samples more than ``boundary_tolerance``
(5 %) plus three speed sigmas below the line (partial command) are left out; on the example logs
the detected set agrees with the logged flag on more than 97 % of the samples (tested).
``detect_boundary: always`` detects even where a ``saturated`` column exists.

Both parts are one least-squares problem (one residual vector, so one covariance, AIC and BIC):
torque residuals divided by the effective-variance noise ``sqrt(s_tau^2 + (tau_s/omega_0)^2 s_w^2)``
at each sample's voltage, current residuals by ``sqrt(s_I^2 + (s_tau/k_tau)^2)`` (both with the
initial guess). Only the ratios of the
sigmas matter for the values; the covariance is scaled by the reduced chi-square.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import lmfit
import numpy as np

from fwav_ident.exceptions import FitError
from fwav_ident.fitting import paramfile
from fwav_ident.fitting.options import check_options as _check_options
from fwav_ident.models import servo
from fwav_ident.progress import progress

DEFAULT_OPTIONS: dict[str, Any] = {
    "boundary_tolerance": 0.05,
    "voltage_gap_V": 0.3,
    "sigma_torque_Nm": 0.005,
    "sigma_speed_rad_s": 0.05,
    "sigma_current_A": 0.01,
    "v_ref_V": servo.V_REF_DEFAULT,
    "detect_boundary": "auto",
    "max_nfev": 2000,
}

BOUNDS: dict[str, tuple[float, float]] = {
    "a0": (-50.0, 50.0), "a1": (0.0, 10.0), "b0": (-500.0, 500.0), "b1": (0.0, 100.0),
    "i0": (0.0, 20.0), "i0_v": (-10.0, 10.0), "k_tau": (1e-3, 100.0),
}
REQUIRED = ("voltage_V", "current_A", "torque_Nm", "speed_rad_s")


def check_options(options: dict[str, Any] | None) -> dict[str, Any]:
    """Validate ``options`` (schema ``schemas/fit_servo.json``) over :data:`DEFAULT_OPTIONS`."""
    return _check_options("servo", options, DEFAULT_OPTIONS)


@dataclass
class ServoData:
    """Samples of all runs, concatenated; ``cluster`` indexes voltage clusters across runs."""

    voltage: np.ndarray
    current: np.ndarray
    torque: np.ndarray
    speed: np.ndarray
    boundary: np.ndarray        # bool
    cluster: np.ndarray         # int
    cluster_voltage: np.ndarray  # mean supply voltage of each cluster [V]
    detected: list[str]         # run ids whose boundary was detected


def voltage_clusters(voltage, gap):
    """Labels 0..k-1 of voltage clusters: sorted voltages split at gaps wider than ``gap``. [V]"""
    v = np.asarray(voltage, dtype=float)
    order = np.argsort(v)
    breaks = np.concatenate([[0], np.cumsum(np.diff(v[order]) > gap)])
    labels = np.empty(v.size, dtype=int)
    labels[order] = breaks
    return labels


def _envelope_line(x, y):
    """Least-squares line ``y = w0 - (w0/ts) x`` through the 95th percentile of ``y`` per bin."""
    edges = np.linspace(0.0, np.max(x), 21)
    xs, ys = [], []
    for lo, hi in zip(edges[:-1], edges[1:], strict=True):
        sel = (x >= lo) & (x <= hi)
        if np.count_nonzero(sel) >= 3:
            xs.append(np.median(x[sel]))
            ys.append(np.percentile(y[sel], 95))
    if len(xs) < 2:
        raise FitError("boundary detection: fewer than two torque bins hold data")
    slope, w0 = np.polyfit(xs, ys, 1)
    return w0, slope


def detect_boundary(torque, speed, tolerance=0.05, sigma_speed=0.05):
    """Boolean mask of samples on the bandwidth boundary of one voltage cluster.

    Parameters
    ----------
    torque, speed : array_like
        Samples of one supply voltage. [N m], [rad/s]
    tolerance : float
        Relative speed deficit still counted as on the line. [-]
    sigma_speed : float
        Speed noise; ``3*sigma_speed`` is added to the allowed deficit. [rad/s]

    Returns
    -------
    numpy.ndarray of bool
    """
    x, y = np.abs(np.asarray(torque, float)), np.abs(np.asarray(speed, float))
    w0, slope = _envelope_line(x, y)
    mask = np.ones(x.size, dtype=bool)
    for _ in range(3):
        line = np.clip(w0 + slope * x, 0.0, None)
        mask = y >= (1.0 - tolerance) * line - 3.0 * sigma_speed
        if np.count_nonzero(mask) < 3:
            break
        slope, w0 = np.polyfit(x[mask], y[mask], 1)
    return mask


def collect(runs, options) -> ServoData:
    """Concatenate the usable samples of all runs; flag or detect boundary samples."""
    parts = {k: [] for k in ("voltage", "current", "torque", "speed", "boundary", "cluster")}
    cluster_v, detected, offset = [], [], 0
    for run in runs:
        missing = [c for c in REQUIRED if c not in run.table.columns]
        if missing:
            raise FitError(f"{run.path or run.run_id}: dynamometer table lacks {missing}; "
                           f"expected columns {list(REQUIRED)}")
        cols = {c: run.table[c].to_numpy(dtype=float) for c in REQUIRED}
        has_sat = ("saturated" in run.table.columns and run.table["saturated"].notna().any()
                   and options["detect_boundary"] != "always")
        sat = run.table["saturated"].to_numpy(dtype=float) if has_sat else np.zeros(len(run.table))
        ok = np.all([np.isfinite(v) for v in cols.values()], axis=0)  # NaN saturated: not boundary
        if np.count_nonzero(ok) < 10:
            raise FitError(f"{run.path or run.run_id}: only {np.count_nonzero(ok)} finite samples; "
                           "expected at least 10")
        cols = {k: v[ok] for k, v in cols.items()}
        labels = voltage_clusters(cols["voltage_V"], options["voltage_gap_V"])
        boundary = sat[ok] > 0.5
        if not has_sat:
            detected.append(run.run_id)
            for k in np.unique(labels):
                sel = labels == k
                boundary[sel] = detect_boundary(cols["torque_Nm"][sel], cols["speed_rad_s"][sel],
                                                options["boundary_tolerance"],
                                                options["sigma_speed_rad_s"])
        for k in np.unique(labels):
            cluster_v.append(float(np.mean(cols["voltage_V"][labels == k])))
        parts["voltage"].append(cols["voltage_V"])
        parts["current"].append(cols["current_A"])
        parts["torque"].append(cols["torque_Nm"])
        parts["speed"].append(cols["speed_rad_s"])
        parts["boundary"].append(boundary)
        parts["cluster"].append(labels + offset)
        offset += int(labels.max()) + 1
    cat = {k: np.concatenate(v) for k, v in parts.items()}
    return ServoData(cat["voltage"], cat["current"], cat["torque"], cat["speed"], cat["boundary"],
                     cat["cluster"], np.asarray(cluster_v), detected)


def _cluster_lines(data: ServoData):
    """Per-cluster (V, tau_s, omega_0, n) from a straight line through its boundary samples."""
    out = []
    for k in range(data.cluster_voltage.size):
        sel = data.boundary & (data.cluster == k)
        if np.count_nonzero(sel) < 3:
            continue
        slope, w0 = np.polyfit(np.abs(data.torque[sel]), np.abs(data.speed[sel]), 1)
        if w0 > 0 and slope < 0:
            out.append((float(np.mean(data.voltage[sel])), -w0 / slope, w0, int(np.count_nonzero(sel))))
    return out


def make_params(data: ServoData, form: str, options) -> lmfit.Parameters:
    """Initial guess from the data: per-cluster lines, then lines in V; current by least squares."""
    lines = _cluster_lines(data)
    if not lines:
        raise FitError("no voltage cluster holds three or more boundary samples with a falling "
                       "torque-speed line; expected saturated samples from free run to stall")
    v, ts, w0, _ = (np.array(c) for c in zip(*lines, strict=True))
    single = np.ptp(v) < options["voltage_gap_V"]
    if single:
        a1 = b1 = 0.0
        a0, b0 = float(np.mean(ts)), float(np.mean(w0))
    else:
        a1, a0 = np.polyfit(v, ts, 1)
        b1, b0 = np.polyfit(v, w0, 1)
    cols = [np.ones_like(data.torque), np.abs(data.torque)]
    if form == "linear-bandwidth-i0v":
        cols.insert(1, data.voltage - options["v_ref_V"])
    coef = np.linalg.lstsq(np.column_stack(cols), data.current, rcond=None)[0]
    guess = {"a0": a0, "a1": a1, "b0": b0, "b1": b1, "i0": coef[0], "k_tau": 1.0 / coef[-1]}
    if form == "linear-bandwidth-i0v":
        guess["i0_v"] = coef[1]
    params = lmfit.Parameters()
    for name in servo.PARAMETER_UNITS[form]:
        lo, hi = BOUNDS[name]
        vary = not (single and name in ("a1", "b1"))
        value = float(np.clip(guess[name], lo + 1e-9 * (hi - lo), hi - 1e-9 * (hi - lo))) \
            if vary else float(guess[name])
        params.add(name, value=value, min=lo, max=hi, vary=vary)
    return params


def _weights(data: ServoData, params, options):
    """Effective-variance sigmas, fixed at the initial guess.

    Torque residual of each sample ``sqrt(s_tau^2 + (tau_s/omega_0)^2 s_w^2)`` [N m] and current
    residual ``sqrt(s_I^2 + (s_tau/k_tau)^2)`` [A] (the torque noise enters the current model).
    """
    p = params.valuesdict()
    ts = servo.stall_torque(data.voltage, p["a0"], p["a1"])
    w0 = np.maximum(servo.free_speed(data.voltage, p["b0"], p["b1"]), 1e-6)
    s_tau = np.sqrt(options["sigma_torque_Nm"] ** 2 + (ts / w0 * options["sigma_speed_rad_s"]) ** 2)
    s_i = float(np.hypot(options["sigma_current_A"], options["sigma_torque_Nm"] / p["k_tau"]))
    return s_tau, s_i


def model_torque(p, voltage, speed):
    """Unclipped bandwidth line (smooth for the optimiser). [N m]"""
    ts = servo.stall_torque(voltage, p["a0"], p["a1"])
    w0 = servo.free_speed(voltage, p["b0"], p["b1"])
    return ts * (1.0 - np.abs(speed) / w0)


def model_current(p, torque, voltage, v_ref):
    """Supply current of either form. [A]"""
    i0 = p["i0"] if "i0_v" not in p else servo.no_load_current(voltage, p["i0"], p["i0_v"], v_ref)
    return servo.supply_current(torque, i0, p["k_tau"])


def residual_parts(params, data: ServoData, sigmas, options):
    """Physical residuals (torque on the boundary [N m], current on every sample [A]) and sigmas."""
    p = params.valuesdict()
    b = data.boundary
    r_tau = np.abs(data.torque[b]) - model_torque(p, data.voltage[b], data.speed[b])
    r_i = data.current - model_current(p, data.torque, data.voltage, options["v_ref_V"])
    return r_tau, r_i, sigmas[0][b], sigmas[1]


def fit_form(data: ServoData, form: str, options, sigmas=None) -> tuple[Any, dict[str, Any]]:
    """Fit one form; returns the lmfit result and facts for the parameter file.

    ``sigmas`` (from :func:`_weights`) should be shared by the forms compared, so that their
    AIC/BIC are computed on the same weighted residual; by default they come from this form's guess.
    """
    params = make_params(data, form, options)
    if sigmas is None:
        sigmas = _weights(data, params, options)

    def residual(pars):
        r_tau, r_i, s_tau, s_i = residual_parts(pars, data, sigmas, options)
        return np.concatenate([r_tau / s_tau, r_i / s_i])

    cost0 = float(np.sum(residual(params) ** 2))
    result = lmfit.minimize(residual, params, method="least_squares", max_nfev=options["max_nfev"])
    r_tau, r_i, _, _ = residual_parts(result.params, data, sigmas, options)
    facts = {"cost_initial": cost0, "cost_final": float(np.sum(result.residual**2)),
             "rmse_torque_Nm": float(np.sqrt(np.mean(r_tau**2))),
             "rmse_current_A": float(np.sqrt(np.mean(r_i**2))),
             "r2_current": float(1 - np.sum(r_i**2) / np.sum((data.current - data.current.mean())**2)),
             "n_boundary": int(np.count_nonzero(data.boundary)), "n_current": int(data.current.size)}
    return result, facts


def per_voltage(data: ServoData, values: dict[str, float], options) -> list[dict[str, Any]]:
    """Stall torque, free speed and optimum speeds at each tested voltage (cluster mean)."""
    rows = []
    bw = {k: values[k] for k in ("a0", "a1", "b0", "b1")}
    for k, v in enumerate(data.cluster_voltage):
        i0 = values["i0"] if "i0_v" not in values else float(
            servo.no_load_current(v, values["i0"], values["i0_v"], options["v_ref_V"]))
        w_p, w_e = servo.optimum_speeds(v, **bw, i0=i0, k_tau=values["k_tau"])
        rows.append({"voltage_V": float(v), "tau_s_Nm": float(servo.stall_torque(v, bw["a0"], bw["a1"])),
                     "omega_0_rad_s": float(servo.free_speed(v, bw["b0"], bw["b1"])),
                     "omega_power_rad_s": float(w_p), "omega_efficiency_rad_s": float(w_e),
                     "n_boundary": int(np.count_nonzero(data.boundary & (data.cluster == k)))})
    return sorted(rows, key=lambda r: r["voltage_V"])


def _flags(data: ServoData, params) -> list[dict[str, Any]]:
    flags = []
    if not params["a1"].vary:
        flags.append({"parameter": "a1,b1", "code": "single_voltage",
                      "message": "all boundary samples lie at one supply voltage "
                                 f"({data.cluster_voltage.mean():.2f} V): a1 and b1 fixed at 0, "
                                 "a0 and b0 are the stall torque and free speed at that voltage"})
    if data.detected:
        flags.append({"parameter": None, "code": "boundary_detected",
                      "message": "no saturated column in " + ", ".join(data.detected)
                                 + ": boundary samples detected from the upper torque-speed envelope"})
    return flags


def fit_servo(runs: list[paramfile.RunData], options: dict[str, Any] | None = None,
              ) -> dict[str, dict[str, Any]]:
    """Fit both servo forms jointly to all dynamometer runs of one group.

    Parameters
    ----------
    runs : list of RunData
        Accepted dynamometer logs (canonical tables with ``voltage_V, current_A, torque_Nm,
        speed_rad_s`` and optionally ``saturated``).
    options : dict, optional
        Config ``fit.servo`` (schema ``schemas/fit_servo.json``; defaults :data:`DEFAULT_OPTIONS`).

    Returns
    -------
    dict
        ``{"linear-bandwidth": paramfile dict, "linear-bandwidth-i0v": paramfile dict}``; each has
        ``at_voltages`` (tau_s, omega_0 and optimum speeds at every tested voltage) and
        ``statistics.cost_initial/cost_final`` besides the contract's keys.

    Raises
    ------
    FitError
        When no run has usable samples or no voltage has a boundary line.
    """
    opts = check_options(options)
    if not runs:
        raise FitError("fit_servo: no runs given")
    data = collect(runs, opts)
    sigmas = _weights(data, make_params(data, servo.FORMS[0], opts), opts)
    out = {}
    label = f"fit servo ({len(runs)} log{'s' if len(runs) != 1 else ''})"
    for form in progress(servo.FORMS, label, unit="forms"):
        result, facts = fit_form(data, form, opts, sigmas)
        values = result.params.valuesdict()
        constants = {"v_ref": paramfile.constant_entry(opts["v_ref_V"], "V")} \
            if form == "linear-bandwidth-i0v" else {}
        constants["voltages_tested"] = paramfile.constant_entry(
            [round(float(v), 4) for v in sorted(data.cluster_voltage)], "V")
        out[form] = paramfile.from_lmfit(
            "servo", form, result, servo.PARAMETER_UNITS[form], constants=constants,
            extra_statistics=facts, extra_flags=_flags(data, result.params),
            r2=facts["r2_current"], extra={"at_voltages": per_voltage(data, values, opts)})
    return out
