"""Parameter files in and out (docs/data-contract.md section 5, "Parameter file").

A fit hands :func:`from_lmfit` its lmfit result, the units of its parameters and the constants it
took from the sidecars; it gets back the contract's dict (parameters with value, stderr, unit,
bounds, ``vary``/``derived``; statistics; correlations; flags). :mod:`fwav_ident.pipeline.fit`
adds ``group``, ``runs``, ``provenance`` and ``comparison`` and writes it with :func:`write_param_file`.

Values are plain JSON numbers: no pickles, nothing that breaks across Python versions.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fwav_ident.atomic import FILE_MODE, write_json, write_text

if TYPE_CHECKING:  # pandas costs ~3 s to import; the workflow imports this module at parse time
    import pandas as pd

SCHEMA_VERSION = 1

#: Thresholds of the generic identifiability flags (stderr and correlation).
STDERR_FRACTION_LIMIT = 0.5
CORRELATION_LIMIT = 0.95


@dataclass
class RunData:
    """One accepted log as a fit receives it.

    Attributes
    ----------
    run_id : str
    table : pandas.DataFrame
        Canonical wide table (``time_s`` first, SI units), as the ingest stage wrote it.
    metadata : dict
        The merged sidecar as used (defaults included).
    path : str
        The raw log's path relative to the project.
    sha256 : str
        Digest of the raw log.
    """

    run_id: str
    table: pd.DataFrame
    metadata: dict[str, Any]
    path: str = ""
    sha256: str = ""
    extra: dict[str, Any] = field(default_factory=dict)


def _num(x: Any) -> float | None:
    """A JSON-safe float: ``None`` for missing or non-finite values."""
    if x is None:
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def parameter_entry(value: float, unit: str, *, stderr: float | None = None, vary: bool = True,
                    min: float | None = None, max: float | None = None,  # noqa: A002
                    derived: bool = False, description: str | None = None) -> dict[str, Any]:
    """One entry of ``parameters``; bounds that are infinite are written as ``None``."""
    entry: dict[str, Any] = {"value": _num(value), "stderr": _num(stderr), "unit": unit,
                             "vary": bool(vary), "min": _num(min), "max": _num(max)}
    if derived:
        entry["derived"] = True
        entry["vary"] = False
    if description:
        entry["description"] = description
    return entry


def constant_entry(value: Any, unit: str) -> dict[str, Any]:
    """One entry of ``constants`` (numbers kept as numbers, strings as strings)."""
    if isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool):
        value = _num(value)
    return {"value": value, "unit": unit}


def information_criteria(residual: np.ndarray, n_varys: int) -> dict[str, float | None]:
    """RMSE, AIC and BIC of a least-squares residual (lmfit's definitions, Gaussian errors)."""
    r = np.asarray(residual, dtype=float)
    r = r[np.isfinite(r)]
    n = r.size
    chisqr = float(np.sum(r**2))
    if n == 0 or chisqr <= 0:
        return {"n_points": int(n), "rmse": _num(math.sqrt(chisqr / n)) if n else None,
                "aic": None, "bic": None, "chisqr": chisqr}
    neg2loglik = n * math.log(chisqr / n)
    return {"n_points": int(n), "rmse": math.sqrt(chisqr / n), "chisqr": chisqr,
            "aic": neg2loglik + 2 * n_varys, "bic": neg2loglik + math.log(n) * n_varys}


def generic_flags(parameters: dict[str, dict], correlation: dict[str, float]) -> list[dict]:
    """Flags for a parameter at a bound, stderr above 50 % of its value, ``|correlation| > 0.95``."""
    flags: list[dict] = []
    for name, p in parameters.items():
        if not p.get("vary") or p.get("derived"):
            continue
        v, lo, hi, se = p.get("value"), p.get("min"), p.get("max"), p.get("stderr")
        if v is None:
            continue
        span = (hi - lo) if (lo is not None and hi is not None) else abs(v) or 1.0
        tol = 1e-6 * max(span, 1e-300)
        for bound, label in ((lo, "lower"), (hi, "upper")):
            if bound is not None and abs(v - bound) <= tol:
                flags.append({"parameter": name, "code": "at_bound",
                              "message": f"{name} = {v:.6g} sits at its {label} bound {bound:.6g}: "
                                         "the data do not constrain it inside the bounds"})
        if se is None:
            flags.append({"parameter": name, "code": "no_stderr",
                          "message": f"{name}: no standard error could be estimated "
                                     "(singular or ill-conditioned covariance)"})
        elif v != 0 and abs(se) > STDERR_FRACTION_LIMIT * abs(v):
            flags.append({"parameter": name, "code": "large_stderr",
                          "message": f"{name}: stderr {se:.3g} is {abs(se / v):.0%} of its value "
                                     f"{v:.6g} (limit {STDERR_FRACTION_LIMIT:.0%})"})
    for pair, c in correlation.items():
        if c is not None and abs(c) > CORRELATION_LIMIT:
            flags.append({"parameter": pair, "code": "high_correlation",
                          "message": f"correlation of {pair} is {c:+.3f} (|limit| {CORRELATION_LIMIT}): "
                                     "these parameters are not separately identifiable here"})
    return flags


def from_lmfit(model: str, form: str, result: Any, units: dict[str, str], *,
               residual: np.ndarray | None = None, constants: dict[str, dict] | None = None,
               derived: dict[str, dict] | None = None, extra_statistics: dict | None = None,
               extra_flags: list[dict] | None = None, r2: float | None = None,
               extra: dict | None = None) -> dict[str, Any]:
    """Build a parameter-file dict from an lmfit ``MinimizerResult`` or ``ModelResult``.

    Parameters
    ----------
    model : str
        ``servo``, ``geartrain``, ``battery`` or ``driveline``.
    form : str
        Model form, e.g. ``rate-kernel``.
    result : lmfit.minimizer.MinimizerResult or lmfit.model.ModelResult
        The fit. ``result.params`` must hold every parameter of the form (fixed ones with
        ``vary=False``).
    units : dict
        Unit of every parameter in ``result.params`` (and of every derived one).
    residual : array_like, optional
        The residual the statistics are computed on; defaults to ``result.residual``.
        Give it in physical units (not weighted) so RMSE means something.
    constants : dict, optional
        ``{name: constant_entry(...)}`` copied from sidecars.
    derived : dict, optional
        ``{name: parameter_entry(..., derived=True)}`` (e.g. the drive line's ``f0_Hz``).
    extra_statistics, extra_flags, r2, extra :
        Merged into ``statistics``, ``flags``, and the top level respectively.

    Returns
    -------
    dict
        The contract's parameter file without ``group``, ``runs``, ``provenance``, ``comparison``.
    """
    params = result.params
    missing = [n for n in params if n not in units]
    if missing:
        raise KeyError(f"no unit given for parameters {missing}")
    parameters: dict[str, dict] = {}
    for name, p in params.items():
        if p.expr is not None:
            parameters[name] = parameter_entry(p.value, units[name], stderr=p.stderr, vary=False,
                                               min=p.min, max=p.max, derived=True)
        else:
            parameters[name] = parameter_entry(p.value, units[name], stderr=p.stderr if p.vary else None,
                                               vary=p.vary, min=p.min, max=p.max)
    for name, entry in (derived or {}).items():
        parameters[name] = entry
    correlation: dict[str, float] = {}
    names = [n for n, p in params.items() if p.vary]
    for i, a in enumerate(names):
        corr = params[a].correl or {}
        for b in names[i + 1:]:
            c = _num(corr.get(b))
            if c is not None:
                correlation[f"{a},{b}"] = round(c, 6)
    res = np.asarray(result.residual if residual is None else residual, dtype=float)
    stats = information_criteria(res, int(getattr(result, "nvarys", len(names))))
    stats.update({"r2": _num(r2), "nfev": int(getattr(result, "nfev", 0) or 0),
                  "success": bool(getattr(result, "success", False)),
                  "message": str(getattr(result, "message", "") or "")})
    stats.update(extra_statistics or {})
    flags = generic_flags(parameters, correlation) + list(extra_flags or [])
    if not stats["success"]:
        flags.insert(0, {"parameter": None, "code": "not_converged",
                         "message": f"the fit did not converge: {stats['message']}"})
    out = {"schema_version": SCHEMA_VERSION, "model": model, "form": form, "group": None,
           "parameters": parameters, "constants": dict(constants or {}), "statistics": stats,
           "correlation": correlation, "flags": flags, "comparison": [], "runs": [],
           "provenance": {}}
    out.update(extra or {})
    return out


def failed(model: str, form: str, units: dict[str, str], reason: str, *,
           code: str = "no_data", constants: dict | None = None) -> dict[str, Any]:
    """A parameter file for a fit that could not run (no accepted logs, no usable samples).

    Every parameter is present with value ``None``; ``statistics.success`` is false, so the report
    shows it in red and downstream models refuse it.
    """
    return {"schema_version": SCHEMA_VERSION, "model": model, "form": form, "group": None,
            "parameters": {n: parameter_entry(float("nan"), u, vary=True) for n, u in units.items()},
            "constants": dict(constants or {}),
            "statistics": {"n_points": 0, "rmse": None, "r2": None, "aic": None, "bic": None,
                           "nfev": 0, "success": False, "message": reason},
            "correlation": {}, "flags": [{"parameter": None, "code": code, "message": reason}],
            "comparison": [], "runs": [], "provenance": {}}


def values(d: dict[str, Any]) -> dict[str, float]:
    """``{name: value}`` of every parameter (derived ones included), ready for ``**`` into a model."""
    return {k: v["value"] for k, v in d["parameters"].items()}


def constants(d: dict[str, Any]) -> dict[str, Any]:
    """``{name: value}`` of the file's constants."""
    return {k: v["value"] for k, v in d.get("constants", {}).items()}


#: Mode of the files the pipeline writes (kept for callers of the old name).
_FILE_MODE = FILE_MODE


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    """Write ``text`` atomically: :func:`fwav_ident.atomic.write_text` under its older name."""
    write_text(path, text)


def json_safe(obj: Any) -> Any:
    """Recursively turn numpy scalars/arrays into JSON types and non-finite floats into ``None``."""
    if isinstance(obj, dict):
        return {str(k): json_safe(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [json_safe(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return [json_safe(v) for v in obj.tolist()]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return _num(obj)
    return obj


def write_param_file(d: dict[str, Any], path: str | os.PathLike) -> None:
    """Write a parameter file atomically (the contract's key order is kept)."""
    write_json(path, d)


def load_param_file(path: str | os.PathLike, *, allow_failed: bool = False) -> dict[str, Any]:
    """Read a parameter file; refuse one whose fit did not succeed unless ``allow_failed``.

    Raises
    ------
    ValueError
        If the file's ``statistics.success`` is false and ``allow_failed`` is not set.
    """
    d = json.loads(Path(path).read_text(encoding="utf-8"))
    if not allow_failed and not d.get("statistics", {}).get("success", False):
        raise ValueError(f"{path}: the {d.get('model')} fit of group {d.get('group')!r} did not "
                         f"succeed ({d.get('statistics', {}).get('message', '')}); downstream models "
                         "refuse it (set allow_failed_fits: true in config to use it anyway)")
    return d
