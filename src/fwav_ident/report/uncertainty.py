"""Context of the report's "Uncertainty and identifiability" section (template
``_uncertainty.html.j2``): the Fisher table, the form comparison with held-out errors, the
held-out errors per log and how each selected parameter is drawn. Reads results files only.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from fwav_ident.report.context import fmt

#: Why the downstream models use the default form of each model (docs/model-forms.md).
DEFAULT_FORM_REASON = {
    "battery": "rate-kernel is the form the vehicle and mission models implement "
               "[Roberts2019, eq. 30]; kibam and two-rc are fitted beside it for comparison only",
    "servo": "linear-bandwidth is the servo form the coupled model implements "
             "(docs/model-forms.md section 1); linear-bandwidth-i0v is a comparison form",
    "driveline": "quadratic-damping is the drive-line form of [ISMA2018, eq. 1] the drive-line "
                 "analyses use; quadratic-damping-motor is the comparison form with motor-side "
                 "losses (the only one that can describe a change of gear ratio)",
}
DEFAULT_FORMS = {"battery": "rate-kernel", "servo": "linear-bandwidth",
                 "driveline": "quadratic-damping", "geartrain": "quadratic-acceleration",
                 "wing": "torsion-gk"}

#: Parameters at a bound whose bound the project justifies (docs/uncertainty.md).
BOUND_NOTES = {
    ("battery", "tau_b"): "tau_b at its 2000 s upper bound: the logs (constant current, no "
                          "rests) prefer a polarisation at least that slow, more than half of a "
                          "1 C discharge; a term that slow is no longer a polarisation but a "
                          "reshaping of the open-circuit curve (it trades with K1, which trades "
                          "with ocv_c0: both correlations are flagged), so the bound is kept, "
                          "tau_b is drawn from the feasible side only, and rests after a load "
                          "step (a pulse-rest log) would show its time constant directly",
}


def _read_csv(path: str | Path) -> list[dict[str, str]]:
    if not Path(path).is_file():
        return []
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))


def _num(x: Any) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _is_true(x: Any) -> bool:
    return str(x).strip().lower() in ("true", "1", "yes")


def _fisher_rows(path: str | None) -> list[dict]:
    out = []
    for r in _read_csv(path) if path else []:
        out.append({"model": r["model"], "group": r["group"], "form": r["form"],
                    "n_logs": r.get("n_logs", ""), "rank": r.get("rank", ""),
                    "n_parameters": r.get("n_parameters", ""),
                    "condition": fmt(_num(r.get("condition")), 3),
                    "identifiable": _is_true(r.get("identifiable")),
                    "weak": r.get("weak_combination", ""),
                    "relative_sd": fmt(_num(r.get("relative_sd")), 2),
                    "suggested": r.get("suggested_test", ""), "note": r.get("note", "")})
    return out


def fisher_by_fit(paths: list[str]) -> dict[tuple[str, str, str], dict]:
    """The Fisher-check row of every fit, ``{(model, group, form): row}``, from
    ``results/validation/identifiability.csv``: what the report shows beside each fit."""
    out = {}
    for p in paths:
        if Path(p).is_file():
            for r in _fisher_rows(p):
                out[(r["model"], str(r["group"]), r["form"])] = r
    return out


def flight_band_cells(band: dict) -> dict:
    """Band and inside/outside cells of lift and current (docs/flight-validation.md)."""
    out = {}
    for key, q in (("lift", "lift"), ("cur", "current")):
        b = band.get(q) or {}
        ok = b.get("inside_band")
        out[f"{key}_band"] = (f"{fmt(b['band_lo'])} – {fmt(b['band_hi'])}"
                              if b.get("n") else "–")
        out[f"{key}_in"] = "–" if ok is None else ("inside" if ok else "outside")
    return out


def flight_band_text(band: dict | None, rows: list[dict]) -> str:
    """One sentence on the predicted band: draws, level, what is drawn, how many inside."""
    if not band:
        return "No predicted band (flight.validation.band off, or written before bands)."
    if band.get("failed"):
        return band["failed"]
    cells = [r[k] for r in rows for k in ("lift_in", "cur_in") if r.get(k) != "–"]
    drawn = ", ".join(band["drawn_blocks"]) or "no block"
    return (f"Predicted {100 * band['level']:.0f} % band: {band['draws']} seeded draws "
            f"({band['method']}, seed {band['seed']}) of {drawn} through the coupled model at "
            f"each prediction segment's measured conditions ({band['n_failed']} failed); "
            f"{cells.count('inside')} of {len(cells)} measured lift and current values lie inside "
            "their band. The band carries the identified parameters' uncertainty only, not the "
            "measurement's nor the model's discretisation.")


def _comparison(heldout: list[dict], selected: dict[str, str]) -> tuple[list[dict], list[str]]:
    """Per form: AIC, BIC, mean held-out vs in-sample RMSE; and one sentence per group."""
    groups: dict[tuple, dict] = {}
    for r in heldout:
        if not r.get("form"):
            continue
        key = (r["model"], r["group"], r["form"])
        g = groups.setdefault(key, {"h": [], "j": [], "dt": [], "aic": _num(r.get("aic")),
                                    "bic": _num(r.get("bic")), "unit": r.get("unit", "")})
        for k, src in (("h", "rmse_heldout"), ("j", "rmse_joint"), ("dt", "dt_100pct_s_heldout")):
            v = _num(r.get(src))
            if v is not None:
                g[k].append(abs(v) if k == "dt" else v)
    rows, why = [], []
    by_group: dict[tuple, list] = {}
    for (model, group, form), g in groups.items():
        h = sum(g["h"]) / len(g["h"]) if g["h"] else None
        j = sum(g["j"]) / len(g["j"]) if g["j"] else None
        used = form == DEFAULT_FORMS.get(model) and selected.get(model) == group
        row = {"model": model, "group": group, "form": form, "aic": fmt(g["aic"], 6),
               "bic": fmt(g["bic"], 6), "rmse_heldout": fmt(h, 3), "rmse_joint": fmt(j, 3),
               "unit": g["unit"], "cutoff_error_s": fmt(max(g["dt"]) if g["dt"] else None, 3),
               "used": used, "_h": h, "_aic": g["aic"]}
        rows.append(row)
        by_group.setdefault((model, group), []).append(row)
    for (model, group), forms in by_group.items():
        if len(forms) < 2:
            continue
        best_h = min((f for f in forms if f["_h"] is not None), key=lambda f: f["_h"],
                     default=None)
        best_a = min((f for f in forms if f["_aic"] is not None), key=lambda f: f["_aic"],
                     default=None)
        default = DEFAULT_FORMS.get(model)

        def ties(best, key, rel, forms=forms):
            return [f["form"] for f in forms if best and f[key] is not None
                    and abs(f[key] - best[key]) <= rel * max(abs(best[key]), 1e-300)]

        tie_h, tie_a = ties(best_h, "_h", 1e-3), ties(best_a, "_aic", 1e-6)
        if len(tie_h) == len(forms) and len(tie_a) == len(forms):
            why.append(f"{model} {group}: the forms tie on held-out error and AIC (the "
                       "alternative's extra terms are held at fixed values by these logs).")
            continue
        text = f"{model} {group}: lowest held-out error {' = '.join(tie_h) or '–'}"
        text += f", lowest AIC {' = '.join(tie_a) or '–'}"
        if best_h and best_a and not set(tie_h) & set(tie_a):
            text += " (the criteria disagree: AIC rewards the in-sample fit)"
        if selected.get(model) == group and model in DEFAULT_FORM_REASON:
            text += f". Downstream uses {default}: {DEFAULT_FORM_REASON[model]}"
            if best_h and best_h["form"] != default:
                text += (f"; on held-out logs {best_h['form']} predicts better "
                         f"({best_h['rmse_heldout']} vs "
                         + next((f["rmse_heldout"] for f in forms if f["form"] == default), "–")
                         + f" {best_h['unit']})")
        why.append(text + ".")
    for r in rows:
        r.pop("_h")
        r.pop("_aic")
    return rows, why


def _heldout_detail(heldout: list[dict]) -> list[dict]:
    out = []
    for r in heldout:
        if not r.get("form"):
            continue
        extra = {k[:-len("_heldout")]: fmt(_num(v), 3) for k, v in r.items()
                 if k.endswith("_heldout") and k != "rmse_heldout" and _num(v) is not None}
        out.append({"model": r["model"], "group": r["group"], "form": r["form"],
                    "left_out": r["left_out"], "rmse_heldout": fmt(_num(r["rmse_heldout"]), 3),
                    "rmse_joint": fmt(_num(r["rmse_joint"]), 3), "unit": r.get("unit", ""),
                    "converged": _is_true(r.get("converged")),
                    "refit": r.get("refit", ""),
                    "shift": r.get("largest_shift", ""),
                    "extra": ", ".join(f"{k} {v}" for k, v in extra.items())})
    return out


#: Figures of the propagation and the attribution, beside the tables they plot.
PROPAGATION_FIGURES = {
    "tradespace_uncertainty.csv": ("results/figures/uncertainty/endurance_bands.png",
                                   "results/figures/uncertainty/net_lift_bands.png",
                                   "results/figures/uncertainty/net_lift_discharge_bands.png"),
    "variance_attribution.csv": ("results/figures/uncertainty/variance_attribution.png",),
}


def _band(r: dict, o: str, digits: int = 4) -> dict:
    return {"mean": fmt(_num(r.get(f"{o}_mean")), digits),
            "std": fmt(_num(r.get(f"{o}_std")), 2),
            "q05": fmt(_num(r.get(f"{o}_q05")), digits),
            "q95": fmt(_num(r.get(f"{o}_q95")), digits),
            "q05_ci": f"{fmt(_num(r.get(f'{o}_q05_lo')), digits)}-"
                      f"{fmt(_num(r.get(f'{o}_q05_hi')), digits)}",
            "q95_ci": f"{fmt(_num(r.get(f'{o}_q95_lo')), digits)}-"
                      f"{fmt(_num(r.get(f'{o}_q95_hi')), digits)}"}


#: The trim at full charge in the bands table: column prefix, label, unit.
_TRIM = (("trim_airspeed_m_s", "U", "m/s"), ("trim_flap_frequency_Hz", "f", "Hz"),
         ("trim_amplitude_rad", "A", "rad"), ("trim_body_angle_rad", "body", "rad"))


def _trim(r: dict) -> str:
    """``U 7.12 ± 0.01 m/s, ...``: the trim at full charge (mean ± standard deviation), empty
    for a file without the columns."""
    parts = [f"{label} {fmt(_num(r.get(f'{c}_mean')), 4)} ± {fmt(_num(r.get(f'{c}_std')), 2)} "
             f"{unit}" for c, label, unit in _TRIM if r.get(f"{c}_mean") not in (None, "")]
    return ", ".join(parts)


def propagation_context(paths: list[str]) -> dict[str, Any]:
    """Bands per case (``tradespace_uncertainty.csv``), the capacity optimum's spread
    (``tradespace_uncertainty_optimum.csv`` beside it) and the variance attribution
    (``variance_attribution.csv``); each part empty when its file is absent."""
    names = {Path(p).name: p for p in paths}
    bands = []
    optimum = []
    if "tradespace_uncertainty.csv" in names:
        p = Path(names["tradespace_uncertainty.csv"])
        for r in _read_csv(p):
            bands.append({"wing": r["wing"], "capacity": r["capacity_mAh"],
                          "objective": r["objective"], "n": r["n_draws"],
                          "lift": _band(r, "max_net_lift_N"),
                          "endurance": _band(r, "endurance_s", 5),
                          "discharge": _band(r, "discharge_time_s", 5),
                          "trim": _trim(r),
                          "p_flies": fmt(_num(r.get("p_flies")), 3),
                          "p_flies_ci": f"{fmt(_num(r.get('p_flies_lo')), 2)}-"
                                        f"{fmt(_num(r.get('p_flies_hi')), 2)}"})
        for r in _read_csv(p.with_name("tradespace_uncertainty_optimum.csv")):
            if _is_true(r.get("in_spread")):
                optimum.append({"wing": r["wing"], "objective": r["objective"],
                                "capacity": r["capacity_mAh"] if r["capacity_mAh"] != "0"
                                else "none flies",
                                "fraction": fmt(_num(r.get("fraction_optimal")), 2),
                                "n": r.get("n_draws", "")})
    attribution = [{"wing": r["wing"], "case": f"{r['capacity_mAh']} mAh {r['objective']}",
                    "output": r["output"], "group": r["group"],
                    "S1": fmt(_num(r.get("S1")), 2), "S1_conf": fmt(_num(r.get("S1_conf")), 1),
                    "ST": fmt(_num(r.get("ST")), 2), "ST_conf": fmt(_num(r.get("ST_conf")), 1),
                    "share": fmt(_num(r.get("share")), 2),
                    "sd": fmt(_num(r.get("linearised_sd")), 2)}
                   for r in (_read_csv(names["variance_attribution.csv"])
                             if "variance_attribution.csv" in names else [])]
    figures = [f for n, figs in PROPAGATION_FIGURES.items() if n in names for f in figs
               if Path(f).is_file()]
    return {"bands": bands, "optimum": optimum, "attribution": attribution, "figures": figures}


def uncertainty_context(paths: list[str], selected: dict[str, str],
                        at_bound: list[tuple[str, str, str, str]] | None = None) -> dict[str, Any]:
    """The section's context from ``results/validation/identifiability.csv``,
    ``heldout_<model>.csv`` and ``parameter_distribution.csv`` (any may be absent).

    Parameters
    ----------
    paths : list of str
        The files (other paths are ignored).
    selected : dict
        Config ``models``: the selected group of each model (its default form is used
        downstream).
    at_bound : list of tuple, optional
        ``(model, group, form, parameter)`` of every parameter a group fit flags ``at_bound``.
    """
    names = {Path(p).name: p for p in paths}
    heldout = [r for p in paths if Path(p).name.startswith("heldout_") for r in _read_csv(p)]
    comparison, why = _comparison(heldout, selected)
    dist = _read_csv(names["parameter_distribution.csv"]) \
        if "parameter_distribution.csv" in names else []
    bound_notes = []
    for model, group, form, par in at_bound or []:
        text = BOUND_NOTES.get((model, par), f"{par} at a bound: the bound is the physical limit "
                               "of docs/model-forms.md; its draws are cut at the bound")
        bound_notes.append(f"{model} {group} ({form}): {text}")
    missing = [n for n in ("identifiability.csv", "parameter_distribution.csv") if n not in names]
    return {
        "produced": bool(paths),
        "fisher": _fisher_rows(names.get("identifiability.csv")),
        "comparison": comparison, "why": why,
        "heldout": _heldout_detail(heldout),
        "distribution": [{"block": r["block"], "parameter": r["parameter"], "method": r["method"],
                          "value": fmt(_num(r.get("value"))), "sd": fmt(_num(r.get("sd")), 2),
                          "detail": r.get("detail", "")} for r in dist if r["method"] != "note"],
        "notes": [f"{r['block']}: {r['detail']}" for r in dist if r["method"] == "note"],
        "bound_notes": bound_notes,
        "missing": missing,
        "propagation": propagation_context(paths),
    }
