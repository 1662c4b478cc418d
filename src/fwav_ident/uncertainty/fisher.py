"""Local identifiability of a test design: the Fisher information of a fit's residual.

At the fitted (or a prior) point ``x``, the Jacobian ``J`` of the fit's residual (forward finite
differences, relative step) gives the Fisher information ``F = J^T J / sigma^2``, ``sigma^2`` the
residual's variance (its reduced chi-square, as lmfit scales the covariance). It is analysed in
relative parameters ``theta_j = x_j / |x_j|`` (so ``F_rel = D F D`` with ``D = diag(|x|)``): an
eigenvalue ``lambda`` of ``F_rel`` means that a relative change of the parameters along its
eigenvector by ``1/sqrt(lambda)`` raises chi-square by one. A direction whose
``1/sqrt(lambda)`` exceeds :data:`RELATIVE_SD_LIMIT` (50 %, the generic ``large_stderr``
limit) is one the logs cannot separate; it is named by its largest components.

:func:`suggest` maps what is not separable to the extra test that would separate it (a second
C-rate for the battery's rate exponent, a second supply voltage for the servo's voltage terms, a
second gear ratio for the drive line's motor terms, tunnel dwells for a wing seen in still air).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fwav_ident.uncertainty.problems import FitProblem

#: A direction whose relative standard deviation exceeds this is "not separable". [-]
RELATIVE_SD_LIMIT = 0.5
#: Relative finite-difference step of the Jacobian. [-]
REL_STEP = 1e-4
#: Components of an eigenvector named when describing a weak direction.
NAMED_COMPONENTS = 3
#: Numerical rank tolerance on the singular values of the relative Jacobian (relative to the
#: largest).
RANK_RTOL = 1e-10


@dataclass
class FisherResult:
    """The Fisher check of one form at one point.

    Attributes
    ----------
    names : list of str
        Parameters judged (the problem's ``design``).
    values : numpy.ndarray
        The point. [parameter units]
    fisher : numpy.ndarray
        ``J^T J / sigma^2`` in the parameters' own units. [1/unit_i/unit_j]
    eigenvalues : numpy.ndarray
        Of the relative Fisher matrix, increasing. [-]
    eigenvectors : numpy.ndarray
        Columns, unit norm, in relative parameters.
    rank : int
        Numerical rank of the relative Jacobian.
    condition : float
        Largest over smallest eigenvalue of the relative Fisher matrix (``inf`` when singular).
    sigma2 : float
        Residual variance used. [unit of the residual squared]
    weak : list of dict
        Directions not separable: ``relative_sd`` and ``combination`` (e.g. ``+0.71 K1 -0.70 K2``).
    relative_sd : dict
        ``{name: sqrt((F_rel^-1)_jj)}`` (pseudo-inverse; ``inf`` in a null direction).
    """

    names: list[str]
    values: np.ndarray
    fisher: np.ndarray
    eigenvalues: np.ndarray
    eigenvectors: np.ndarray
    rank: int
    condition: float
    sigma2: float
    weak: list[dict] = field(default_factory=list)
    relative_sd: dict[str, float] = field(default_factory=dict)

    @property
    def identifiable(self) -> bool:
        """True when every direction is separable (no weak direction)."""
        return not self.weak


def jacobian_blocks(problem: FitProblem, names: list[str] | None = None, *,
                    rel_step: float = REL_STEP) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """Forward-difference Jacobian of the residual of each log at the problem's point.

    The residuals of every model are concatenations over the logs, so the blocks stacked are the
    Jacobian of the joint residual (row order aside) at the same cost; the held-out check's
    linearised refits reuse them.

    Returns
    -------
    dict
        ``{run_id: (J, r0)}``: ``J`` ``(n_residuals_of_run, n_names)`` [residual unit / parameter
        unit] and the residual ``r0`` of that log at the point.
    """
    names = list(problem.design if names is None else names)
    steps = {}
    for n in names:
        x = problem.values[n]
        lo, hi = problem.bounds.get(n, (-np.inf, np.inf))
        h = rel_step * max(abs(x), 1e-12)
        steps[n] = -h if x + h > hi else h          # step inside the bounds
    out = {}
    for run in problem.run_ids:
        r0 = problem.residual(None, [run])
        cols = [(problem.residual({n: problem.values[n] + h}, [run]) - r0) / h
                for n, h in steps.items()]
        out[run] = (np.column_stack(cols) if cols else np.zeros((r0.size, 0)), r0)
    return out


def jacobian(problem: FitProblem, names: list[str] | None = None, *, rel_step: float = REL_STEP,
             blocks: dict | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Forward-difference Jacobian of the problem's joint residual at its point.

    Returns
    -------
    J : numpy.ndarray
        ``(n_residuals, n_names)``, the logs' blocks stacked. [residual unit / parameter unit]
    r0 : numpy.ndarray
        The residual at the point.
    """
    blocks = jacobian_blocks(problem, names, rel_step=rel_step) if blocks is None else blocks
    return (np.vstack([b[0] for b in blocks.values()]),
            np.concatenate([b[1] for b in blocks.values()]))


def fisher_check(problem: FitProblem, *, sigma2: float | None = None,
                 limit: float = RELATIVE_SD_LIMIT, blocks: dict | None = None) -> FisherResult:
    """Fisher information, rank, condition number and weak directions of ``problem``'s design.

    Parameters
    ----------
    problem : FitProblem
        The fit's residual at the point to judge.
    sigma2 : float, optional
        Residual variance; default the reduced chi-square at the point (residual sum of squares
        over residuals minus varied parameters).
    limit : float
        Relative standard deviation above which a direction is not separable. [-]
    blocks : dict, optional
        Per-log Jacobians from :func:`jacobian_blocks` over ``problem.design`` (computed when
        not given).
    """
    names = list(problem.design)
    J, r0 = jacobian(problem, names, blocks=blocks)
    n, p = J.shape
    if sigma2 is None:
        sigma2 = float(r0 @ r0) / max(n - len(problem.varied), 1)
    sigma2 = max(float(sigma2), 1e-300)
    x = np.array([problem.values[k] for k in names])
    scale = np.where(np.abs(x) > 0, np.abs(x), 1.0)
    Jr = J * scale[None, :]
    fisher = J.T @ J / sigma2
    f_rel = Jr.T @ Jr / sigma2
    lam, vec = np.linalg.eigh(0.5 * (f_rel + f_rel.T)) if p else (np.zeros(0), np.zeros((0, 0)))
    s = np.linalg.svd(Jr, compute_uv=False) if p else np.zeros(0)
    rank = int(np.sum(s > RANK_RTOL * s.max())) if s.size and s.max() > 0 else 0
    condition = float(lam[-1] / lam[0]) if p and lam[0] > 0 else float("inf")
    weak = []
    for k in range(p):
        rsd = 1.0 / np.sqrt(lam[k]) if lam[k] > 0 else float("inf")
        if rsd <= limit:
            continue
        v = vec[:, k] * np.sign(vec[np.argmax(np.abs(vec[:, k])), k])
        top = np.argsort(-np.abs(v))[:NAMED_COMPONENTS]
        top = [j for j in top if abs(v[j]) >= 0.1] or [int(np.argmax(np.abs(v)))]
        weak.append({"relative_sd": rsd, "parameters": [names[j] for j in top],
                     "combination": " ".join(f"{v[j]:+.2f} {names[j]}" for j in top)})
    inv = np.linalg.pinv(f_rel) if p else np.zeros((0, 0))
    null = {n for w in weak if not np.isfinite(w["relative_sd"]) for n in w["parameters"]}
    rel_sd = {k: float("inf") if k in null else float(np.sqrt(max(inv[j, j], 0.0)))
              for j, k in enumerate(names)}
    return FisherResult(names, x, fisher, lam, vec, rank, condition, sigma2, weak, rel_sd)


def suggest(problem: FitProblem, result: FisherResult) -> list[str]:
    """The extra test(s) that would separate the weak directions, in words a lab can act on."""
    codes = {f.get("code") for f in problem.flags}
    out = []
    weak = set()
    for w in result.weak:
        if len(w["parameters"]) == 1:       # one parameter alone: its term is not supported
            n = w["parameters"][0]
            out.append(f"{n} is not distinguishable from 0 with these logs (relative sd "
                       f"{w['relative_sd']:.3g}): the term it carries is not supported by them")
        else:
            weak.update(w["parameters"])
    if problem.model == "battery":
        if weak & {"K1", "K2", "c", "k"} or "single_rate" in codes:
            out.append("a discharge at a second C-rate (at least 1.5x apart from the present "
                       "one) to separate the rate terms" + (" (K2 is held: single_rate)"
                                                             if "single_rate" in codes else ""))
        if weak & {"r0", "r_ts", "tau_ts", "tau_b"} or "constant_current_only" in codes:
            out.append("a pulse-rest discharge (current steps and rests) to separate the "
                       "resistance from the slow polarisation")
        if weak & {"r_tl", "tau_tl"}:
            out.append("rests long enough to show the slow relaxation (several times tau_tl) "
                       "to identify the slow RC branch")
        if weak & {n for n in weak if n.startswith("ocv_")}:
            out.append("a low-rate (C/20) discharge or rest points along the charge to pin the "
                       "open-circuit curve")
    elif problem.model == "servo":
        if weak & {"a1", "b1", "i0_v"} or "single_voltage" in codes:
            out.append("dynamometer logs at a second supply voltage (at least 0.5 V apart) to "
                       "identify the voltage terms a1, b1")
        if weak & {"a0", "b0", "i0", "k_tau"}:
            out.append("loads from free run to stall at each voltage (the whole torque-speed line)")
    elif problem.model == "driveline":
        if weak & {"J_m", "B_m", "T_c", "J_load", "B_load"} or "not_identified" in codes:
            out.append("sweeps at a second gear ratio to separate the motor terms J_m, B_m, T_c "
                       "from the load's")
        if weak & {"C_D", "B_l", "B_load"}:
            out.append("sweeps at a second current amplitude to separate the quadratic (C_D) "
                       "from the linear damping")
    elif problem.model == "wing":
        if "still_air_only" in codes:
            out.append("tunnel dwells (airspeed > 0): still air alone leaves the torsion and "
                       "dynamic-stall terms weakly separated")
        elif weak:
            out.append("tunnel dwells at more airspeeds and stroke amplitudes")
    elif problem.model == "geartrain" and weak:
        out.append("a sweep reaching higher accelerations (faster stroke reversals)")
    if weak and not any("not distinguishable" not in o for o in out):
        out.append("more logs spanning the operating range of " + ", ".join(sorted(weak)))
    return out


def rows(problem: FitProblem, result: FisherResult) -> list[dict[str, Any]]:
    """One summary row per form and one per weak direction (for the identifiability table)."""
    base = {"model": problem.model, "group": problem.group, "form": problem.form,
            "n_logs": len(problem.run_ids), "n_parameters": len(result.names),
            "rank": result.rank, "condition": result.condition,
            "identifiable": result.identifiable,
            "parameters": " ".join(result.names),
            "suggested_test": "; ".join(suggest(problem, result)),
            "note": (f"not judged (value 0, no relative scale): {', '.join(problem.unjudged)}"
                     if problem.unjudged else "")}
    if not result.weak:
        return [{**base, "weak_combination": "", "relative_sd": None}]
    return [{**base, "weak_combination": w["combination"], "relative_sd": w["relative_sd"]}
            for w in result.weak]
