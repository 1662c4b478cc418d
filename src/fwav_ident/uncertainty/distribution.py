"""The joint distribution of the fitted parameters, one independent block per sub-model.

A :class:`Block` is built from one parameter file (``results/params/<model>.json``,
``results/params/wing/<wing>.json``) by :func:`block_from_paramfile`:

- the varied parameters with a positive standard error form a multivariate normal with the
  file's values as mean and the covariance ``C_ij = r_ij s_i s_j`` rebuilt from the written
  ``stderr`` (lmfit's, scaled by the reduced chi-square as lmfit scales it) and ``correlation``
  (a pair the file does not list counts as uncorrelated);
- the correlation matrix is checked for positive semi-definiteness (:func:`check_psd`): a matrix
  whose most negative eigenvalue is within :data:`PSD_REPAIR_LIMIT` of the largest is repaired by
  clipping the negative eigenvalues to zero and rescaling to a unit diagonal (the repair is
  written to the block's notes), a worse one is rejected;
- parameters with zero variance, fixed ones (``vary: false``) and derived ones are held at their
  values (a derived parameter is recomputed by whoever evaluates a draw);
- a parameter the fit flags as poorly identified is drawn from its profile likelihood
  ``exp(-dchi2/2)`` instead, and the remaining normal parameters of the block are drawn from
  their conditional normal given it (:data:`RULES` lists which flag leads to which draw and what
  it falls back to when no profile was computed);
- a wing without an identification is a :func:`prior_block`: log-uniform over its bounds.

Blocks are independent of each other: the servo, geartrain, battery, drive line and wing are
fitted on different logs. (A wing calibrated on flight segments would not be: it writes no
parameter file, so the propagation draws it from its prior, and the flight validation's band
re-calibrates it in every servo draw, :mod:`fwav_ident.validation.flight_band`;
docs/uncertainty.md section 1.)
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fwav_ident.exceptions import FwavError

#: Most negative eigenvalue of a correlation matrix, relative to its largest, still treated as
#: round-off (the files keep correlations to 6 decimals).
PSD_ROUNDOFF = 1e-9
#: Most negative relative eigenvalue that is repaired by clipping; beyond it the block is refused.
PSD_REPAIR_LIMIT = 1e-3
#: Half-width of the quadratic fallback profile in standard errors.
FALLBACK_HALF_WIDTH = 4.0
#: Points of the fine grid a profile is interpolated on before it is sampled.
PROFILE_FINE_POINTS = 2001

#: Which draw each identifiability flag leads to (docs/uncertainty.md, "Poorly identified").
RULES: dict[str, str] = {
    "flat_profile": "profile likelihood from the fit's cost profile; without one, the prior "
                    "(log-uniform over the parameter's bounds)",
    "at_bound": "profile likelihood when one was computed; otherwise the quadratic profile of its "
                "standard error truncated at the bounds (a normal cut at the bound)",
    "high_correlation": "the first parameter of the pair from its profile likelihood when one was "
                        "computed (the other conditioned on it); otherwise both stay in the joint "
                        "normal, whose covariance carries the correlation",
    "no_stderr": "profile likelihood when one was computed; otherwise the prior (log-uniform over "
                 "the parameter's bounds, uniform when a bound is not positive)",
}


class UncertaintyError(FwavError, ValueError):
    """A parameter file cannot be turned into a distribution (non-PSD covariance, no values)."""


@dataclass
class Profile:
    """A one-parameter profile likelihood ``exp(-dchi2/2)`` on a grid.

    Attributes
    ----------
    values : numpy.ndarray
        Grid of the parameter, increasing. [parameter unit]
    delta_chi2 : numpy.ndarray
        Rise of chi^2 over its minimum at each grid value (scaled as the fit scales it). [-]
    source : str
        Where it comes from (``fit profile``, ``identifiability``, ``quadratic fallback``).
    """

    values: np.ndarray
    delta_chi2: np.ndarray
    source: str = ""

    def __post_init__(self):
        v = np.asarray(self.values, dtype=float)
        d = np.asarray(self.delta_chi2, dtype=float)
        ok = np.isfinite(v) & np.isfinite(d)
        v, d = v[ok], d[ok]
        order = np.argsort(v)
        v, d = v[order], d[order]
        keep = np.concatenate([[True], np.diff(v) > 0])
        self.values, self.delta_chi2 = v[keep], d[keep]
        if self.values.size < 2:
            raise UncertaintyError(f"a profile needs two distinct finite grid values, got "
                                   f"{self.values.size} ({self.source})")

    def inverse_cdf(self, u: np.ndarray) -> np.ndarray:
        """Quantiles of the density proportional to ``exp(-dchi2/2)`` (linear in dchi2 between
        grid points, zero outside the grid) at probabilities ``u``."""
        xs = np.linspace(self.values[0], self.values[-1], PROFILE_FINE_POINTS)
        d = np.interp(xs, self.values, self.delta_chi2)
        w = np.exp(-0.5 * (d - d.min()))
        cdf = np.concatenate([[0.0], np.cumsum(0.5 * (w[1:] + w[:-1]) * np.diff(xs))])
        return np.interp(np.asarray(u, dtype=float), cdf / cdf[-1], xs)

    def moments(self) -> tuple[float, float]:
        """Mean and standard deviation of the profile density. [parameter unit]"""
        xs = np.linspace(self.values[0], self.values[-1], PROFILE_FINE_POINTS)
        d = np.interp(xs, self.values, self.delta_chi2)
        w = np.exp(-0.5 * (d - d.min()))
        m = np.trapezoid(w * xs, xs) / np.trapezoid(w, xs)
        var = np.trapezoid(w * (xs - m) ** 2, xs) / np.trapezoid(w, xs)
        return float(m), float(np.sqrt(var))


@dataclass
class Prior:
    """Uniform (``log=False``) or log-uniform prior over ``[low, high]``. [parameter unit]"""

    low: float
    high: float
    log: bool = True

    def __post_init__(self):
        if not (np.isfinite(self.low) and np.isfinite(self.high) and self.high > self.low):
            raise UncertaintyError(f"a prior needs finite bounds low < high, got "
                                   f"[{self.low}, {self.high}]")
        if self.low <= 0:
            self.log = False

    def inverse_cdf(self, u: np.ndarray) -> np.ndarray:
        u = np.asarray(u, dtype=float)
        if self.log:
            return self.low * (self.high / self.low) ** u
        return self.low + (self.high - self.low) * u


@dataclass
class Block:
    """The distribution of one sub-model's parameters (independent of the other blocks).

    Attributes
    ----------
    key : str
        ``<model>`` or ``wing/<wing>``.
    model, group, form : str
    values : dict
        Every parameter of the file (fixed and derived included): what a draw starts from.
    normal : list of str
        Names drawn from the (conditional) multivariate normal.
    mean, cov : numpy.ndarray
        Mean and covariance over ``normal + list(profiles)`` in that order.
    profiles : dict
        ``{name: Profile}`` of the parameters drawn from their profile likelihood.
    priors : dict
        ``{name: Prior}`` of the parameters drawn from a prior.
    held : list of str
        Varied parameters held at their value (zero variance).
    bounds : dict
        ``{name: (min, max)}``; normal draws outside them are clipped to them.
    notes : list of str
        What was decided and why (PSD repair, fallbacks, held parameters).
    """

    key: str
    model: str
    group: str
    form: str
    values: dict[str, float]
    normal: list[str] = field(default_factory=list)
    mean: np.ndarray = field(default_factory=lambda: np.zeros(0))
    cov: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    profiles: dict[str, Profile] = field(default_factory=dict)
    priors: dict[str, Prior] = field(default_factory=dict)
    held: list[str] = field(default_factory=list)
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def drawn(self) -> list[str]:
        """Names that vary between draws, in the order of the unit-cube dimensions."""
        return self.normal + list(self.profiles) + list(self.priors)

    def method_of(self, name: str) -> str:
        """``normal``, ``profile``, ``prior``, ``held`` or ``fixed``."""
        if name in self.normal:
            return "normal"
        if name in self.profiles:
            return "profile"
        if name in self.priors:
            return "prior"
        return "held" if name in self.held else "fixed"

    def transform(self, u: np.ndarray) -> np.ndarray:
        """Map points of the unit cube ``(n, len(drawn))`` to parameter values, same shape."""
        from scipy.stats import norm

        u = np.clip(np.atleast_2d(np.asarray(u, dtype=float)), 1e-12, 1 - 1e-12)
        n_n, n_p = len(self.normal), len(self.profiles)
        out = np.empty_like(u)
        x_p = np.column_stack([p.inverse_cdf(u[:, n_n + j])
                               for j, p in enumerate(self.profiles.values())]) if n_p else \
            np.zeros((u.shape[0], 0))
        out[:, n_n:n_n + n_p] = x_p
        for j, pr in enumerate(self.priors.values()):
            out[:, n_n + n_p + j] = pr.inverse_cdf(u[:, n_n + n_p + j])
        if n_n:
            mu_n, mu_p = self.mean[:n_n], self.mean[n_n:]
            s_nn, s_np, s_pp = self.cov[:n_n, :n_n], self.cov[:n_n, n_n:], self.cov[n_n:, n_n:]
            if n_p:
                gain = s_np @ np.linalg.pinv(s_pp)
                cond_mean = mu_n[None, :] + (x_p - mu_p[None, :]) @ gain.T
                cond_cov = s_nn - gain @ s_np.T
            else:
                cond_mean, cond_cov = np.broadcast_to(mu_n, (u.shape[0], n_n)), s_nn
            out[:, :n_n] = cond_mean + norm.ppf(u[:, :n_n]) @ psd_sqrt(cond_cov).T
            for j, name in enumerate(self.normal):
                lo, hi = self.bounds.get(name, (-np.inf, np.inf))
                out[:, j] = np.clip(out[:, j], lo, hi)
        return out


def psd_sqrt(cov: np.ndarray) -> np.ndarray:
    """A matrix ``L`` with ``L @ L.T == cov`` for a PSD ``cov`` (eigen-decomposition, so zero
    eigenvalues are allowed; tiny negative round-off is clipped)."""
    cov = 0.5 * (cov + cov.T)
    lam, vec = np.linalg.eigh(cov)
    return vec * np.sqrt(np.clip(lam, 0.0, None))[None, :]


def check_psd(corr: np.ndarray, names: list[str], where: str = "") -> tuple[np.ndarray, str | None]:
    """Check that a correlation matrix is positive semi-definite; repair it or refuse it.

    Parameters
    ----------
    corr : numpy.ndarray
        Symmetric correlation matrix (unit diagonal). [-]
    names : list of str
        Parameter names of its rows (for the messages).
    where : str
        The parameter file, for the messages.

    Returns
    -------
    corr : numpy.ndarray
        The matrix itself, or its repair: eigenvalues below zero clipped to zero, then rescaled to
        a unit diagonal.
    note : str or None
        What was repaired, or ``None``.

    Raises
    ------
    UncertaintyError
        If the matrix is not symmetric, or its most negative eigenvalue is below
        ``-PSD_REPAIR_LIMIT`` times its largest.
    """
    corr = np.asarray(corr, dtype=float)
    if corr.size == 0:
        return corr, None
    if not np.allclose(corr, corr.T, atol=1e-9):
        raise UncertaintyError(f"{where}: the correlation matrix of {names} is not symmetric")
    lam, vec = np.linalg.eigh(corr)
    rel = lam[0] / max(lam[-1], 1e-300)
    if rel >= -PSD_ROUNDOFF:
        return corr, None
    if rel < -PSD_REPAIR_LIMIT:
        raise UncertaintyError(
            f"{where}: the correlation matrix of {names} is not positive semi-definite (smallest "
            f"eigenvalue {lam[0]:.3g}, {rel:.2e} of the largest, beyond the repair limit "
            f"{PSD_REPAIR_LIMIT:g}); the fit's covariance cannot be used")
    fixed = (vec * np.clip(lam, 0.0, None)[None, :]) @ vec.T
    d = np.sqrt(np.clip(np.diag(fixed), 1e-300, None))
    fixed = fixed / np.outer(d, d)
    return fixed, (f"correlation matrix of {', '.join(names)} repaired: smallest eigenvalue "
                   f"{lam[0]:.3g} ({rel:.1e} of the largest) clipped to 0, rescaled to a unit "
                   "diagonal")


def _flagged(d: dict[str, Any]) -> dict[str, list[str]]:
    """``{parameter: [codes]}`` of the identifiability flags of a parameter file."""
    out: dict[str, list[str]] = {}
    for f in d.get("flags") or []:
        code, par = f.get("code"), f.get("parameter")
        if code not in RULES or not par:
            continue
        names = str(par).split(",")
        if code == "high_correlation":
            names = names[:1]
            out.setdefault(names[0], []).append(code)
            continue
        for n in names:
            out.setdefault(n.strip(), []).append(code)
    return out


def _profile_from(entry: dict[str, Any], source: str) -> Profile:
    dchi = entry.get("delta_chi2_scaled", entry.get("delta_chi2"))
    return Profile(np.asarray(entry["values"], float), np.asarray(dchi, float), source)


def block_from_paramfile(d: dict[str, Any], *, key: str | None = None,
                         profiles: dict[str, dict] | None = None, where: str = "") -> Block:
    """The distribution of one parameter file's parameters.

    Parameters
    ----------
    d : dict
        A parameter file (docs/data-contract.md section 5) whose fit succeeded.
    key : str, optional
        Block key; default the file's model (``wing/<group>`` for a wing).
    profiles : dict, optional
        ``{name: {"values": [...], "delta_chi2_scaled": [...]}}`` computed elsewhere (the
        identifiability check); the file's own ``profiles`` are used first.
    where : str
        The file's path, for messages.

    Returns
    -------
    Block

    Raises
    ------
    UncertaintyError
        If the fit did not succeed, a varied parameter has no value, or the covariance is not PSD.
    """
    model, group, form = d.get("model", ""), str(d.get("group", "")), d.get("form", "")
    key = key or (f"wing/{group}" if model == "wing" else model)
    where = where or key
    if not (d.get("statistics") or {}).get("success", False):
        raise UncertaintyError(f"{where}: the {model} fit did not succeed; it has no distribution")
    params = d["parameters"]
    values = {n: (float("nan") if p.get("value") is None else float(p["value"]))
              for n, p in params.items()}
    bounds = {n: (-np.inf if p.get("min") is None else float(p["min"]),
                  np.inf if p.get("max") is None else float(p["max"])) for n, p in params.items()}
    block = Block(key, model, group, form, values, bounds=bounds)
    known = {**(profiles or {}), **(d.get("profiles") or {})}
    flagged = _flagged(d)
    candidates = [n for n, p in params.items() if not p.get("derived")
                  and (p.get("vary") or "flat_profile" in flagged.get(n, []))]
    for n in candidates:
        if not np.isfinite(values[n]):
            raise UncertaintyError(f"{where}: parameter {n} has no value")
    gaussian, prof_names = [], []
    for n in candidates:
        codes = flagged.get(n, [])
        se = params[n].get("stderr")
        if codes and n in known:
            block.profiles[n] = _profile_from(known[n], f"profile ({', '.join(codes)})")
            prof_names.append(n)
            block.notes.append(f"{n}: drawn from its profile likelihood ({', '.join(codes)})")
        elif "flat_profile" in codes or se is None or not np.isfinite(se):
            lo, hi = bounds[n]
            block.priors[n] = Prior(lo, hi)
            kind = "log-uniform" if block.priors[n].log else "uniform"
            why = "flat_profile" if "flat_profile" in codes else "no standard error"
            block.notes.append(f"{n}: {why} and no profile: drawn from a {kind} prior over its "
                               f"bounds [{lo:.4g}, {hi:.4g}]")
        elif se == 0:
            block.held.append(n)
            block.notes.append(f"{n}: zero variance, held at {values[n]:.6g}")
        elif "at_bound" in codes:
            lo, hi = bounds[n]
            grid = np.linspace(max(values[n] - FALLBACK_HALF_WIDTH * se, lo),
                               min(values[n] + FALLBACK_HALF_WIDTH * se, hi), 41)
            block.profiles[n] = Profile(grid, ((grid - values[n]) / se) ** 2, "quadratic fallback")
            prof_names.append(n)
            block.notes.append(f"{n}: at_bound, no profile computed: normal of its stderr "
                               f"{se:.3g} truncated at the bounds [{lo:.4g}, {hi:.4g}]")
        else:
            gaussian.append(n)
            if "high_correlation" in codes:
                block.notes.append(f"{n}: high_correlation and no profile: kept in the joint "
                                   "normal, whose covariance carries the correlation")
    block.normal = gaussian
    order = gaussian + prof_names
    if order:
        corr = np.eye(len(order))
        table = d.get("correlation") or {}
        for i, a in enumerate(order):
            for j in range(i + 1, len(order)):
                b = order[j]
                c = table.get(f"{a},{b}", table.get(f"{b},{a}"))
                if c is not None:
                    corr[i, j] = corr[j, i] = float(c)
        corr, note = check_psd(corr, order, where)
        if note:
            block.notes.append(note)
        se = np.array([float(params[n]["stderr"]) if params[n].get("stderr") else
                       block.profiles[n].moments()[1] for n in order])
        block.cov = corr * np.outer(se, se)
        block.mean = np.array([values[n] for n in order])
    return block


def prior_block(key: str, model: str, group: str, form: str, values: dict[str, float],
                bounds: dict[str, tuple[float, float]], note: str) -> Block:
    """A block whose parameters are all drawn from log-uniform priors over ``bounds``.

    For a sub-model without identification (a wing without bench logs): its band is then as
    wide as the bounds allow, not falsely narrow.
    """
    block = Block(key, model, group, form, dict(values), bounds=dict(bounds), notes=[note])
    for n, (lo, hi) in bounds.items():
        block.priors[n] = Prior(float(lo), float(hi))
    return block


def summary_rows(blocks: list[Block]) -> list[dict[str, Any]]:
    """One row per parameter: block, how it is drawn, its value, stderr and the profile source."""
    rows = []
    for b in blocks:
        sd = np.sqrt(np.clip(np.diag(b.cov), 0, None)) if b.cov.size else np.zeros(0)
        index = {n: i for i, n in enumerate(b.normal + list(b.profiles))}
        for n in b.values:
            method = b.method_of(n)
            if method == "fixed":
                continue
            rows.append({"block": b.key, "group": b.group, "form": b.form, "parameter": n,
                         "method": method, "value": b.values[n],
                         "sd": float(sd[index[n]]) if n in index else None,
                         "detail": (b.profiles[n].source if n in b.profiles else
                                    (f"[{b.priors[n].low:.4g}, {b.priors[n].high:.4g}]"
                                     if n in b.priors else ""))})
    return rows
