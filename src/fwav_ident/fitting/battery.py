"""Joint fit of the battery model over all discharge logs of one ``battery.type``.

Pairs with :mod:`fwav_ident.models.battery` (form ``rate-kernel``) and
:mod:`fwav_ident.models.battery_alt` (forms ``kibam``, ``two-rc``). One residual over every
log: the pack voltage of the model minus the measured pack voltage, averaged over windows of
``resample_s`` (1 s by default) and kept while the measured window voltage is above the cutoff.

The model is always simulated on the raw samples (the rate term ``g(i)`` is evaluated on every
raw current sample, so a flap-frequency ripple enters as ``<g(i)>``, not ``g(<i>)``), and only
the residual is averaged: window averaging then removes the ripple and the noise without biasing
the fit. All forms are fitted on the same residual points, so their AIC/BIC compare.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import lmfit
import numpy as np

from fwav_ident.exceptions import FitError
from fwav_ident.fitting import paramfile
from fwav_ident.models import battery as rk
from fwav_ident.models import battery_alt as alt
from fwav_ident.progress import progress

DEFAULT_FORM = "rate-kernel"
ALTERNATIVE_FORMS: tuple[str, ...] = ("kibam", "two-rc")

DEFAULT_OPTIONS: dict[str, Any] = {
    "alternative_forms": ["kibam", "two-rc"],
    "resample_s": 1.0,
    "cutoff_V_per_cell": 3.0,
    "cutoff_margin_V": 0.0,
    "max_nfev": 3000,
    "initial": {},
    "fixed": {},
    "bounds": {},
}

#: Parameter scaling of the trust-region solver per form: ``"jac"`` (scipy's Jacobian scaling)
#: converges fastest for the rate kernel and the RC network; the KiBaM's valve constant ``k``
#: makes it crawl (about 6x more evaluations on the example data), plain scaling does not.
X_SCALE: dict[str, Any] = {"rate-kernel": "jac", "kibam": 1.0, "two-rc": "jac"}

#: Held when every log runs at one C-rate: a single rate cannot tell K1 from K2 (only
#: ``K1*C**K2`` is seen), nor two RC branches driven in proportion from one.
SINGLE_RATE_FIXED: dict[str, dict[str, float]] = {"rate-kernel": {"K2": 1.0},
                                                  "two-rc": {"r_tl": 0.0, "tau_tl": 500.0}}
#: C-rate spread (95th / 5th percentile of loaded windows) below which the logs count as one rate.
SINGLE_RATE_SPREAD = 1.5
#: A fitted value this close to a bound (fraction of the bound span) is flagged ``at_bound``.
NEAR_BOUND_REL = 1e-3

#: Physical bounds of every parameter (per cell; ``r0`` and ``K1`` capacity-normalised).
BOUNDS: dict[str, tuple[float, float]] = {
    "K1": (0.0, 1.0),
    "K2": (0.5, 3.0),
    "tau_b": (1.0, 2000.0),
    "r0": (0.0, 0.5),
    "c": (0.02, 0.995),
    "k": (1e-7, 1.0),
    "r_ts": (0.0, 0.5),
    "tau_ts": (1.0, 200.0),
    "r_tl": (0.0, 0.5),
    "tau_tl": (50.0, 5000.0),
    "ocv_e0": (0.0, 5.0),
    "ocv_e1": (1.0, 200.0),
    "ocv_c0": (2.5, 4.5),
    "ocv_c1": (-5.0, 5.0),
    "ocv_c2": (-10.0, 10.0),
    "ocv_c3": (-10.0, 10.0),
}


@dataclass(frozen=True)
class PreparedRun:
    """One log reduced to what the residual needs.

    Attributes
    ----------
    run_id : str
    time_s, current_A, voltage_V : numpy.ndarray
        Raw samples from the start of the log to the end of the fit span. [s], [A], [V]
    window : numpy.ndarray of int
        Window index of every raw sample.
    counts : numpy.ndarray
        Samples per window.
    t_window_s, v_window_V, i_window_A : numpy.ndarray
        Window means of time, measured pack voltage and current. [s], [V], [A]
    Q_Ah, n_s, soc0, cutoff_V_per_cell : float
        From the sidecar (cutoff from options when the sidecar has none).
    """

    run_id: str
    time_s: np.ndarray
    current_A: np.ndarray
    voltage_V: np.ndarray
    window: np.ndarray
    counts: np.ndarray
    t_window_s: np.ndarray
    v_window_V: np.ndarray
    i_window_A: np.ndarray
    Q_Ah: float
    n_s: int
    soc0: float
    cutoff_V_per_cell: float

    def window_mean(self, x: np.ndarray) -> np.ndarray:
        """Mean of a per-sample array over each window."""
        return np.bincount(self.window, weights=x, minlength=self.counts.size) / self.counts


def merged_options(options: dict | None) -> dict[str, Any]:
    """``options`` over :data:`DEFAULT_OPTIONS` (one level deep)."""
    out = {k: (dict(v) if isinstance(v, dict) else v) for k, v in DEFAULT_OPTIONS.items()}
    for k, v in (options or {}).items():
        out[k] = v
    return out


def _windows(t: np.ndarray, resample_s: float) -> np.ndarray:
    if resample_s and resample_s > 0:
        idx = np.floor((t - t[0]) / resample_s).astype(np.int64)
        _, inv = np.unique(idx, return_inverse=True)   # drop empty windows (logger gaps)
        return inv.astype(np.int64)
    return np.arange(t.size, dtype=np.int64)


def prepare_run(run: paramfile.RunData, options: dict[str, Any]) -> PreparedRun:
    """Reduce one accepted log: metadata, raw samples to the cutoff, window means.

    Raises
    ------
    FitError
        If the table lacks a canonical column, the sidecar lacks the pack data, the current is
        negative on average (wrong sign convention), or fewer than 3 windows lie above the cutoff.
    """
    tab = run.table
    missing = [c for c in ("time_s", "voltage_V", "current_A") if c not in tab.columns]
    if missing:
        raise FitError(f"{run.path or run.run_id}: discharge table lacks {missing}; "
                       "expected canonical columns time_s, voltage_V, current_A")
    where = run.path or run.run_id
    bat = run.metadata.get("battery", {})
    lacking = [k for k in ("capacity_mAh", "cells_series") if k not in bat]
    if lacking:
        raise FitError(f"{where}: sidecar lacks battery.{', battery.'.join(lacking)}; "
                       "expected the pack's capacity and cells in series")
    q = float(bat["capacity_mAh"]) / 1000.0
    n_s = int(bat["cells_series"])
    soc0 = float(bat.get("initial_soc", 1.0))
    cutoff = float(bat.get("cutoff_V_per_cell", options["cutoff_V_per_cell"]))
    t = tab["time_s"].to_numpy(dtype=float)
    v = tab["voltage_V"].to_numpy(dtype=float)
    i = tab["current_A"].to_numpy(dtype=float)
    ok = np.isfinite(t) & np.isfinite(v) & np.isfinite(i)
    t, v, i = t[ok], v[ok], i[ok]
    if t.size < 3:
        raise FitError(f"{where}: {t.size} finite samples; expected a discharge log")
    if np.mean(i) < 0:
        raise FitError(f"{where}: mean current {np.mean(i):.3g} A is negative; discharge logs "
                       "need current positive when discharging (declare columns.current.scale: -1)")
    win = _windows(t, float(options["resample_s"]))
    counts = np.bincount(win).astype(float)
    v_w = np.bincount(win, weights=v) / counts
    limit = n_s * (cutoff + float(options["cutoff_margin_V"]))
    below = np.flatnonzero(v_w <= limit)
    n_win = int(below[0]) if below.size else counts.size
    if n_win < 3:
        raise FitError(f"{where}: fewer than 3 windows above the cutoff "
                       f"{limit:.3f} V (pack); first voltage {v[0]:.3f} V at t = {t[0]:.3f} s")
    keep = win < n_win
    t, v, i, win = t[keep], v[keep], i[keep], win[keep]
    counts = counts[:n_win]
    return PreparedRun(
        run_id=run.run_id, time_s=t, current_A=i, voltage_V=v, window=win, counts=counts,
        t_window_s=np.bincount(win, weights=t) / counts, v_window_V=v_w[:n_win],
        i_window_A=np.bincount(win, weights=i) / counts, Q_Ah=q, n_s=n_s, soc0=soc0,
        cutoff_V_per_cell=cutoff)


# ----------------------------------------------------------------------------- model per form
def simulate(form: str, run: PreparedRun, values: dict[str, float]) -> np.ndarray:
    """Model pack voltage at every raw sample of ``run`` for ``form``."""
    return alt.simulate_form(form, run.time_s, run.current_A, run.Q_Ah, run.n_s, run.soc0,
                             **values)["v_pack_V"]


def residual_vector(form: str, runs: list[PreparedRun], values: dict[str, float]) -> np.ndarray:
    """Window-mean model minus measured pack voltage, all runs concatenated. [V]"""
    parts = [run.window_mean(simulate(form, run, values)) - run.v_window_V for run in runs]
    out = np.concatenate(parts)
    return np.where(np.isfinite(out), out, 10.0)


# ----------------------------------------------------------------------------- guesses
def guess_r0(runs: list[PreparedRun]) -> float:
    """Capacity-specific resistance from the sharpest current steps between raw samples."""
    est = []
    for run in runs:
        di = np.diff(run.current_A)
        dv = np.diff(run.voltage_V) / run.n_s
        big = np.abs(di) >= 0.5 * np.max(np.abs(di)) if di.size else np.zeros(0, bool)
        big &= np.abs(di) > 0.05 * run.Q_Ah
        if np.any(big):
            est.append(float(np.median(-dv[big] / di[big])) * run.Q_Ah)
    r0 = float(np.median(est)) if est else 0.02
    return float(np.clip(r0, 1e-3, 0.3))


def guess_ocv(runs: list[PreparedRun], r0: float) -> dict[str, float]:
    """Chen's OCV curve shifted so that it meets the first loaded samples of the logs."""
    tops = []
    for run in runs:
        first = run.window == 0
        v0 = np.mean(run.voltage_V[first]) / run.n_s + r0 * np.mean(run.current_A[first]) / run.Q_Ah
        tops.append(v0 - float(rk.open_circuit_voltage(run.soc0)))
    out = dict(rk.CHEN_OCV)
    out["ocv_c0"] = float(np.clip(rk.CHEN_OCV["ocv_c0"] + np.median(tops), 2.6, 4.4))
    return out


def initial_values(form: str, runs: list[PreparedRun]) -> dict[str, float]:
    """Starting values of every parameter of ``form``, from the data where they can be."""
    r0 = guess_r0(runs)
    vals = guess_ocv(runs, 0.5 * r0)
    if form == "rate-kernel":
        vals.update({"K1": 0.02, "K2": 1.2, "tau_b": 30.0, "r0": 0.5 * r0})
    elif form == "kibam":
        vals.update({"c": 0.7, "k": 2e-3, "r0": 0.7 * r0})
    else:
        vals.update({"r0": 0.5 * r0, "r_ts": 0.3 * r0, "tau_ts": 30.0, "r_tl": 0.3 * r0,
                     "tau_tl": 300.0})
    return vals


def rate_spread(runs: list[PreparedRun]) -> float:
    """Ratio of the 95th to the 5th percentile of the loaded windows' C-rates (1 = one rate)."""
    rates = np.concatenate([np.abs(r.i_window_A) / r.Q_Ah for r in runs])
    loaded = rates[rates > 0.05 * rates.max()] if rates.size and rates.max() > 0 else rates
    if loaded.size == 0:
        return 1.0
    return float(np.percentile(loaded, 95) / np.percentile(loaded, 5))


def single_rate_fixed(form: str, runs: list[PreparedRun]) -> dict[str, float]:
    """Parameters held when every log runs at one C-rate (:data:`SINGLE_RATE_FIXED`), else none."""
    return dict(SINGLE_RATE_FIXED.get(form, {})) if rate_spread(runs) < SINGLE_RATE_SPREAD else {}


def make_params(form: str, runs: list[PreparedRun], options: dict[str, Any]) -> lmfit.Parameters:
    """lmfit parameters with guesses, physical bounds, and the options' overrides.

    When all logs run at one C-rate, the parameters of :data:`SINGLE_RATE_FIXED` are held (the
    options' ``fixed`` still win); the fit flags it.
    """
    names = alt.FORMS[form][1]
    init = initial_values(form, runs)
    init.update({k: float(v) for k, v in (options.get("initial") or {}).items() if k in names})
    fixed = single_rate_fixed(form, runs)
    fixed.update({k: float(v) for k, v in (options.get("fixed") or {}).items() if k in names})
    params = lmfit.Parameters()
    for name in names:
        lo, hi = (options.get("bounds") or {}).get(name, BOUNDS[name])
        value = fixed.get(name, init[name])
        params.add(name, value=float(np.clip(value, lo, hi)), min=lo, max=hi,
                   vary=name not in fixed)
    return params


# ----------------------------------------------------------------------------- fit
def _constants(runs: list[PreparedRun], metadata: list[dict]) -> dict[str, dict]:
    first = runs[0]
    const = {"n_s": paramfile.constant_entry(first.n_s, "-"),
             "Q_Ah": paramfile.constant_entry(first.Q_Ah, "A h"),
             "capacity_mAh": paramfile.constant_entry(first.Q_Ah * 1000.0, "mA h"),
             "cutoff_V_per_cell": paramfile.constant_entry(first.cutoff_V_per_cell, "V")}
    masses = [m.get("battery", {}).get("mass_g") for m in metadata]
    if masses and masses[0] is not None:
        const["mass_g"] = paramfile.constant_entry(float(masses[0]), "g")
    return const


def _battery_flags(form: str, runs: list[PreparedRun]) -> list[dict]:
    """Flags beyond the generic ones: mixed packs, logs without current steps or rests."""
    flags = []
    packs = {(r.n_s, round(r.Q_Ah, 6)) for r in runs}
    if len(packs) > 1:
        flags.append({"parameter": None, "code": "mixed_packs",
                      "message": "logs of one battery.type disagree on cells_series/capacity "
                                 f"{sorted(packs)}; constants show the first log's"})
    stepped = False
    for r in runs:
        rel = np.ptp(r.i_window_A[1:]) / max(np.mean(np.abs(r.i_window_A)), 1e-9)
        stepped |= rel > 0.2
    if not stepped:
        names = ",".join(n for n in alt.FORMS[form][1] if not n.startswith("ocv_"))
        flags.append({"parameter": names, "code": "constant_current_only",
                      "message": "every log is a constant-current discharge (no pulses or rests): "
                                 f"{names.replace(',', ', ')} are not separately identifiable; judge "
                                 "the fit by voltage and time-to-cutoff prediction"})
    held = single_rate_fixed(form, runs)
    if held:
        flags.append({"parameter": ",".join(held), "code": "single_rate",
                      "message": f"all logs run at one C-rate (spread {rate_spread(runs):.2f} < "
                                 f"{SINGLE_RATE_SPREAD}): held "
                                 + ", ".join(f"{k} = {v:g}" for k, v in held.items())
                                 + "; the rate dependence is not identified"})
    return flags


def near_bound_flags(params: lmfit.Parameters, rel: float = NEAR_BOUND_REL) -> list[dict]:
    """``at_bound`` flags for parameters closer than ``rel`` (fraction of the span) to a bound.

    The generic check (:func:`fwav_ident.fitting.paramfile.generic_flags`) catches values *on* a
    bound (1e-6 of the span); a trust-region solver often stops a hair inside it, which is the
    same finding.
    """
    flags = []
    for name, p in params.items():
        if not p.vary or not (np.isfinite(p.min) and np.isfinite(p.max)):
            continue
        span = p.max - p.min
        for bound, label in ((p.min, "lower"), (p.max, "upper")):
            gap = abs(p.value - bound)
            if 1e-6 * span < gap <= rel * span:
                flags.append({"parameter": name, "code": "at_bound",
                              "message": f"{name} = {p.value:.6g} is within {gap / span:.1e} of "
                                         f"the span of its {label} bound {bound:.6g}: the data "
                                         "do not constrain it inside the bounds"})
    return flags


def extended(run: PreparedRun, fraction: float = 0.25) -> PreparedRun:
    """``run`` continued past its last sample with the mean current of its last 10 windows.

    Lets the model reach the cutoff when it predicts a longer discharge than the log holds
    (time-to-cutoff is compared on the extended grid; the measured voltage there is NaN).
    """
    dt = float(np.median(np.diff(run.time_s)))
    n_more = int(np.ceil(fraction * (run.time_s[-1] - run.time_s[0]) / dt))
    tail = np.mean(run.i_window_A[-10:])
    t = np.concatenate([run.time_s, run.time_s[-1] + dt * np.arange(1, n_more + 1)])
    i = np.concatenate([run.current_A, np.full(n_more, tail)])
    v = np.concatenate([run.voltage_V, np.full(n_more, np.nan)])
    win = np.concatenate([run.window, run.window[-1] + 1 + np.arange(n_more)])
    counts = np.bincount(win).astype(float)
    return PreparedRun(run.run_id, t, i, v, win, counts, np.bincount(win, weights=t) / counts,
                       np.bincount(win, weights=v) / counts, np.bincount(win, weights=i) / counts,
                       run.Q_Ah, run.n_s, run.soc0, run.cutoff_V_per_cell)


def per_run_statistics(form: str, runs: list[PreparedRun], values: dict[str, float],
                       full_runs: list[PreparedRun]) -> dict[str, dict]:
    """RMSE above cutoff and time to cutoff, measured vs model, for every log. [V], [s]"""
    out = {}
    for run, full in zip(runs, full_runs, strict=True):
        r = run.window_mean(simulate(form, run, values)) - run.v_window_V
        cutoff = full.n_s * full.cutoff_V_per_cell
        t_meas = rk.time_to_cutoff(full.t_window_s, full.v_window_V, cutoff)
        ext = extended(full)
        t_model = rk.time_to_cutoff(ext.t_window_s, ext.window_mean(simulate(form, ext, values)),
                                    cutoff)
        err = (t_model - t_meas) / t_meas if np.isfinite(t_meas) and t_meas > 0 else float("nan")
        out[run.run_id] = {"n_points": int(r.size), "rmse_V": float(np.sqrt(np.mean(r**2))),
                           "rmse_V_per_cell": float(np.sqrt(np.mean(r**2))) / run.n_s,
                           "time_to_cutoff_measured_s": t_meas, "time_to_cutoff_model_s": t_model,
                           "time_to_cutoff_error": err}
    return out


def fit_form(form: str, runs: list[PreparedRun], full_runs: list[PreparedRun],
             metadata: list[dict], options: dict[str, Any]) -> dict[str, Any]:
    """Fit one form jointly over ``runs`` and build its parameter-file dict."""
    params = make_params(form, runs, options)
    units = alt.FORMS[form][2]

    def objective(p: lmfit.Parameters) -> np.ndarray:
        return residual_vector(form, runs, p.valuesdict())

    cost0 = float(np.sum(objective(params) ** 2))
    # lsmr: no dense SVD of the Jacobian per iteration (with oversubscribed BLAS threads that SVD
    # dominated the wall time, about 0.2 s each); same optimum on the example and Enertech data.
    result = lmfit.minimize(objective, params, method="least_squares", tr_solver="lsmr",
                            max_nfev=int(options["max_nfev"]), x_scale=X_SCALE[form])
    values = result.params.valuesdict()
    res = residual_vector(form, runs, values)
    v_all = np.concatenate([r.v_window_V for r in runs])
    r2 = 1.0 - float(np.sum(res**2)) / float(np.sum((v_all - v_all.mean()) ** 2))
    extra_stats = {"initial_chisqr": cost0,              # sum of squared residuals [V^2]
                   "final_chisqr": float(np.sum(res**2)),
                   "per_run": per_run_statistics(form, runs, values, full_runs),
                   "resample_s": float(options["resample_s"])}
    flags = _battery_flags(form, runs) + near_bound_flags(result.params)
    return paramfile.from_lmfit("battery", form, result, units, residual=res,
                                constants=_constants(runs, metadata), r2=r2,
                                extra_statistics=extra_stats, extra_flags=flags)


def fit_battery(runs: list[paramfile.RunData], options: dict | None = None) -> dict[str, dict]:
    """Fit the battery forms jointly over the accepted discharge logs of one ``battery.type``.

    Parameters
    ----------
    runs : list of RunData
        Accepted logs (canonical tables ``time_s, voltage_V, current_A``; merged sidecars with
        ``battery.capacity_mAh``, ``battery.cells_series``, optional ``initial_soc`` and
        ``cutoff_V_per_cell``).
    options : dict, optional
        ``fit.battery`` of the config (schema ``schemas/fit_battery.json``): ``alternative_forms``
        (default ``["kibam", "two-rc"]``), ``resample_s`` (window of the residual, 1 s; 0 = raw samples),
        ``cutoff_V_per_cell`` (3.0 when a sidecar has none), ``cutoff_margin_V`` (0), ``max_nfev``,
        ``initial``/``fixed`` (``{name: value}``), ``bounds`` (``{name: [min, max]}``).

    Returns
    -------
    dict
        ``{"rate-kernel": param_dict, "kibam": ..., "two-rc": ...}``, default form first; each built
        with :func:`fwav_ident.fitting.paramfile.from_lmfit`, with per-log RMSE and time-to-cutoff
        errors under ``statistics.per_run``.

    Raises
    ------
    FitError
        If there are no runs or no run has samples above its cutoff.
    """
    if not runs:
        raise FitError("fit_battery: no accepted discharge logs")
    opts = merged_options(options)
    forms = [DEFAULT_FORM] + [f for f in opts["alternative_forms"] if f != DEFAULT_FORM]
    for f in forms:
        if f not in alt.FORMS:
            raise FitError(f"fit.battery.alternative_forms: unknown form {f!r}; expected one of "
                           f"{list(ALTERNATIVE_FORMS)}")
    prepared = [prepare_run(r, opts) for r in runs]
    full_opts = dict(opts, cutoff_margin_V=-10.0)      # whole log, for time-to-cutoff
    full = [prepare_run(r, full_opts) for r in runs]
    metadata = [r.metadata for r in runs]
    label = f"fit battery ({len(runs)} log{'s' if len(runs) != 1 else ''})"
    return {f: fit_form(f, prepared, full, metadata, opts)
            for f in progress(forms, label, unit="forms")}
