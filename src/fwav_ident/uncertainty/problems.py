"""Each model's least-squares problem rebuilt from its logs, at the point of a parameter file.

A :class:`FitProblem` holds the fit's own residual (the function the fitting module minimises,
weighted as it weights it) as a function of the parameter values and of the subset of logs it
runs over. The Fisher check (:mod:`fwav_ident.uncertainty.fisher`) differentiates it; the
held-out check (:mod:`fwav_ident.uncertainty.heldout`) refits it without one log and evaluates
the left-out log with :attr:`FitProblem.metrics`.

``design`` lists the parameters whose identifiability the logs are judged on: the varied ones
plus those the fit held *because of the design* (flags ``single_rate``, ``single_voltage``,
``not_identified``, ``flat_profile``), so a design that cannot separate them shows it; a
parameter whose value is 0 has no relative scale and is left out (:attr:`FitProblem.unjudged`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fwav_ident.exceptions import FitError
from fwav_ident.fitting.paramfile import RunData

#: Flags whose parameters were held because the logs cannot identify them.
DESIGN_HELD_CODES = ("single_rate", "single_voltage", "not_identified", "flat_profile")


@dataclass
class FitProblem:
    """One fit's residual as a function of parameter values and of the logs it runs over.

    Attributes
    ----------
    model, form, group : str
    run_ids : list of str
        The logs of the joint fit.
    values : dict
        Parameter values at the point (the file's; derived ones left out).
    varied : list of str
        Parameters the fit varied (the held-out refits vary these).
    design : list of str
        Parameters judged by the Fisher check (``varied`` plus design-held ones).
    bounds : dict
        ``{name: (min, max)}``.
    residual_fn : callable
        ``residual_fn(values, run_ids) -> numpy.ndarray``: the fit's (weighted) residual.
    metrics_fn : callable
        ``metrics_fn(values, run_id) -> dict``: prediction errors of one log in physical units.
    unit : str
        Unit of the residual elements (``V``, ``sigma``, ``-``, ``W``).
    """

    model: str
    form: str
    group: str
    run_ids: list[str]
    values: dict[str, float]
    varied: list[str]
    design: list[str]
    bounds: dict[str, tuple[float, float]]
    residual_fn: Callable[[dict[str, float], list[str]], np.ndarray]
    metrics_fn: Callable[[dict[str, float], str], dict[str, float]]
    unit: str = "-"
    flags: list[dict] = field(default_factory=list)

    @property
    def unjudged(self) -> list[str]:
        """Varied or design-held parameters left out of the Fisher check: their value is 0, so
        they have no relative scale."""
        return [n for n in self.values if n not in self.design and self.values[n] == 0.0
                and (n in self.varied or any(n in str(f.get("parameter") or "").split(",")
                                             for f in self.flags))]

    def residual(self, values: dict[str, float] | None = None,
                 run_ids: list[str] | None = None) -> np.ndarray:
        """The residual at ``values`` (default the point) over ``run_ids`` (default all)."""
        return np.asarray(self.residual_fn({**self.values, **(values or {})},
                                           list(run_ids or self.run_ids)), dtype=float)


def _point(d: dict[str, Any]) -> tuple[dict[str, float], list[str], list[str], dict]:
    """Values, varied and design parameters and bounds of a parameter file."""
    params = d["parameters"]
    held_by_design = set()
    for f in d.get("flags") or []:
        if f.get("code") in DESIGN_HELD_CODES and f.get("parameter"):
            held_by_design.update(n.strip() for n in str(f["parameter"]).split(","))
    values = {n: float(p["value"]) for n, p in params.items()
              if not p.get("derived") and p.get("value") is not None}
    varied = [n for n, p in params.items() if p.get("vary") and not p.get("derived")]
    design = [n for n in params if n in values and (n in varied or n in held_by_design)
              and values[n] != 0.0]             # a zero value has no relative scale
    bounds = {n: (-np.inf if p.get("min") is None else float(p["min"]),
                  np.inf if p.get("max") is None else float(p["max"])) for n, p in params.items()}
    return values, varied, design, bounds


# ----------------------------------------------------------------------------- battery
def battery_problem(runs: list[RunData], d: dict[str, Any], options: dict | None = None,
                    ) -> FitProblem:
    """The battery fit's residual (window-mean model minus measured pack voltage). [V]

    Metrics of a left-out log: RMSE above cutoff [V] and the time error to the voltages the
    measured curve passes at 25, 50 and 75 % of its time to cutoff and to the cutoff itself [s].
    """
    from fwav_ident.fitting import battery as fb
    from fwav_ident.models import battery as rk

    opts = fb.merged_options(options)
    form = d["form"]
    prepared = {r.run_id: fb.prepare_run(r, opts) for r in runs}
    full_opts = dict(opts, cutoff_margin_V=-10.0)
    full = {r.run_id: fb.prepare_run(r, full_opts) for r in runs}
    values, varied, design, bounds = _point(d)

    def residual(vals, ids):
        return fb.residual_vector(form, [prepared[i] for i in ids], vals)

    def metrics(vals, run_id):
        run, whole = prepared[run_id], full[run_id]
        r = run.window_mean(fb.simulate(form, run, vals)) - run.v_window_V
        out = {"rmse": float(np.sqrt(np.mean(r**2))), "n_points": int(r.size)}
        cutoff = whole.n_s * whole.cutoff_V_per_cell
        t_cut = rk.time_to_cutoff(whole.t_window_s, whole.v_window_V, cutoff)
        ext = fb.extended(whole)
        v_model = ext.window_mean(fb.simulate(form, ext, vals))
        for frac in (0.25, 0.5, 0.75, 1.0):
            key = f"dt_{int(frac * 100)}pct_s"
            if not np.isfinite(t_cut):
                out[key] = float("nan")
                continue
            level = cutoff if frac == 1.0 else float(np.interp(
                whole.t_window_s[0] + frac * (t_cut - whole.t_window_s[0]),
                whole.t_window_s, whole.v_window_V))
            t_meas = rk.time_to_cutoff(whole.t_window_s, whole.v_window_V, level)
            t_mod = rk.time_to_cutoff(ext.t_window_s, v_model, level)
            out[key] = float(t_mod - t_meas)
        out["t_cutoff_measured_s"] = float(t_cut)
        return out

    return FitProblem("battery", form, str(d.get("group")), [r.run_id for r in runs], values,
                   varied, design, bounds, residual, metrics, "V", list(d.get("flags") or []))


# ----------------------------------------------------------------------------- servo
def servo_problem(runs: list[RunData], d: dict[str, Any], options: dict | None = None,
                  ) -> FitProblem:
    """The servo fit's residual: torque on the boundary and current on every sample, each over
    its effective-variance sigma (fixed from the file's point). [sigma]

    Metrics of a left-out log: RMSE of torque on its boundary samples [N m] and of current [A].
    """
    from fwav_ident.fitting import servo as fs

    opts = fs.check_options(options)
    form = d["form"]
    values, varied, design, bounds = _point(d)
    data = {r.run_id: fs.collect([r], opts) for r in runs}
    import lmfit

    pars = lmfit.Parameters()
    for n, v in values.items():
        pars.add(n, value=v)
    sigmas = {i: fs._weights(x, pars, opts) for i, x in data.items()}

    def parts(vals, run_id):
        p = lmfit.Parameters()
        for n, v in vals.items():
            p.add(n, value=v)
        return fs.residual_parts(p, data[run_id], sigmas[run_id], opts)

    def residual(vals, ids):
        out = []
        for i in ids:
            r_tau, r_i, s_tau, s_i = parts(vals, i)
            out += [r_tau / s_tau, r_i / s_i]
        return np.concatenate(out)

    def metrics(vals, run_id):
        r_tau, r_i, s_tau, s_i = parts(vals, run_id)
        w = np.concatenate([r_tau / s_tau, r_i / s_i])
        return {"rmse": float(np.sqrt(np.mean(w**2))), "n_points": int(w.size),
                "rmse_torque_Nm": float(np.sqrt(np.mean(r_tau**2))) if r_tau.size else np.nan,
                "rmse_current_A": float(np.sqrt(np.mean(r_i**2)))}

    return FitProblem("servo", form, str(d.get("group")), [r.run_id for r in runs], values, varied,
                   design, bounds, residual, metrics, "sigma", list(d.get("flags") or []))


# ----------------------------------------------------------------------------- geartrain
def geartrain_problem(runs: list[RunData], d: dict[str, Any], options: dict | None = None,
                      ) -> FitProblem:
    """The geartrain fit's residual: electrical power above idle minus the model. [W]"""
    from fwav_ident.fitting import geartrain as fg
    from fwav_ident.models import geartrain

    opts = fg.check_options(options)
    sweeps = {r.run_id: fg.prepare(r, opts) for r in runs}
    values, varied, design, bounds = _point(d)

    def residual(vals, ids):
        out = []
        for i in ids:
            s = sweeps[i]
            acc = s.acceleration[s.fit_mask]
            y = s.power[s.fit_mask] - s.p_idle
            out.append(y - geartrain.acceleration_power(acc, vals["p0"], vals["p1"], vals["p2"]))
        return np.concatenate(out)

    def metrics(vals, run_id):
        r = residual(vals, [run_id])
        return {"rmse": float(np.sqrt(np.mean(r**2))), "n_points": int(r.size)}

    return FitProblem("geartrain", d["form"], str(d.get("group")), list(sweeps), values, varied,
                   design, bounds, residual, metrics, "W", list(d.get("flags") or []))


# ----------------------------------------------------------------------------- drive line
def driveline_points(runs: list[RunData], options: dict | None = None):
    """Dwell points and the default fit's mask (stroke-limit dwells left out), shared by forms."""
    from fwav_ident.fitting import driveline as fd

    opts = {**fd.DEFAULT_OPTIONS, **(options or {})}
    points = fd.sweep_points(runs, opts)
    mask = np.ones(len(points.table), dtype=bool)
    if opts["exclude_near_limit"]:
        mask &= ~points.table["near_limit"].to_numpy(dtype=bool)
    return points, mask, opts


def driveline_problem(points, mask, opts, d: dict[str, Any]) -> FitProblem:
    """The drive-line fit's residual (complex first harmonic over measured amplitude). [-]

    Metrics of a left-out log: RMSE of the stroke amplitude [rad] and of the phase lag [rad].
    """
    import lmfit

    from fwav_ident.fitting import driveline as fd
    from fwav_ident.fitting import driveline_motor as fm

    form = d["form"]
    values, varied, design, bounds = _point(d)
    run_col = points.table["run_id"].to_numpy()
    w_eps = float((d.get("constants") or {}).get("w_eps", {}).get("value") or 0.0)
    method = (d.get("statistics") or {}).get("model_amplitude") or "harmonic-balance"

    def params_of(vals):
        p = lmfit.Parameters()
        for n, v in vals.items():
            p.add(n, value=v)
        return p

    def sub(ids):
        return mask & np.isin(run_col, list(ids))

    def response(vals, m):
        if form == fm.FORM:
            return fm.model_response(points, m, vals, w_eps, method=method)
        return fd.model_response(points, vals["J_s"], vals["B_l"], vals["C_D"], method=method,
                                 mask=m)

    def residual(vals, ids):
        m = sub(ids)
        if form == fm.FORM:
            return fm._residual(params_of(vals), points, m, w_eps, method, opts["use_phase"])
        return fd._residual(params_of(vals), points, m, method, opts["use_phase"])

    def metrics(vals, run_id):
        m = sub([run_id])
        if not m.any():
            return {"rmse": np.nan, "n_points": 0}
        amp, lag = response(vals, m)
        t = points.table[m]
        r = residual(vals, [run_id])
        dlag = np.angle(np.exp(1j * (lag - t["phase_lag_rad"].to_numpy())))
        return {"rmse": float(np.sqrt(np.mean(r**2))), "n_points": int(m.sum()),
                "rmse_amplitude_rad": float(np.sqrt(np.mean((amp - t["amplitude_rad"]) ** 2))),
                "rmse_phase_rad": float(np.sqrt(np.mean(dlag**2)))}

    ids = [r for r in dict.fromkeys(run_col.tolist())]
    return FitProblem("driveline", form, str(d.get("group")), ids, values, varied, design, bounds,
                   residual, metrics, "-", list(d.get("flags") or []))


# ----------------------------------------------------------------------------- wing
def wing_problem(runs: list[RunData], d: dict[str, Any], vehicle_cfg: dict[str, Any],
                 options: dict | None = None) -> FitProblem:
    """The wing fit's residual over its fitted (tunnel) dwells, weighted by their sigmas. [sigma]

    Metrics of a left-out log: RMSE of its cycle-mean lift and thrust [N].
    """
    from fwav_ident.fitting import wing as fw
    from fwav_ident.models.cycle import cycle_options_from_config
    from fwav_ident.pipeline.wing import run_dwells
    from fwav_ident.vehicle_config import wing_from_config

    opts = {**fw.DEFAULT_OPTIONS, **(options or {})}
    opts["bounds"] = {**fw.DEFAULT_OPTIONS["bounds"], **(options or {}).get("bounds", {})}
    wing = wing_from_config(str(d.get("group")), vehicle_cfg)
    cyc = cycle_options_from_config(vehicle_cfg)
    per_run = {r.run_id: run_dwells(r) for r in runs}
    still_only = all(x.still_air for ds in per_run.values() for x in ds)
    models = {}
    for rid, ds in per_run.items():
        used = [x for x in ds if still_only or not x.still_air]
        if used:
            models[rid] = fw._Model(used, wing, cyc, opts)
    values, varied, design, bounds = _point(d)
    if not models:
        raise FitError(f"wing {d.get('group')}: no dwell to evaluate")

    def residual(vals, ids):
        return np.concatenate([models[i].residual(vals) for i in ids if i in models])

    def metrics(vals, run_id):
        if run_id not in models:
            return {"rmse": np.nan, "n_points": 0}
        m = models[run_id]
        pred = m.predict(vals)
        r = np.array([[p["lift_N"] - x.lift_N, p["thrust_N"] - x.thrust_N]
                      for x, p in zip(m.dwells, pred, strict=True)])
        w = m.residual(vals)
        return {"rmse": float(np.sqrt(np.mean(w**2))), "n_points": int(w.size),
                "rmse_lift_N": float(np.sqrt(np.mean(r[:, 0] ** 2))),
                "rmse_thrust_N": float(np.sqrt(np.mean(r[:, 1] ** 2)))}

    return FitProblem("wing", d["form"], str(d.get("group")), list(models), values, varied, design,
                   bounds, residual, metrics, "sigma", list(d.get("flags") or []))
