"""Leave-one-log-out predictive checks of a joint fit (docs/uncertainty.md, "Held-out logs").

For a group with two or more logs, each log is left out in turn: the fit's own residual over the
other logs is minimised again, starting from the group's joint optimum (warm start) with a capped
number of evaluations (``uncertainty.heldout.max_nfev``, scipy's count: residual evaluations
without those of the finite-difference Jacobian), and the left-out log is predicted with the
refitted parameters. The prediction error of a log it was not fitted on is what a lab should
expect on a new log; the error of the joint fit on the same log (in-sample) is written beside it.

The refit uses scipy's trust-region least squares with the fit's bounds, like the fits; a refit
that stops at the cap is marked ``converged = False`` and its prediction is still reported (it
started from a point that fits every log, so it is a conservative stand-in for the optimum).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from fwav_ident.uncertainty.problems import FitProblem

#: Default cap of the refits (scipy's ``max_nfev``).
DEFAULT_MAX_NFEV = 6


def refit(problem: FitProblem, run_ids: list[str], *, max_nfev: int = DEFAULT_MAX_NFEV,
          x_scale: Any = "jac") -> tuple[dict[str, float], dict[str, Any]]:
    """Minimise the problem's residual over ``run_ids`` from its point; returns values, facts.

    Only the fit's varied parameters move; the others stay at the point.
    """
    from scipy.optimize import least_squares

    names = list(problem.varied)
    x0 = np.array([problem.values[n] for n in names], dtype=float)
    lo = np.array([problem.bounds.get(n, (-np.inf, np.inf))[0] for n in names])
    hi = np.array([problem.bounds.get(n, (-np.inf, np.inf))[1] for n in names])
    span = np.where(np.isfinite(hi - lo), hi - lo, np.abs(x0) + 1.0)
    x0 = np.clip(x0, lo + 1e-12 * span, hi - 1e-12 * span)   # strictly inside for trf

    def fun(x):
        return problem.residual(dict(zip(names, x, strict=True)), run_ids)

    r0 = fun(x0)
    res = least_squares(fun, x0, bounds=(lo, hi), method="trf", x_scale=x_scale,
                        max_nfev=int(max_nfev))
    x = res.x if float(res.fun @ res.fun) <= float(r0 @ r0) else x0
    facts = {"method": "trust-region", "nfev": int(res.nfev), "njev": int(res.njev or 0),
             "evaluations": int(res.nfev + (res.njev or 0) * len(names)),
             "converged": bool(res.status > 0), "cost_start": float(r0 @ r0),
             "cost_end": float(min(res.fun @ res.fun, r0 @ r0))}
    return {**problem.values, **dict(zip(names, x, strict=True))}, facts


def linearised_refit(problem: FitProblem, run_ids: list[str], blocks: dict,
                     ) -> tuple[dict[str, float], dict[str, Any]]:
    """One Gauss-Newton step from the point over ``run_ids``, from per-log Jacobians.

    ``blocks`` come from :func:`fwav_ident.uncertainty.fisher.jacobian_blocks` over
    ``problem.design``; only the varied parameters move, clipped to their bounds. No residual is
    evaluated: the refit costs nothing beyond the Fisher check's Jacobian.
    """
    moving = [n for n in problem.varied if n in problem.design]
    cols = [problem.design.index(n) for n in moving]
    J = np.vstack([blocks[i][0][:, cols] for i in run_ids])
    r = np.concatenate([blocks[i][1] for i in run_ids])
    x0 = np.array([problem.values[n] for n in moving])
    scale = np.where(np.abs(x0) > 0, np.abs(x0), 1.0)
    step, *_ = np.linalg.lstsq(J * scale[None, :], -r, rcond=None)
    values = dict(problem.values)
    for n, x, s, c in zip(moving, x0, step, scale, strict=True):
        lo, hi = problem.bounds.get(n, (-np.inf, np.inf))
        values[n] = float(np.clip(x + s * c, lo, hi))
    return values, {"converged": False, "evaluations": 0, "method": "gauss-newton"}


def leave_one_out(problem: FitProblem, *, max_nfev: int = DEFAULT_MAX_NFEV,
                  statistics: dict[str, Any] | None = None,
                  blocks: dict | None = None) -> list[dict[str, Any]]:
    """One row per left-out log: held-out and in-sample errors, refit facts.

    Parameters
    ----------
    problem : FitProblem
        The group's joint fit (point = the group's parameter file).
    max_nfev : int
        Cap of each refit.
    statistics : dict, optional
        The joint fit's ``statistics`` (its AIC/BIC go into every row).
    blocks : dict, optional
        Per-log Jacobians at the point (:func:`fwav_ident.uncertainty.fisher.jacobian_blocks`):
        when given, each refit is one linearised Gauss-Newton step (:func:`linearised_refit`,
        for the costly wing fits) instead of a capped trust-region refit.

    Returns
    -------
    list of dict
        Empty when the group has fewer than two logs. Columns ``model, group, form, left_out,
        n_fit_logs, unit, rmse_heldout, rmse_joint`` and, per metric ``m`` of the model,
        ``m_heldout`` and ``m_joint``; ``converged, evaluations, aic, bic``.
    """
    ids = list(problem.run_ids)
    if len(ids) < 2:
        return []
    stats = statistics or {}
    rows = []
    for left in ids:
        keep = [i for i in ids if i != left]
        if blocks is None:
            values, facts = refit(problem, keep, max_nfev=max_nfev)
        else:
            values, facts = linearised_refit(problem, keep, blocks)
        held = problem.metrics_fn(values, left)
        joint = problem.metrics_fn(problem.values, left)
        row = {"model": problem.model, "group": problem.group, "form": problem.form,
               "left_out": left, "n_fit_logs": len(keep), "unit": problem.unit,
               "rmse_heldout": held.get("rmse"), "rmse_joint": joint.get("rmse"),
               "n_points": held.get("n_points")}
        for k in held:
            if k in ("rmse", "n_points"):
                continue
            if k.endswith("_measured_s"):          # a property of the log, not of the fit
                row[k] = held[k]
                continue
            row[f"{k}_heldout"] = held[k]
            row[f"{k}_joint"] = joint.get(k)
        row.update({"refit": facts.get("method", "trust-region"),
                    "converged": facts["converged"], "evaluations": facts["evaluations"],
                    "aic": stats.get("aic"), "bic": stats.get("bic")})
        shifts = {n: values[n] / problem.values[n] - 1.0 for n in problem.varied
                  if problem.values[n] != 0}
        if shifts:
            n_max = max(shifts, key=lambda n: abs(shifts[n]))
            row["largest_shift"] = f"{n_max} {shifts[n_max]:+.1%}"
        rows.append(row)
    return rows


def form_summary(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per (model, group, form): mean held-out and in-sample RMSE, AIC, BIC, worst cutoff error."""
    out: dict[tuple, dict[str, Any]] = {}
    for r in rows:
        key = (r["model"], r["group"], r["form"])
        s = out.setdefault(key, {"model": key[0], "group": key[1], "form": key[2],
                                 "unit": r["unit"], "n_logs": 0, "_h": [], "_j": [], "_dt": [],
                                 "aic": r.get("aic"), "bic": r.get("bic")})
        s["n_logs"] += 1
        s["_h"].append(r["rmse_heldout"])
        s["_j"].append(r["rmse_joint"])
        dt = r.get("dt_100pct_s_heldout")
        if dt is not None and np.isfinite(dt):
            s["_dt"].append(abs(dt))
    result = []
    for s in out.values():
        h = np.array([x for x in s.pop("_h") if x is not None], float)
        j = np.array([x for x in s.pop("_j") if x is not None], float)
        dt = s.pop("_dt")
        s["rmse_heldout_mean"] = float(np.nanmean(h)) if h.size else None
        s["rmse_joint_mean"] = float(np.nanmean(j)) if j.size else None
        s["cutoff_error_max_s"] = float(max(dt)) if dt else None
        result.append(s)
    return result
