"""Fit of the wing's aeroelastic parameters, form ``torsion-gk`` (docs/model-forms.md section 6).

Data: the dwells of wing-bench logs (:class:`fwav_ident.signal.dwells.DwellRecord`), each
reduced to its plunge fundamental, its cycle-mean lift and thrust (after the rest tare) and its
lift ensemble-averaged over the plunge phase, each with a noise estimate.

Model: the vehicle model's own cycle solver with the prescribed stroke
(:func:`fwav_ident.models.bench.solve_prescribed`) driven by each dwell's measured fundamental, at
its airspeed and mount angle; the model side is the root reaction (aerodynamic + inertial force
of both wings) minus the reaction of the stopped wing at the rest angle, which the rest tare
removed from the data together with the load-cell zero (zero in still air).

Residuals (tunnel dwells, airspeed > 0, only): ``(model - measured) / sigma`` of the cycle-mean
lift, of the cycle-mean thrust and of the phase-resolved lift in every phase bin. Still-air
dwells are predicted with the fitted parameters and reported beside them (``dwells`` list of the
parameter file, ``role: prediction``).

Parameters: ``GJ_Nm2`` and ``gk_k2`` (``EI_Nm2`` fixed at config unless ``fit_EI``).

Two stages (docs/wing-identification.md, "How the fit runs"): a start stage on a coarser, looser
cycle (``coarse`` options) from the config values, then the fit grid from its optimum with the
start stage's Jacobian kept fixed (one evaluation per iteration).

Each varied parameter gets a **cost profile**: chi^2 over a log-spaced grid (a factor 2 either
side of the optimum by default) with the other parameters re-fitted at each grid point (one
Gauss-Newton step with the stage's Jacobian), on the start stage's cycle by default
(``profile_model``). With the chi^2 scaled by its reduced value (when above 1), a rise below
``flat_delta_chi2`` (3.84, the 95 % level of one parameter) at either end of the grid means the
data do not bound the parameter within a factor 2: it is flagged ``flat_profile``, held at its
config value and the others re-fitted.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

import lmfit
import numpy as np

from fwav_ident.exceptions import FitError
from fwav_ident.fitting.paramfile import constant_entry, from_lmfit
from fwav_ident.models.bench import single_blas_thread, solve_prescribed
from fwav_ident.models.wing import Wing
from fwav_ident.progress import Progress
from fwav_ident.signal.dwells import DwellRecord

FORM = "torsion-gk"
UNITS = {"GJ_Nm2": "N m^2", "gk_k2": "-", "EI_Nm2": "N m^2"}
PARAMETERS = ("GJ_Nm2", "gk_k2", "EI_Nm2")

#: Options of ``fit.wing`` and their defaults.
DEFAULT_OPTIONS: dict[str, Any] = {
    "n_strips": 16, "n_steps": 64,           # the fit's discretisation of the cycle solver
    "tolerance": 1e-5,                       # fixed point tight enough for finite differences
    "structure": "fd",
    "use_phase": True,                       # phase-resolved lift in the residual
    "fit_EI": False,
    "bounds": {"GJ_Nm2": [0.005, 2.0], "gk_k2": [0.2, 10.0], "EI_Nm2": [0.05, 5.0]},
    "diff_step": 1e-2,                       # relative finite-difference step
    "max_nfev": 30,                          # of a stage started from the config values
    "max_nfev_refine": 12,                   # of the fit-grid stage after the start stage
    "xtol": 1e-4, "ftol": 1e-6,              # relative step and cost change that end a stage
    # start stage: the same fit on a coarser, looser cycle (about half the cost per evaluation)
    # from the config values; its optimum starts the fit-grid stage. None: no start stage.
    "coarse": {"n_strips": 8, "n_steps": 32, "tolerance": 1e-4, "diff_step": 2e-2,
               "xtol": 1e-3, "ftol": 1e-4},
    # cycle of the cost profiles: "coarse" (the start stage's, about its own optimum; half the
    # cost) or "fit" (the fit grid's, about the reported optimum)
    "profile_model": "coarse",
    # Jacobian of the fit-grid stage: "coarse" (the start stage's last one, kept fixed: one
    # evaluation per iteration; lmfit's stderr then come from it) or "fd" (finite differences)
    "fit_jacobian": "coarse",
    "profile_points": 3,                     # per parameter, log-spaced, optimum included
    "profile_factor": 2.0,                   # grid spans optimum / factor ... optimum * factor
    "flat_delta_chi2": 3.84,
}


class _Model:
    """Evaluates the dwells at a parameter point (caches the stopped-wing reactions)."""

    def __init__(self, dwells: list[DwellRecord], wing: Wing, cycle_options: dict, opts: dict,
                 warm: dict | None = None):
        self.dwells = dwells
        self.wing = wing
        self.opts = opts
        self.base = {**cycle_options, "n_strips": int(opts["n_strips"]),
                     "n_steps": int(opts["n_steps"]), "tolerance": float(opts["tolerance"]),
                     "structure": opts["structure"]}
        self.nfev = 0
        # last converged cycle of each dwell (warm start); shared between fits of the same dwells
        self._warm: dict[int, Any] = {} if warm is None else warm
        self._recent: dict[tuple, np.ndarray] = {}   # the last few residuals by parameters
        self._last_pred: tuple[tuple, list] | None = None

    def _setup(self, p: dict[str, float]):
        wing = replace(self.wing, GJ_Nm2=float(p["GJ_Nm2"]), EI_root_Nm2=float(p["EI_Nm2"]))
        opt = dict(self.base)
        opt["aero"] = {**self.base.get("aero", {}), "gk_k2": float(p["gk_k2"])}
        return wing, opt

    def predict(self, p: dict[str, float], dwells: list[DwellRecord] | None = None) -> list[dict]:
        """Model mean lift, thrust and phase-binned lift of each dwell at parameters ``p``."""
        key = tuple(float(p[n]) for n in PARAMETERS)
        if dwells is None and self._last_pred is not None and self._last_pred[0] == key:
            return self._last_pred[1]
        out = self._predict(p, dwells)
        if dwells is None:
            self._last_pred = (key, out)
        return out

    def _predict(self, p, dwells):
        wing, opt = self._setup(p)
        self.nfev += 1
        rest_cache: dict[tuple, tuple[float, float]] = {}
        out = []
        for d in self.dwells if dwells is None else dwells:
            key = (d.airspeed_m_s, d.mount_angle_rad, round(d.rest_angle_rad, 4))
            if key not in rest_cache:
                if d.airspeed_m_s <= 0 or not np.isfinite(d.rest_angle_rad):
                    rest_cache[key] = (0.0, 0.0)
                else:
                    _, rr = solve_prescribed(d.airspeed_m_s, d.mount_angle_rad, d.frequency_Hz,
                                             0.0, wing, mean_rad=d.rest_angle_rad, options=opt)
                    rest_cache[key] = (rr.mean_lift_N, rr.mean_thrust_N)
            r0l, r0t = rest_cache[key]
            res, rr = solve_prescribed(d.airspeed_m_s, d.mount_angle_rad, d.frequency_Hz,
                                       d.amplitude_rad, wing, mean_rad=d.mean_rad, options=opt,
                                       initial=self._warm.get(id(d)))
            if not res.converged and id(d) in self._warm:   # warm start failed: start cold
                res, rr = solve_prescribed(d.airspeed_m_s, d.mount_angle_rad, d.frequency_Hz,
                                           d.amplitude_rad, wing, mean_rad=d.mean_rad,
                                           options=opt)
            if res.converged:
                self._warm[id(d)] = res
            n = rr.lift_N.size
            grid = 2 * np.pi * np.arange(n) / n
            width = 2 * np.pi / d.phase_bins_rad.size
            sub = d.phase_bins_rad[:, None] + width * (np.arange(8)[None, :] + 0.5 - 4) / 8
            lp = np.interp(np.mod(sub, 2 * np.pi), grid, rr.lift_N, period=2 * np.pi).mean(axis=1)
            out.append({"lift_N": rr.mean_lift_N - r0l, "thrust_N": rr.mean_thrust_N - r0t,
                        "lift_phase_N": lp - r0l, "converged": bool(res.converged)})
        return out

    def residual(self, p: dict[str, float]) -> np.ndarray:
        """Weighted residual over the fitted dwells (the last one is kept, not recomputed)."""
        key = tuple(float(p[n]) for n in PARAMETERS)
        if key in self._recent:
            return self._recent[key].copy()
        pred = self.predict(p)
        parts = []
        for d, m in zip(self.dwells, pred, strict=True):
            parts.append([(m["lift_N"] - d.lift_N) / d.lift_sigma_N,
                          (m["thrust_N"] - d.thrust_N) / d.thrust_sigma_N])
            if self.opts["use_phase"]:
                ok = np.isfinite(d.lift_phase_N)
                parts.append((m["lift_phase_N"][ok] - d.lift_phase_N[ok])
                             / d.lift_phase_sigma_N[ok])
        r = np.concatenate([np.atleast_1d(np.asarray(x, dtype=float)) for x in parts])
        self._recent[key] = r
        while len(self._recent) > 8:
            self._recent.pop(next(iter(self._recent)))
        return r.copy()


def _params(start: dict[str, float], vary: dict[str, bool], bounds: dict) -> lmfit.Parameters:
    params = lmfit.Parameters()
    for name in PARAMETERS:
        lo, hi = bounds[name]
        params.add(name, value=float(np.clip(start[name], lo, hi)), min=lo, max=hi,
                   vary=bool(vary[name]))
    return params


def _minimise(model: _Model, start, vary, opts, jac: dict[str, np.ndarray] | None = None):
    """lmfit ``least_squares`` (trust-region reflective) over the varied parameters.

    ``jac``: Jacobian columns to use at every iterate instead of finite differences (a chord
    method: each iteration costs one model evaluation; the step's acceptance still uses the
    model's own cost).
    """
    def fcn(params):
        return model.residual(params.valuesdict())

    params = _params(start, vary, opts["bounds"])
    kws: dict[str, Any] = {"diff_step": float(opts["diff_step"])}
    if jac is not None:
        fixed = np.column_stack([jac[n] for n in params if params[n].vary])
        kws = {"jac": lambda _p: fixed}
    return lmfit.minimize(fcn, params, method="least_squares", max_nfev=int(opts["max_nfev"]),
                          xtol=float(opts["xtol"]), ftol=float(opts["ftol"]), **kws)


def _jacobian_columns(result) -> dict[str, np.ndarray] | None:
    """Columns of the fit's last Jacobian (weighted residual) by parameter name, if it has one."""
    jac = getattr(result, "jac", None)
    names = list(getattr(result, "var_names", []) or [])
    if jac is None or np.ndim(jac) != 2 or np.shape(jac)[1] != len(names):
        return None
    jac = np.asarray(jac, dtype=float)
    return {n: jac[:, i] for i, n in enumerate(names)} if np.all(np.isfinite(jac)) else None


def cost_profile(model: _Model, best: dict[str, float], name: str, vary: dict[str, bool],
                 opts: dict, r_best: np.ndarray | None = None,
                 jac: dict[str, np.ndarray] | None = None) -> dict[str, Any]:
    """Profile of chi^2 over ``name`` with the other varied parameters re-fitted (one GN step).

    The Gauss-Newton step at each grid point uses ``jac`` (columns of the weighted residual's
    Jacobian at the optimum, by parameter name, e.g. the fit's own last Jacobian) when given,
    else forward differences at the grid point; the chi^2 is always that of the model evaluated
    after the step (or before it, when the step did not lower it).

    Returns
    -------
    dict
        ``values``, ``chi2`` (raw), ``delta_chi2_scaled`` (rise over the optimum divided by the
        reduced chi^2 when above 1), ``flat`` and the rise at the low and high end.
    """
    lo, hi = opts["bounds"][name]
    k = int(opts["profile_points"])
    fac = float(opts["profile_factor"])
    grid = best[name] * np.logspace(-np.log10(fac), np.log10(fac), k)
    grid = np.clip(grid, lo, hi)
    others = [n for n in PARAMETERS if vary[n] and n != name]
    r_best = model.residual(best) if r_best is None else r_best
    chi2_best = float(r_best @ r_best)
    dof = max(r_best.size - sum(vary.values()), 1)
    scale = max(chi2_best / dof, 1.0)
    chi2 = []
    for v in grid:
        if np.isclose(v, best[name], rtol=1e-9):     # the optimum itself
            chi2.append(chi2_best)
            continue
        p = {**best, name: float(v)}
        r0 = model.residual(p)
        if others:
            cols = []
            for o in others:
                if jac is not None and o in jac:
                    cols.append(jac[o])
                    continue
                h = float(opts["diff_step"]) * max(abs(p[o]), 1e-6)
                cols.append((model.residual({**p, o: p[o] + h}) - r0) / h)
            J = np.column_stack(cols)
            step, *_ = np.linalg.lstsq(J, -r0, rcond=None)
            for o, s in zip(others, step, strict=True):
                olo, ohi = opts["bounds"][o]
                p[o] = float(np.clip(p[o] + s, olo, ohi))
            r1 = model.residual(p)
            r0 = r1 if r1 @ r1 < r0 @ r0 else r0
        chi2.append(float(r0 @ r0))
    chi2 = np.array(chi2)
    rise = (chi2 - chi2_best) / scale
    thr = float(opts["flat_delta_chi2"])
    return {"parameter": name, "values": grid.tolist(), "chi2": chi2.tolist(),
            "chi2_min": chi2_best, "scale": scale, "delta_chi2_scaled": rise.tolist(),
            "rise_low": float(rise[0]), "rise_high": float(rise[-1]),
            "flat": bool(min(rise[0], rise[-1]) < thr)}


def _dwell_table(dwells, pred, role):
    rows = []
    for d, m in zip(dwells, pred, strict=True):
        ok = np.isfinite(d.lift_phase_N)
        rows.append({"source": d.source, "role": role, "airspeed_m_s": d.airspeed_m_s,
                     "frequency_Hz": d.frequency_Hz, "amplitude_rad": d.amplitude_rad,
                     "lift_N": d.lift_N, "lift_model_N": m["lift_N"],
                     "lift_sigma_N": d.lift_sigma_N, "thrust_N": d.thrust_N,
                     "thrust_model_N": m["thrust_N"], "thrust_sigma_N": d.thrust_sigma_N,
                     "lift_phase_rmse_N": float(np.sqrt(np.mean(
                         (m["lift_phase_N"][ok] - d.lift_phase_N[ok]) ** 2))),
                     "converged": m["converged"]})
    return rows


def fit_wing(dwells: list[DwellRecord], wing: Wing, cycle_options: dict, *,
             prior: dict[str, float] | None = None,
             options: dict[str, Any] | None = None, start: dict[str, float] | None = None,
             warm: dict[str, dict] | None = None) -> dict[str, Any]:
    """Joint fit of ``GJ_Nm2`` and ``gk_k2`` (``EI_Nm2`` optional) over the dwells of one wing.

    Parameters
    ----------
    dwells : list of DwellRecord
        All dwells of the wing (tunnel dwells are fitted, still-air dwells predicted).
    wing : Wing
        The config wing (geometry, mass; its ``GJ_Nm2`` and ``EI_root_Nm2`` are the priors).
    cycle_options : dict
        Cycle options from config (:func:`fwav_ident.models.cycle.cycle_options_from_config`;
        its ``aero.gk_k2`` is the prior); the fit's discretisation overrides ``n_strips``,
        ``n_steps``, ``tolerance``, ``structure``.
    prior : dict, optional
        Start values and held values of unidentified parameters; default from config.
    options : dict, optional
        See :data:`DEFAULT_OPTIONS`.
    start : dict, optional
        Start values of the varied parameters (default ``prior``), e.g. a joint fit's optimum
        for the per-run fit of one of its logs; a parameter flagged ``flat_profile`` is still
        held at ``prior``.
    warm : dict, optional
        Warm-start store (``{}`` to begin with) shared between fits of the same
        :class:`DwellRecord` objects: each keeps the last converged cycles there.

    Returns
    -------
    dict
        Parameter-file dict (form ``torsion-gk``) with ``profiles`` (cost profile per varied
        parameter) and ``dwells`` (measured vs model of every dwell, ``role`` ``calibration`` or
        ``prediction``); flags ``flat_profile`` for parameters the data do not bound.

    Raises
    ------
    FitError
        When no dwell is given. With still-air dwells only, those are fitted (flag
        ``still_air_only``).
    """
    with single_blas_thread():
        return _fit_wing(dwells, wing, cycle_options, prior, options, start, warm)


def _fit_wing(dwells, wing, cycle_options, prior, options, start_values=None, warm=None):
    opts = {**DEFAULT_OPTIONS, **(options or {})}
    opts["bounds"] = {**DEFAULT_OPTIONS["bounds"], **(options or {}).get("bounds", {})}
    if prior is None:
        prior = {"GJ_Nm2": wing.GJ_Nm2, "EI_Nm2": wing.EI_root_Nm2,
                 "gk_k2": float(cycle_options.get("aero", {}).get("gk_k2", 1.0))}
    if not dwells:
        raise FitError("wing fit: no dwell given")
    fitted = [d for d in dwells if not d.still_air]
    predicted = [d for d in dwells if d.still_air]
    flags = []
    if not fitted:   # still air only: fit them (and say so); nothing is left to predict
        fitted, predicted = predicted, []
        flags.append({"parameter": None, "code": "still_air_only",
                      "message": f"all {len(fitted)} dwells are in still air: fitted to them "
                                 "(the linear torsion model is weakest in hover)"})
    warm = {} if warm is None else warm
    model = _Model(fitted, wing, cycle_options, opts, warm.setdefault("fit", {}))
    vary = {"GJ_Nm2": True, "gk_k2": True, "EI_Nm2": bool(opts["fit_EI"])}
    start = {**prior, **(start_values or {})}
    copts = {**opts, **(opts.get("coarse") or {})}
    coarse = bool(opts.get("coarse")) and (int(copts["n_strips"]) * int(copts["n_steps"])
                                           < int(opts["n_strips"]) * int(opts["n_steps"]))
    # steps: [coarse fit], fit, one cost profile per varied parameter, predictions
    bar = Progress(int(coarse) + 2 + sum(vary.values()),
                   f"fit wing {getattr(wing, 'name', '') or '?'} ({len(fitted)} dwells)",
                   unit="steps")
    with bar:   # prints "stopped" with the reason when a stage raises
        cmodel = cresult = None
        if coarse:
            # start stage on a coarser cycle, from the config values
            cmodel = _Model(fitted, wing, cycle_options, copts, warm.setdefault("coarse", {}))
            cresult = _minimise(cmodel, start, vary, copts)
            start = {**prior, **cresult.params.valuesdict()}
            bar.update(note="coarse fit")
        cjac = None if cresult is None or opts["fit_jacobian"] != "coarse" else _jacobian_columns(
            cresult)
        result = _minimise(model, start, vary, opts if cresult is None else
                           {**opts, "max_nfev": opts["max_nfev_refine"]}, cjac)
        best = result.params.valuesdict()
        bar.update(note="fit")
        if cmodel is not None and opts["profile_model"] == "coarse":
            pmodel, pbest, presult, popts = cmodel, start, cresult, copts
        else:
            pmodel, pbest, presult, popts = model, best, result, opts
        jac = _jacobian_columns(presult)
        r_pbest = pmodel.residual(pbest)
        profiles = {}
        for n in (n for n in PARAMETERS if vary[n]):
            profiles[n] = cost_profile(pmodel, pbest, n, vary, popts, r_pbest, jac)
            bar.update(note=f"cost profile of {n}")
        flat = [n for n, pr in profiles.items() if pr["flat"]]
        for n in flat:
            pr = profiles[n]
            flags.append({"parameter": n, "code": "flat_profile",
                          "message": f"cost profile of {n} rises by {pr['rise_low']:.3g} / "
                                     f"{pr['rise_high']:.3g} (scaled chi^2) at a factor "
                                     f"{opts['profile_factor']:g} below / above the optimum "
                                     f"{pbest[n]:.4g} (< {opts['flat_delta_chi2']:g}): not "
                                     "identified by these dwells; held at its config value "
                                     f"{prior[n]:.4g}"})
        if flat:
            vary_held = {n: vary[n] and n not in flat for n in PARAMETERS}
            start = {**best, **{n: prior[n] for n in flat}}
            if any(vary_held.values()):
                result = _minimise(model, start, vary_held, opts)
            else:
                result = _minimise(model, start, {**vary_held, "GJ_Nm2": True}, opts)
                result.params["GJ_Nm2"].set(value=prior["GJ_Nm2"], vary=False)
            best = result.params.valuesdict()
        pred_fit = model.predict(best)
        pred_still = model.predict(best, predicted) if predicted else []
        r_phys = np.concatenate([[m["lift_N"] - d.lift_N for d, m in zip(fitted, pred_fit,
                                                                           strict=True)],
                                 [m["thrust_N"] - d.thrust_N for d, m in zip(fitted, pred_fit,
                                                                               strict=True)]])
        c = wing
        constants = {
            "wing_name": constant_entry(getattr(c, "name", ""), "-"),
            "semispan_m": constant_entry(c.semispan_m, "m"),
            "root_chord_m": constant_entry(c.root_chord_m, "m"),
            "tip_chord_m": constant_entry(c.tip_chord_m, "m"),
            "mass_kg": constant_entry(c.mass_kg, "kg"),
            "elastic_axis_frac": constant_entry(c.elastic_axis_frac, "-"),
            "cg_offset_frac": constant_entry(c.cg_offset_frac, "-"),
            "n_strips": constant_entry(int(opts["n_strips"]), "-"),
            "n_steps": constant_entry(int(opts["n_steps"]), "-"),
        }
        n_unconv = sum(not m["converged"] for m in pred_fit + pred_still)
        if n_unconv:
            flags.append({"parameter": None, "code": "cycle_not_converged",
                          "message": f"{n_unconv} dwell cycle(s) did not converge at the optimum"})
        if not predicted and not any(f["code"] == "still_air_only" for f in flags):
            flags.append({"parameter": None, "code": "no_still_air_check",
                          "message": "no still-air dwell to predict beside the fit"})
        d = from_lmfit("wing", FORM, result, UNITS, residual=r_phys, constants=constants,
                       extra_flags=flags,
                       extra_statistics={"n_dwells_fitted": len(fitted),
                                         "n_dwells_predicted": len(predicted),
                                         "chi2": float(np.sum(result.residual**2)),
                                         "redchi": float(result.redchi),
                                         "model_evaluations": model.nfev,
                                         "model_evaluations_coarse": 0 if cmodel is None
                                         else cmodel.nfev,
                                         "profile_cycle": {k: int(popts[k]) for k in
                                                           ("n_strips", "n_steps")},
                                         "rmse_units": "N (cycle-mean lift and thrust)"})
        d["profiles"] = profiles
        d["dwells"] = _dwell_table(fitted, pred_fit, "calibration") + _dwell_table(
            predicted, pred_still, "prediction")
        bar.update(note="refit of held parameters and predictions" if flat else "predictions")
        return d
