"""Views of parameter files (docs/data-contract.md section 5) for the report's sub-model sections.

Fitted values are shown with ±1σ and units; the true values of synthetic logs (their sidecars'
``synthetic.truth``) beside them. A fit with ``success: false`` is marked ``failed`` (red).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from fwav_ident.report.context import fmt, fmt_pm, read_json, truth_of, unit_header


def _kind(entry: dict) -> str:
    if entry.get("derived"):
        return "derived"
    return "fitted" if entry.get("vary", True) else "fixed"


def _bounds(entry: dict) -> str:
    lo, hi = entry.get("min"), entry.get("max")
    if lo is None and hi is None:
        return "–"
    return f"{fmt(lo) if lo is not None else '−∞'} … {fmt(hi) if hi is not None else '∞'}"


def _versus_truth(value: Any, stderr: Any, true: Any) -> tuple[str, str]:
    """Relative deviation from the truth and its size in standard errors (comparison, not physics)."""
    if not isinstance(true, (int, float)) or not isinstance(value, (int, float)):
        return "–", "–"
    rel = f"{100.0 * (value - true) / true:+.2f} %" if true != 0 else "–"
    if isinstance(stderr, (int, float)) and stderr and math.isfinite(stderr):
        return rel, f"{(value - true) / stderr:+.1f}"
    return rel, "–"


def parameter_rows(d: dict, truth: dict[str, Any]) -> list[dict]:
    rows = []
    for name, e in (d.get("parameters") or {}).items():
        true = truth.get(name)
        rel, nsig = _versus_truth(e.get("value"), e.get("stderr"), true)
        rows.append({"name": name, "value": fmt_pm(e.get("value"), e.get("stderr")),
                     "unit": e.get("unit", ""), "kind": _kind(e), "bounds": _bounds(e),
                     "true": fmt(true) if true is not None else "–", "deviation": rel, "n_sigma": nsig})
    return rows


def statistics_rows(d: dict) -> list[tuple[str, str]]:
    """Scalar fit statistics, the usual ones first."""
    stats = d.get("statistics") or {}
    order = ("success", "n_points", "rmse", "r2", "aic", "bic", "nfev", "message")
    keys = [k for k in order if k in stats] + [k for k in stats if k not in order]
    return [(k, fmt(stats[k])) for k in keys if not isinstance(stats[k], (dict, list))]


def statistics_tables(d: dict) -> list[dict]:
    """Nested statistics such as ``per_run`` (``{run: {metric: value}}``) as tables."""
    out = []
    for key, value in (d.get("statistics") or {}).items():
        if not isinstance(value, dict) or not all(isinstance(v, dict) for v in value.values()) or not value:
            continue
        columns = list(dict.fromkeys(c for v in value.values() for c in v))
        out.append({"title": key.replace("_", " "), "headers": [unit_header(c) for c in columns],
                    "rows": [(name, [fmt(v.get(c)) for c in columns]) for name, v in value.items()]})
    return out


def summary_statistics(d: dict) -> dict[str, str]:
    """The few statistics every group summary shows."""
    stats = d.get("statistics") or {}
    return {k: fmt(stats.get(k)) for k in ("n_points", "rmse", "r2", "aic", "bic")}


def param_view(path: str | Path, qc: dict[str, dict], *,
               selected_groups: dict[str, tuple[str, str]] | None = None) -> dict | None:
    """Everything the template shows about one parameter file.

    Parameters
    ----------
    path : path
        ``results/params/<model>/<group>[.<form>].json``.
    qc : dict
        QC records by run id (for the synthetic truth of the group's logs).
    selected_groups : dict, optional
        ``{model: (group, form)}`` of ``results/params/<model>.json`` (marked "used downstream").
    """
    d = read_json(path)
    if d is None:
        return None
    model = d.get("model", Path(path).parent.name)
    runs = list(d.get("runs") or [])
    truth, truth_runs = truth_of(model, runs, qc)
    stats = d.get("statistics") or {}
    corr = sorted((d.get("correlation") or {}).items(), key=lambda kv: -abs(kv[1] or 0))
    return {
        "path": str(path),
        "model": model,
        "group": d.get("group", Path(path).stem.split(".")[0]),
        "form": d.get("form", ""),
        "success": bool(stats.get("success", False)),
        "selected": (selected_groups or {}).get(model) == (d.get("group"), d.get("form")),
        "parameters": parameter_rows(d, truth),
        "has_truth": bool(truth),
        "truth_runs": truth_runs,
        "constants": [(k, fmt(v.get("value") if isinstance(v, dict) else v),
                       v.get("unit", "") if isinstance(v, dict) else "")
                      for k, v in (d.get("constants") or {}).items()],
        "statistics": statistics_rows(d),
        "statistics_tables": statistics_tables(d),
        "summary": summary_statistics(d),
        "correlation": [(k, fmt(v, 3)) for k, v in corr[:10]],
        "flags": d.get("flags") or [],
        "comparison": [{"form": c.get("form"), "aic": fmt(c.get("aic")), "bic": fmt(c.get("bic")),
                        "path": c.get("path", "")} for c in (d.get("comparison") or [])],
        "own_aic": fmt(stats.get("aic")), "own_bic": fmt(stats.get("bic")),
        "runs": runs,
        "sources": (d.get("provenance") or {}).get("sources") or [],
        "figures": [],
        "basis": d.get("basis"),
        "basis_text": basis_text(d),
    }


def basis_text(d: dict) -> str:
    """One line on where a wing file's values come from, for a file with a ``basis`` (a
    flight calibration, :mod:`fwav_ident.pipeline.flight_wing`); empty for a bench fit."""
    if d.get("basis") != "flight_calibrated":
        return ""
    cal = d.get("calibration") or {}
    if cal.get("failed") or not (d.get("statistics") or {}).get("success", False):
        return ("flight_calibrated wing file that failed: the vehicle model and the flight "
                f"validation keep the config values (wing_not_identified): {cal.get('failed', '')}")
    logs = sorted({str(s.get("run_id")) for s in cal.get("segments", [])})
    how = "jointly" if cal.get("combine") == "joint" else str(cal.get("combine", ""))
    return (f"flight_calibrated: no wing-bench logs; GJ_Nm2 calibrated {how} "
            f"on {len(cal.get('segments', []))} cruise segment(s) of the flight logs "
            f"{', '.join(logs)} (lift from climb and weight, pack current), which are left out of "
            "their flight validation; gk_k2 and EI_Nm2 at config")


def run_fit_row(path: str | Path) -> dict | None:
    """One line per single-log fit (``results/params/<model>/runs/<run_id>.json``)."""
    d = read_json(path)
    if d is None:
        return None
    stats = d.get("statistics") or {}
    params = ", ".join(f"{k} = {fmt_pm(v.get('value'), v.get('stderr'))} {v.get('unit', '')}".strip()
                       for k, v in (d.get("parameters") or {}).items() if v.get("vary", True))
    return {"run": (d.get("runs") or [Path(path).stem])[0], "model": d.get("model", Path(path).parents[1].name),
            "form": d.get("form", ""), "success": bool(stats.get("success", False)),
            "rmse": fmt(stats.get("rmse")), "r2": fmt(stats.get("r2")), "parameters": params,
            "path": str(path)}
