"""Fit of the geartrain acceleration losses to unloaded 1–4 Hz sweeps (docs/model-forms.md section 2).

Per run:

1. the angle (``angle_rad``, else ``encoder_count`` unwrapped with ``encoder.counts_per_rev``) is
   put on a uniform time grid (linear interpolation, only when the steps vary by more than 1 %);
2. ``phi_ddot`` is its Savitzky–Golay second derivative (``polyorder`` 4, ``mode`` interp; the
   window is ``window`` samples or ``window_s`` seconds, by default a third of the shortest period,
   from the highest ``drive_frequency_Hz`` or, without that column, from the shortest running
   median of three half-periods between the angle's zero crossings, with hysteresis of 10 % of
   the stroke amplitude);
3. ``P_el = voltage_V * current_A``; ``p_idle`` is the sidecar's ``idle_power_W``, else the mean of
   ``P_el`` over the first ``idle_window_s`` (1 s), which must be stationary;
4. the moving part is where ``drive_frequency_Hz > 0`` or, without that column, from the first to
   the last sample whose angle leaves the resting angle by more than ``motion_threshold_rad``;
   half a filter window (plus ``trim_s``) is trimmed at both ends of it and of the log.

All runs' samples are then fitted jointly: ``P_el - p_idle(run) = p0 + p1*|phi_ddot| + p2*phi_ddot**2``
on instantaneous samples (not the envelope). ``p_idle`` is reported with ``vary: false`` (the mean
over runs when several).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import lmfit
import numpy as np

from fwav_ident.exceptions import FitError
from fwav_ident.fitting import paramfile
from fwav_ident.fitting.options import check_options as _check_options
from fwav_ident.models import geartrain
from fwav_ident.progress import Progress
from fwav_ident.signal.savgol import default_window, savgol_derivative

FORM = "quadratic-acceleration"
DEFAULT_OPTIONS: dict[str, Any] = {
    "window": None,
    "window_s": None,
    "window_fraction": 1.0 / 3.0,
    "polyorder": 4,
    "mode": "interp",
    "idle_window_s": 1.0,
    "trim_s": 0.0,
    "motion_threshold_rad": 0.01,
    "max_nfev": 2000,
}
BOUNDS = {"p0": (-100.0, 100.0), "p1": (0.0, 10.0), "p2": (0.0, 1.0)}


def check_options(options: dict[str, Any] | None) -> dict[str, Any]:
    """Validate ``options`` (schema ``schemas/fit_geartrain.json``) over :data:`DEFAULT_OPTIONS`."""
    return _check_options("geartrain", options, DEFAULT_OPTIONS)


@dataclass
class SweepRun:
    """One run on a uniform grid, with its derivatives, power and the fit mask."""

    run_id: str
    time: np.ndarray
    angle: np.ndarray
    acceleration: np.ndarray
    power: np.ndarray
    p_idle: float
    p_idle_source: str
    fit_mask: np.ndarray
    window: int
    f_max_Hz: float


def angle_of(run) -> np.ndarray:
    """Output-shaft angle of a run: ``angle_rad``, else unwrapped ``encoder_count``. [rad]"""
    tab = run.table
    if "angle_rad" in tab.columns and tab["angle_rad"].notna().any():
        return tab["angle_rad"].to_numpy(dtype=float)
    if "encoder_count" not in tab.columns:
        raise FitError(f"{run.path or run.run_id}: geartrain table has neither angle_rad nor "
                       "encoder_count; expected one of them")
    cpr = ((run.metadata or {}).get("encoder") or {}).get("counts_per_rev")
    if not cpr:
        raise FitError(f"{run.path or run.run_id}: encoder_count given but the sidecar lacks "
                       "encoder.counts_per_rev; expected e.g. 4096")
    counts = np.unwrap(tab["encoder_count"].to_numpy(dtype=float), period=float(cpr))
    return counts * (2.0 * np.pi / float(cpr))


def uniform(time, *signals):
    """Put signals on a uniform grid when the sample steps vary by more than 1 %."""
    dt = np.diff(time)
    step = float(np.median(dt))
    if step <= 0:
        raise FitError(f"time does not increase (median step {step} s)")
    if np.max(np.abs(dt - step)) <= 0.01 * step:
        return time, signals, step
    grid = time[0] + step * np.arange(int(np.floor((time[-1] - time[0]) / step)) + 1)
    return grid, tuple(np.interp(grid, time, s) for s in signals), step


def estimate_max_frequency(time, angle, moving):
    """Highest drive frequency from half-periods between hysteresis zero crossings. [Hz]"""
    a = angle[moving] - np.median(angle[moving])
    t = time[moving]
    h = 0.1 * 0.5 * (np.percentile(a, 99) - np.percentile(a, 1))
    state, crossings = 0, []
    for ti, ai in zip(t, a, strict=True):
        new = 1 if ai > h else (-1 if ai < -h else state)
        if state != 0 and new != state:
            crossings.append(ti)
        state = new
    if len(crossings) < 3:
        raise FitError("cannot estimate the drive frequency: fewer than 3 zero crossings of the "
                       "angle; give fit.geartrain.window or a drive_frequency column")
    half = np.diff(crossings)
    # shortest running median of three half-periods: robust to a single spurious crossing
    med3 = np.median(np.lib.stride_tricks.sliding_window_view(half, 3), axis=1)
    return float(0.5 / np.min(med3))


def motion_mask(run, time, angle, options):
    """Samples while the servo is driven (see the module docstring)."""
    tab = run.table
    if "drive_frequency_Hz" in tab.columns and tab["drive_frequency_Hz"].notna().any():
        f = np.interp(time, tab["time_s"].to_numpy(float), tab["drive_frequency_Hz"].to_numpy(float))
        return f > 0, float(np.nanmax(f))
    rest = np.median(angle[time < time[0] + options["idle_window_s"]])
    away = np.flatnonzero(np.abs(angle - rest) > options["motion_threshold_rad"])
    if away.size < 10:
        raise FitError(f"{run.path or run.run_id}: the angle never leaves its resting value by "
                       f"more than {options['motion_threshold_rad']} rad; expected a sweep")
    moving = np.zeros(time.size, dtype=bool)
    moving[away[0]:away[-1] + 1] = True
    return moving, estimate_max_frequency(time, angle, moving)


def _window(fs, f_max, options):
    if options.get("window") is not None:
        return int(options["window"])
    if options.get("window_s") is not None:
        w = int(round(options["window_s"] * fs))
        return w if w % 2 else w + 1
    return default_window(fs, f_max, options["window_fraction"])


def idle_power(run, time, power, moving, options):
    """``(p_idle, source)``: the sidecar's ``idle_power_W`` or the first stationary second."""
    meta = run.metadata or {}
    if meta.get("idle_power_W") is not None:
        return float(meta["idle_power_W"]), "sidecar idle_power_W"
    first = time < time[0] + options["idle_window_s"]
    if np.any(moving & first):
        t_move = float(time[np.flatnonzero(moving)[0]] - time[0])
        raise FitError(f"{run.path or run.run_id}: the servo moves {t_move:.3f} s after the start, "
                       f"expected {options['idle_window_s']} s at rest (or idle_power_W in the sidecar)")
    return float(np.mean(power[first])), f"mean over the first {options['idle_window_s']:g} s"


def prepare(run, options) -> SweepRun:
    """Uniform grid, acceleration, electrical power, idle power and the trimmed fit mask."""
    tab = run.table
    for c in ("time_s", "voltage_V", "current_A"):
        if c not in tab.columns:
            raise FitError(f"{run.path or run.run_id}: geartrain table lacks {c}")
    t_raw = tab["time_s"].to_numpy(float)
    raw = (angle_of(run), tab["voltage_V"].to_numpy(float), tab["current_A"].to_numpy(float))
    ok = np.isfinite(t_raw) & np.all([np.isfinite(s) for s in raw], axis=0)
    time, (angle, volt, curr), step = uniform(t_raw[ok], *(s[ok] for s in raw))
    fs = 1.0 / step
    moving, f_max = motion_mask(run, time, angle, options)
    win = _window(fs, f_max, options)
    acc = savgol_derivative(angle, fs, 2, window=win, polyorder=options["polyorder"],
                            mode=options["mode"])
    power = volt * curr
    p_idle, source = idle_power(run, time, power, moving, options)
    trim = win // 2 + int(round(options["trim_s"] * fs))
    idx = np.flatnonzero(moving)
    mask = np.zeros(time.size, dtype=bool)
    lo, hi = max(idx[0] + trim, trim), min(idx[-1] - trim, time.size - 1 - trim)
    if hi - lo < 10:
        raise FitError(f"{run.path or run.run_id}: fewer than 10 moving samples remain after "
                       f"trimming {trim} samples at each end")
    mask[lo:hi + 1] = moving[lo:hi + 1]
    return SweepRun(run.run_id, time, angle, acc, power, p_idle, source, mask, win, f_max)


def guess(a, y) -> dict[str, float]:
    """Starting values from the data: ``p0`` from the slowest tenth of ``|phi_ddot|``, the excess
    power of the fastest fifth split evenly between the linear and quadratic terms."""
    a_top = np.percentile(a, 99)
    low, high = a < 0.1 * a_top, a > 0.8 * a_top
    p0 = float(np.mean(y[low])) if np.any(low) else float(np.min(y))
    a_h = float(np.mean(a[high])) if np.any(high) else a_top
    excess = max((float(np.mean(y[high])) if np.any(high) else float(np.max(y))) - p0, 1e-6)
    return {"p0": p0, "p1": 0.5 * excess / a_h, "p2": 0.5 * excess / a_h**2}


def fit_core(sweeps: list[SweepRun], options) -> tuple[Any, dict[str, Any], np.ndarray]:
    """Joint least squares of ``p0, p1, p2``; returns the lmfit result, facts and the residual."""
    acc = np.concatenate([s.acceleration[s.fit_mask] for s in sweeps])
    y = np.concatenate([s.power[s.fit_mask] - s.p_idle for s in sweeps])
    a = np.abs(acc)
    params = lmfit.Parameters()
    for name, c in guess(a, y).items():
        lo, hi = BOUNDS[name]
        params.add(name, value=float(np.clip(c, lo + 1e-9 * (hi - lo), hi)), min=lo, max=hi)
    params.add("p_idle", value=float(np.mean([s.p_idle for s in sweeps])), vary=False)

    def residual(p):
        return y - geartrain.acceleration_power(acc, p["p0"].value, p["p1"].value, p["p2"].value)

    cost0 = float(np.sum(residual(params) ** 2))
    result = lmfit.minimize(residual, params, method="least_squares", max_nfev=options["max_nfev"])
    r = residual(result.params)
    facts = {"cost_initial": cost0, "cost_final": float(np.sum(r**2)),
             "acceleration_max_rad_s2": float(np.max(a)),
             "acceleration_p99_rad_s2": float(np.percentile(a, 99))}
    r2 = float(1.0 - np.sum(r**2) / np.sum((y - y.mean()) ** 2))
    return result, {**facts, "r2": r2}, r


def fit_geartrain(runs: list[paramfile.RunData], options: dict[str, Any] | None = None,
                  ) -> dict[str, dict[str, Any]]:
    """Fit ``quadratic-acceleration`` jointly to all geartrain sweeps of one group.

    Parameters
    ----------
    runs : list of RunData
        Accepted geartrain_sweep logs.
    options : dict, optional
        Config ``fit.geartrain`` (schema ``schemas/fit_geartrain.json``; defaults
        :data:`DEFAULT_OPTIONS`).

    Returns
    -------
    dict
        ``{"quadratic-acceleration": paramfile dict}``, with ``signal_processing`` (window,
        polyorder, mode, p_idle and its source per run) besides the contract's keys.

    Raises
    ------
    FitError
        For runs without angle/encoder, a missing ``counts_per_rev``, no stationary first second
        (and no ``idle_power_W``), or too few moving samples.
    """
    opts = check_options(options)
    if not runs:
        raise FitError("fit_geartrain: no runs given")
    plural = "s" if len(runs) != 1 else ""
    bar = Progress(len(runs) + 1, f"fit geartrain ({len(runs)} sweep{plural}: smoothing, joint fit)",
                   unit="steps")
    with bar:
        sweeps = []
        for run in runs:
            sweeps.append(prepare(run, opts))
            bar.update(note=f"smoothed {run.run_id}")
        result, facts, resid = fit_core(sweeps, opts)
        bar.update(note=FORM)
    processing = [{"run_id": s.run_id, "window_samples": s.window,
                   "window_s": s.window * float(np.median(np.diff(s.time))),
                   "f_max_Hz": s.f_max_Hz, "polyorder": opts["polyorder"], "mode": opts["mode"],
                   "p_idle_W": s.p_idle, "p_idle_source": s.p_idle_source,
                   "n_fit": int(np.count_nonzero(s.fit_mask))} for s in sweeps]
    r2 = facts.pop("r2")
    d = paramfile.from_lmfit("geartrain", FORM, result, geartrain.PARAMETER_UNITS[FORM],
                             residual=resid, extra_statistics=facts, r2=r2,
                             extra={"signal_processing": processing})
    d["parameters"]["p_idle"]["description"] = "; ".join(
        f"{s.run_id}: {s.p_idle:.4g} W ({s.p_idle_source})" for s in sweeps)
    return {FORM: d}
