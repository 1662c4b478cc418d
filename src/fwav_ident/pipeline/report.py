"""Report stage: results files -> ``reports/validation/index.html`` with its figures beside it.

The report renders; it computes nothing physical. Every input is an explicit path (lists of
paths), so Snakemake knows exactly what the report depends on and rebuilds it when one changes.
A section whose inputs are absent says "not produced", so the report renders from partial results.

Sections, in order: 1 summary (run, commit, versions, inventory counts, rejected logs first);
2 one per sub-model (servo, geartrain, battery, driveline); 3 real data (Enertech battery and
real-log ingest checks); 4 vehicle model; 5 drive line; 6 flight validation; 7 provenance.
"""

from __future__ import annotations

import hashlib
import shutil
import subprocess
from dataclasses import dataclass, field
from datetime import UTC, datetime
from importlib import metadata as importlib_metadata
from pathlib import Path
from typing import Any

from fwav_ident.atomic import write_json, write_text
from fwav_ident.report import context as ctx
from fwav_ident.report import invariants as report_invariants
from fwav_ident.report import verdicts
from fwav_ident.report.captions import figure_caption
from fwav_ident.report.params import param_view, run_fit_row
from fwav_ident.report.uncertainty import fisher_by_fit, flight_band_cells, flight_band_text

PACKAGES = ("fwav-ident", "numpy", "scipy", "pandas", "lmfit", "matplotlib", "snakemake", "pymavlink",
            "mcap", "pint", "pyarrow", "jinja2")

#: What a reader should look at, per sub-model (shown under each section's figures).
LOOK_AT = {
    "servo": "Look at the torque–speed boundary at each supply voltage: measured saturated samples should lie on the fitted lines, and the current residuals should show no trend with torque.",
    "geartrain": "Look at the power above idle against |angular acceleration|: the fitted quadratic should follow the cloud without curvature left in the residuals.",
    "battery": "Look at the terminal voltage against time for each discharge: the model should follow the knee and reach the cutoff at the same time as the log.",
    "driveline": "Look at amplitude and phase against drive frequency: the model curve should pass the measured dwells, and the peak sit at the fitted natural frequency.",
    "wing": ("Look at the fitted torsional stiffness and stall lag of each wing, their cost profiles "
             "(a flag marks a flat one), and the still-air dwells, which are predicted, not fitted."),
    "vehicle": "Look at which wing reaches positive net lift and for how long; one colour per wing throughout.",
    "driveline_analyses": "Look at where the minimum-power frequency sits against the natural frequency, and at the gear-ratio optimum.",
    "flight": "Look at the measured against simulated plunge amplitude, and at how close predicted lift sits to the lift estimated from mass and climb rate.",
    "realdata": "Look at whether one parameter set reproduces both discharge rates of the real cell up to the 3.0 V cutoff.",
}


#: Keys of a flight segment the report shows (docs/data-contract.md section 5).
SEGMENT_KEYS = ("t_start_s", "t_end_s", "flap_frequency_Hz", "plunge_amplitude_rad", "plunge_amplitude_left_rad",
                "plunge_amplitude_right_rad", "airspeed_m_s", "strouhal", "lift_N", "power_W", "voltage_V",
                "current_A", "pitch_rad")


#: Captions of the flight figures (by file stem).
FLIGHT_CAPTIONS = {
    "plunge_cycle": "Plunge angle over one flapping cycle of flight {run} ([Roberts2019, Fig. 19] analogue): measured "
                    "(harmonic fit of the first steady segment) against the coupled model at the same voltage, "
                    "frequency, airspeed and pitch. Look at the peak-to-peak amplitude and the downstroke rate.",
    "lift": "Cycle-mean lift (left) and mean pack current (right) per steady segment of flight {run} "
            "([Roberts2019, Table 3] analogue): estimated from mass and climb rate, or measured (circles), against "
            "the coupled model (squares) and, beside them, its 90 % band over the parameter draws (diamonds with "
            "bars); dotted: the weight. Look at whether each circle lies within its bar.",
}


@dataclass
class ReportInputs:
    """Explicit input paths of the report (any list may be empty; missing files are "not produced")."""

    inventory: str | None = None
    qc: list[str] = field(default_factory=list)
    params: list[str] = field(default_factory=list)  # results/params/<model>/<group>[.<form>].json
    selected_params: list[str] = field(default_factory=list)  # results/params/<model>.json
    run_params: list[str] = field(default_factory=list)  # results/params/<model>/runs/<run>.json
    fit_figures: list[str] = field(default_factory=list)  # results/figures/<model>/<group>/ (dirs or files)
    battery_validation: list[str] = field(default_factory=list)  # results/validation/battery/... (csv/json/png)
    vehicle_tables: list[str] = field(default_factory=list)  # tradespace.csv, table2.csv, published_comparison.csv
    vehicle_figures: list[str] = field(default_factory=list)
    driveline_tables: list[str] = field(default_factory=list)  # driveline_conclusions.csv, ...
    driveline_figures: list[str] = field(default_factory=list)
    flight: list[str] = field(default_factory=list)  # results/flight/<run_id>.json
    flight_validation: list[str] = field(default_factory=list)  # results/validation/flight/<run_id>.json
    flight_figures: list[str] = field(default_factory=list)
    config_files: list[str] = field(default_factory=list)
    uncertainty: list[str] = field(default_factory=list)  # results/validation/identifiability.csv, ...
    sensitivity: list[str] = field(default_factory=list)  # published_sensitivity.csv and its figure

    @classmethod
    def from_mapping(cls, mapping: dict[str, Any]) -> ReportInputs:
        """From a dict of name -> path or list of paths (e.g. Snakemake's named inputs)."""
        kw: dict[str, Any] = {}
        for name in cls.__dataclass_fields__:
            if name not in mapping:
                continue
            v = mapping[name]
            if name == "inventory":
                kw[name] = (str(v[0]) if v else None) if isinstance(v, (list, tuple)) else (str(v) if v else None)
            else:
                kw[name] = [str(v)] if isinstance(v, (str, Path)) else [str(p) for p in v]
        return cls(**kw)


def run_info(repo: str | Path = ".") -> dict[str, Any]:
    """When, from which commit (and whether the tree was dirty), with which package versions."""
    def git(*args):
        try:
            return subprocess.run(["git", *args], cwd=repo, capture_output=True, text=True, timeout=10,
                                  check=True).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return None

    commit = git("rev-parse", "HEAD")
    dirty = git("status", "--porcelain", "--untracked-files=no")
    versions = {}
    for pkg in PACKAGES:
        try:
            versions[pkg] = importlib_metadata.version(pkg)
        except importlib_metadata.PackageNotFoundError:
            versions[pkg] = "not installed"
    return {"created": datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ"), "commit": commit or "unknown",
            "dirty": bool(dirty), "versions": versions}


def _figure_key(path: Path) -> tuple[str, str]:
    """(model, group) of a figure under results/figures/<model>/<group>/..."""
    parts = path.parts
    if "figures" in parts:
        i = len(parts) - 1 - parts[::-1].index("figures")
        rest = parts[i + 1:]
        if len(rest) >= 3:
            return rest[0], rest[1]
    return "", ""


def _submodels(inputs: ReportInputs, qc: dict, store: ctx.FigureStore) -> list[dict]:
    selected = {}
    for p in inputs.selected_params:
        d = ctx.read_json(p)
        if d:
            selected[d.get("model", Path(p).stem)] = (d.get("group"), d.get("form"))
    views = [v for v in (param_view(p, qc, selected_groups=selected) for p in sorted(inputs.params)) if v]
    fisher = fisher_by_fit([p for p in inputs.uncertainty if Path(p).name == "identifiability.csv"])
    for v in views:
        v["fisher"] = fisher.get((v["model"], str(v["group"]), v["form"]))
    runs = [r for r in (run_fit_row(p) for p in sorted(inputs.run_params)) if r]
    figures = ctx.expand_figures(inputs.fit_figures)
    sections = []
    for model in ctx.MODEL_ORDER:
        groups = [v for v in views if v["model"] == model]
        for v in groups:
            for f in figures:
                if _figure_key(f) == (model, v["group"]) and v["form"] == _default_form(groups, v["group"]):
                    v["figures"].append(store.add(f, model, figure_caption(
                        model, f, LOOK_AT[model], prefix=f"{model} fit of group {v['group']}: ")))
        sections.append({"id": model, "title": {"driveline": "Drive line", "wing": "Wing (bench)"}.get(model, model.capitalize()),
                         "groups": groups, "runs": [r for r in runs if r["model"] == model],
                         "look_at": LOOK_AT[model]})
    return sections


def _default_form(groups: list[dict], group: str) -> str:
    """Form of the group's default file (the one without ``.<form>`` in its name)."""
    for v in groups:
        if v["group"] == group and Path(v["path"]).name == f"{group}.json":
            return v["form"]
    return next((v["form"] for v in groups if v["group"] == group), "")


def zero_endurance_wings(tables: list[str]) -> list[str]:
    """Wings whose ``endurance_s`` is 0 at every case of ``tradespace.csv`` (for Fig. 16's caption)."""
    import csv

    by_wing: dict[str, list[float]] = {}
    for p in tables:
        if Path(p).name != "tradespace.csv" or not Path(p).is_file():
            continue
        with open(p, encoding="utf-8", newline="") as fh:
            for r in csv.DictReader(fh):
                try:
                    by_wing.setdefault(r["wing"], []).append(float(r["endurance_s"]))
                except (KeyError, TypeError, ValueError):
                    continue
    return sorted(w for w, e in by_wing.items() if e and all(x == 0.0 for x in e))


def _tables_and_figures(tables: list[str], figures: list[str], section: str, store: ctx.FigureStore,
                        look_at: str, exclude: list[str] = (), caption_section: str | None = None
                        ) -> dict:
    tabs = [t for t in (ctx.results_table(p) for p in tables) if t]
    missing = [p for p in tables if not Path(p).is_file()]
    skip = [Path(e).resolve() for e in exclude]
    files = [f for f in ctx.expand_figures(figures)
             if not any(f.resolve().is_relative_to(e) for e in skip)]  # fit figures shown in section 2
    zero = zero_endurance_wings(tables) if section == "vehicle" else []
    figs = [store.add(f, section, figure_caption(caption_section or section, f, look_at,
                                                 zero_endurance_wings=zero)) for f in files]
    return {"tables": tabs, "figures": figs, "missing": missing,
            "produced": bool(tabs or figs)}


def _realdata(inputs: ReportInputs, qc: dict, submodels: list[dict], store: ctx.FigureStore) -> dict:
    battery = next(s for s in submodels if s["id"] == "battery")
    enertech = [g for g in battery["groups"] if str(g["group"]).lower().startswith("enertech")]
    tables = [p for p in inputs.battery_validation if Path(p).suffix.lower() in (".csv", ".json")]
    figs = [p for p in inputs.battery_validation if Path(p).suffix.lower() in ctx.FIGURE_EXTENSIONS or Path(p).is_dir()]
    extra = _tables_and_figures(tables, figs, "realdata", store, LOOK_AT["realdata"])
    return {"enertech": enertech, **extra, "checks": ctx.real_log_checks(qc)}


def _flight(inputs: ReportInputs, qc: dict, store: ctx.FigureStore) -> list[dict]:
    validations = {}
    for p in inputs.flight_validation:
        d = ctx.read_json(p)
        if d:
            validations[d.get("run_id", Path(p).stem)] = d
    figures = ctx.expand_figures(inputs.flight_figures)
    out = []
    for p in sorted(inputs.flight):
        d = ctx.read_json(p)
        if d is None:
            continue
        rid = d.get("run_id", Path(p).stem)
        v = validations.get(rid)
        rows = {r["index"]: r for r in (v or {}).get("segments", [])}
        segs = []
        for i, s in enumerate(d.get("segments") or []):
            r = rows.get(i, {})
            segs.append({**{k: ctx.fmt(s.get(k)) for k in SEGMENT_KEYS}, "index": i,
                         "lift_predicted_N": ctx.fmt(r.get("lift_predicted_N")),
                         "sim_status": r.get("status", "–"), "sim_reason": r.get("reason", "")})
        figs = [store.add(f, "flight", FLIGHT_CAPTIONS.get(f.stem, f.stem.replace("_", " ")).format(run=rid))
                for f in figures if f.parent.name == rid]
        truth, _ = ctx.truth_of("flight", [rid], qc)
        out.append({"run_id": rid, "truth": {k: ctx.fmt(truth.get(k)) for k in SEGMENT_KEYS} if truth else None,
                    "wing": d.get("wing"), "wing_colour": ctx.wing_colour(d.get("wing") or ""),
                    "status": d.get("status"), "skipped": d.get("skipped"), "missing": d.get("missing") or [],
                    "notes": d.get("notes") or [], "segments": segs,
                    "validation": {"status": (v or {}).get("status", "not produced"),
                                   "reason": (v or {}).get("reason", ""),
                                   "lift_metrics": {k: ctx.fmt(x) for k, x in ((v or {}).get("lift_metrics") or {}).items()},
                                   "cycle_metrics": {k: ctx.fmt(x) for k, x in (((v or {}).get("cycle") or {}).get("metrics") or {}).items()}},
                    "model": _flight_model(v), "figures": figs})
    return out


_BASIS_TEXT = {
    "identified": "identified from its wing-bench logs",
    "flight_calibrated": "GJ calibrated on this log's calibration segment(s), which are "
                         "therefore not part of its validation",
    "wing_not_identified": "wing_not_identified: config values (no bench fit, no flight "
                           "calibration)",
}


_FILE_BASIS_TEXT = ("flight_calibrated: GJ calibrated on the calibration segment(s) of the "
                    "wing's flight logs (results/params/wing/<wing>.json, also read by the trade "
                    "space), which are therefore not part of its validation")


def _flight_model(v: dict | None) -> dict | None:
    """Rows of the measured-vs-predicted table of one flight validation (role and verdicts)."""
    if not v or not v.get("segments"):
        return None

    def pct(x):
        return "–" if x is None else f"{100 * float(x):+.1f} %"

    rows = []
    for r in v["segments"]:
        verdict = r.get("verdict") or {}
        rows.append({"index": r.get("index"), "role": r.get("role", "prediction"),
                     "lift_m": ctx.fmt(r.get("lift_measured_N")),
                     "lift_p": ctx.fmt(r.get("lift_predicted_N")),
                     "lift_e": pct(r.get("lift_error_rel")), "lift_v": verdict.get("lift", "–"),
                     "cur_m": ctx.fmt(r.get("current_measured_A")),
                     "cur_p": ctx.fmt(r.get("current_predicted_A")),
                     "cur_e": pct(r.get("current_error_rel")),
                     "cur_v": verdict.get("current", "–"),
                     "amp_m": ctx.fmt(r.get("plunge_amplitude_measured_rad")),
                     "amp_p": ctx.fmt(r.get("plunge_amplitude_simulated_rad")),
                     "amp_e": pct(r.get("plunge_amplitude_error_rel")),
                     "amp_v": verdict.get("plunge_amplitude", "–"),
                     **flight_band_cells(r.get("band") or {})})
    summ = v.get("verdict") or {}
    tol = summ.get("tolerance") or {}
    cal = v.get("calibration") or {}
    cal_text = ""
    if cal.get("failed"):
        cal_text = f"Flight calibration failed: {cal['failed']}."
    elif cal.get("file"):
        mine = ", ".join(str(i) for i in cal.get("segments", [])) or "none of this log"
        se = cal.get("GJ_stderr_Nm2")
        cal_text = (f"GJ_Nm2 = {ctx.fmt(cal.get('GJ_Nm2'))} N m^2"
                    f"{'' if se is None else f' (stderr {ctx.fmt(se)})'} calibrated "
                    f"{cal.get('combine') or 'jointly'} on {cal.get('n_segments_total')} cruise "
                    f"segment(s) of the wing's flight logs ({', '.join(cal.get('logs') or [])}; "
                    f"{cal['file']}, the file the trade space reads); this log's calibration "
                    f"segment(s): {mine} (gk_k2 and EI_Nm2 at config"
                    f"{'; at a bound of its range' if cal.get('at_bound') else ''}).")
    elif cal:
        cal_text = (f"Calibrated GJ_Nm2 = {ctx.fmt(cal.get('GJ_Nm2'))} N m^2 on segment(s) "
                    f"{', '.join(str(i) for i in cal.get('segments', []))} "
                    f"({cal.get('evaluations')} model runs; gk_k2 and EI_Nm2 at config"
                    f"{'; at a bound of its range' if cal.get('at_bound') else ''}).")
    wp = v.get("wing_params") or {}
    return {"rows": rows, "basis": v.get("wing_basis"),
            "basis_text": (_FILE_BASIS_TEXT if v.get("wing_basis") == "flight_calibrated"
                           and cal.get("file") else
                           _BASIS_TEXT.get(v.get("wing_basis"), v.get("wing_basis") or "–")),
            "wing_params": ", ".join(f"{k} = {ctx.fmt(x)}" for k, x in wp.items()),
            "calibration": cal_text, "band": flight_band_text(v.get("band"), rows),
            "tolerance": {k.replace("_rel", ""): f"{100 * float(x):g} %" for k, x in tol.items()},
            "summary": [{"name": k.replace("_", " "), **summ[k]}
                        for k in ("lift", "current", "plunge_amplitude") if k in summ]}


def _uncertainty(inputs: ReportInputs, store=None) -> dict:
    """The "Uncertainty and identifiability" section (fwav_ident.report.uncertainty)."""
    from fwav_ident.report.uncertainty import uncertainty_context

    selected = {}
    for p in inputs.selected_params:
        d = ctx.read_json(p)
        if d:
            selected[str(d.get("model"))] = str(d.get("group"))
    at_bound = []
    for p in inputs.params:
        d = ctx.read_json(p)
        for f in (d or {}).get("flags") or []:
            if f.get("code") == "at_bound" and f.get("parameter"):
                at_bound.append((str(d.get("model")), str(d.get("group")), str(d.get("form")),
                                 str(f["parameter"])))
    out = uncertainty_context([p for p in inputs.uncertainty if Path(p).is_file()], selected,
                              at_bound)
    prop = out["propagation"]
    if store is not None:
        from fwav_ident.report.captions import figure_caption

        prop["figures"] = [store.add(Path(f), "uncertainty", figure_caption(
            "uncertainty", f, "Bands of the parameter draws (docs/uncertainty.md).")) for f in
            prop["figures"]]
    else:
        prop["figures"] = []
    return out


def _sensitivity(inputs: ReportInputs, store) -> dict:
    """The sensitivity partial (``_sensitivity.html.j2``): the comparison rows beyond 10 % with
    their mechanism, the swept range of each parameter per quantity, and the figure."""
    from fwav_ident.report.captions import SENSITIVITY_CAPTION

    csvs = [p for p in inputs.sensitivity if p.endswith(".csv") and Path(p).is_file()]
    figs = [p for p in inputs.sensitivity if Path(p).suffix.lower() in ctx.FIGURE_EXTENSIONS
            and Path(p).is_file()]
    comparison = next((p for p in inputs.vehicle_tables
                       if Path(p).name == "published_comparison.csv" and Path(p).is_file()), None)
    if not csvs:
        return {"produced": False}
    import pandas as pd

    sens = pd.read_csv(csvs[0])
    ranges = []
    for (item, quantity, parameter, method), g in sens.groupby(
            ["item", "quantity", "parameter", "method"], sort=False):
        base = g[g["is_baseline"].astype(bool)]["ours"]
        vals = ", ".join(f"{v:g}: {ctx.fmt(o)}" for v, o in zip(g["value"], g["ours"], strict=True))
        ranges.append({"item": item, "quantity": quantity, "unit": g["unit"].iloc[0],
                       "parameter": parameter, "fixed": str(method).startswith("cycle of"),
                       "baseline": ctx.fmt(base.iloc[0]) if len(base) else "–",
                       "sweep": vals, "paper": ctx.fmt(g["paper"].iloc[0])})
    flagged = []
    if comparison:
        comp = pd.read_csv(comparison)
        if "mechanism" in comp.columns:
            for _, r in comp.iterrows():
                if str(r["mechanism"]) != "within 10 %":
                    flagged.append({"item": r["item"], "quantity": r["quantity"],
                                    "unit": r["unit"], "paper": ctx.fmt(r["paper"]),
                                    "ours": ctx.fmt(r["ours"]), "ratio": ctx.fmt(r["ratio"]),
                                    "mechanism": r["mechanism"]})
    figures = [store.add(Path(p), "sensitivity", SENSITIVITY_CAPTION) for p in figs]
    return {"produced": True, "flagged": flagged, "ranges": ranges, "figures": figures,
            "source": csvs[0]}


def _provenance(inputs: ReportInputs, inventory: dict | None, command: str) -> dict:
    configs = [{"path": p, "sha256": ctx.sha256_file(p)} for p in inputs.config_files if Path(p).is_file()]
    combined = hashlib.sha256("".join(c["sha256"] for c in configs).encode()).hexdigest() if configs else None
    return {"files": (inventory or {}).get("rows", []), "configs": configs, "config_sha256": combined,
            "command": command}


def summary_checks(inputs: ReportInputs, config: dict | None = None) -> dict[str, Any]:
    """The summary's checks (:mod:`fwav_ident.report.verdicts`) with their counts and tolerances."""
    tol = verdicts.tolerances(config)
    claim_tol = ((config or {}).get("driveline") or {}).get("claim_tolerance")
    validations, sources = {}, {}
    for p in inputs.flight_validation:
        d = ctx.read_json(p)
        if d:
            rid = d.get("run_id", Path(p).stem)
            validations[rid], sources[rid] = d, p
    checks = (verdicts.battery_checks(inputs.battery_validation, tol)
              + verdicts.flight_checks(validations, tol, sources)
              + verdicts.table_checks(inputs.driveline_tables + inputs.vehicle_tables, tol,
                                      None if claim_tol is None else float(claim_tol))
              + report_invariants.checks(inputs.vehicle_tables))
    order = {verdicts.FAIL: 0, verdicts.WARN: 1, verdicts.PASS: 2, verdicts.NA: 3}
    checks.sort(key=lambda c: order[c["verdict"]])
    return {"rows": checks, "counts": verdicts.summarise(checks), "tolerances": tol}


def build_context(inputs: ReportInputs, out_dir: Path, *, info: dict | None = None,
                  command: str = "snakemake --cores 2 reports/validation/index.html",
                  config: dict | None = None) -> dict:
    """Everything the template renders (figures are copied into ``out_dir/figures`` on the way).

    ``config`` is the workflow configuration; its ``report.tolerances`` set the summary checks'
    tolerances (defaults: :data:`fwav_ident.report.verdicts.DEFAULT_TOLERANCES`).
    """
    store = ctx.FigureStore(out_dir)
    inventory = ctx.load_inventory(inputs.inventory)
    qc = ctx.load_qc(inputs.qc)
    submodels = _submodels(inputs, qc, store)
    return {
        "info": info if info is not None else run_info(),
        "inventory": inventory,
        "checks": summary_checks(inputs, config),
        "flagged_fits": flagged_fits(submodels),
        "submodels": submodels,
        "realdata": _realdata(inputs, qc, submodels, store),
        "vehicle": _tables_and_figures([t for t in inputs.vehicle_tables
                                        if Path(t).name != report_invariants.FILE_NAME],
                                       inputs.vehicle_figures, "vehicle", store, LOOK_AT["vehicle"]),
        "invariants": report_invariants.context(inputs.vehicle_tables),
        "driveline": _tables_and_figures(inputs.driveline_tables, inputs.driveline_figures, "driveline", store,
                                         LOOK_AT["driveline_analyses"], exclude=inputs.fit_figures,
                                         caption_section="driveline_analyses"),
        "flight": _flight(inputs, qc, store),
        "downstream_failures": ctx.downstream_failures(inputs.flight + inputs.flight_validation,
                                                       inputs.run_params + inputs.params),
        "uncertainty": _uncertainty(inputs, store),
        "sensitivity": _sensitivity(inputs, store),
        "provenance": _provenance(inputs, inventory, command),
        "counts": {"qc": len(qc), "params": sum(Path(p).is_file() for p in inputs.params),
                   "run_params": sum(Path(p).is_file() for p in inputs.run_params),
                   "vehicle": sum(Path(p).exists() for p in inputs.vehicle_tables + inputs.vehicle_figures),
                   "driveline": sum(Path(p).exists() for p in inputs.driveline_tables + inputs.driveline_figures),
                   "flight": sum(Path(p).is_file() for p in inputs.flight),
                   "flight_validation": sum(Path(p).is_file() for p in inputs.flight_validation)},
        "wing_colours": {w: ctx.wing_colour(w) for w in "ABCD"},
    }


def flagged_fits(submodels: list[dict]) -> list[dict]:
    """Group fits that did not converge or carry identifiability flags, for the report's summary."""
    out = []
    for s in submodels:
        for g in s["groups"]:
            if g["success"] and not g["flags"]:
                continue
            why = "; ".join(f"{f.get('parameter', '')}: {f.get('code', '')} ({f.get('message', '')})"
                            for f in g["flags"])
            out.append({"model": s["id"], "group": g["group"], "form": g["form"],
                        "success": g["success"], "why": why or "no flags"})
    return out


def render(context: dict) -> str:
    """The report's HTML from its context (Jinja2 templates in ``fwav_ident/report/templates``)."""
    import jinja2

    env = jinja2.Environment(loader=jinja2.PackageLoader("fwav_ident.report", "templates"),
                             autoescape=jinja2.select_autoescape(["html", "j2"]), undefined=jinja2.StrictUndefined,
                             trim_blocks=True, lstrip_blocks=True)
    return env.get_template("index.html.j2").render(**context)


def standalone_html(html: str, out_dir: Path) -> str:
    """The report with every figure inlined as a data URI (one file, e.g. for ``snakemake --report``)."""
    import base64
    import mimetypes
    import re

    def inline(match: re.Match) -> str:
        path = out_dir / match.group(2)
        mime = mimetypes.guess_type(path.name)[0] or "application/octet-stream"
        data = base64.b64encode(path.read_bytes()).decode("ascii")
        return f'{match.group(1)}="data:{mime};base64,{data}"'

    html = re.sub(r'<a href="figures/[^"]+">(<img [^>]+>)</a>', r"\1", html)
    return re.sub(r'(src)="(figures/[^"]+)"', inline, html)


def build_report(inputs: ReportInputs, out_dir: str | Path, *, info: dict | None = None,
                 command: str = "snakemake --cores 2 reports/validation/index.html",
                 standalone: str | Path | None = None, config: dict | None = None) -> Path:
    """Build ``<out_dir>/index.html`` and ``<out_dir>/figures/`` from results files.

    Parameters
    ----------
    inputs : ReportInputs
        Explicit input paths.
    out_dir : path
        Output directory (``reports/validation``); its ``figures/`` is replaced.
    info : dict, optional
        Run information (``created``, ``commit``, ``dirty``, ``versions``); default :func:`run_info`.
    command : str
        The command that rebuilds the report (shown under provenance).
    standalone : path, optional
        Also write a single-file copy with the figures inlined (for ``snakemake --report``).
    config : dict, optional
        The workflow configuration (``report.tolerances`` of the summary checks).

    Returns
    -------
    Path
        The written ``index.html``.
    """
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if (out / "figures").exists():
        shutil.rmtree(out / "figures")
    html = render(build_context(inputs, out, info=info, command=command, config=config))
    target = out / "index.html"
    write_text(target, html)
    target.chmod(0o644)  # the report is meant to be read by others, whatever the umask
    if standalone is not None:
        write_text(standalone, standalone_html(html, out))
        Path(standalone).chmod(0o644)
    return target


def write_inputs_manifest(inputs: ReportInputs, path: str | Path) -> None:
    """The report's inputs as JSON (kept beside the report for debugging)."""
    write_json(path, inputs.__dict__)


#: Tables shown first in their section, in this order (by file-name prefix).
TABLE_ORDER = ("driveline_conclusions", "tradespace", "table2", "published_comparison", "resonance_summary",
               "power_extrema", "bench")


def _table_rank(path: str) -> tuple[int, str]:
    name = Path(path).name
    return next((i for i, p in enumerate(TABLE_ORDER) if name.startswith(p)), len(TABLE_ORDER)), name


def classify_results(vehicle: list[str], driveline: list[str]) -> dict[str, list[str]]:
    """Sort other stages' result paths into the report's inputs (by stage and file type).

    Parameters
    ----------
    vehicle, driveline : list of str
        The inputs of the ``vehicle_all`` and ``driveline_all`` rules.

    Returns
    -------
    dict
        ``battery_validation`` (anything under ``results/validation/battery/``), and for each stage
        ``sensitivity`` (``published_sensitivity.*``, shown by its own partial),
        ``<stage>_tables`` (CSV/JSON files under ``results/sim/``, not in ``cases/`` or ``tables/``,
        and directly in ``results/validation/``; summaries first, see :data:`TABLE_ORDER`) and ``<stage>_figures`` (PNG/SVG files or figure
        directories).
    """
    out: dict[str, list[str]] = {"battery_validation": [], "sensitivity": []}
    for stage, paths in (("vehicle", vehicle), ("driveline", driveline)):
        tables, figures = [], []
        for p in dict.fromkeys(map(str, paths)):
            parts, suffix = Path(p).parts, Path(p).suffix.lower()
            if parts[:3] == ("results", "validation", "battery"):
                out["battery_validation"].append(p)
            elif Path(p).name.startswith("published_sensitivity"):
                out["sensitivity"].append(p)  # its own partial, beside the published comparison
            elif suffix in ctx.FIGURE_EXTENSIONS or (not suffix and "figures" in parts):
                figures.append(p)
            elif suffix in (".csv", ".json") and parts[:2] == ("results", "sim") \
                    and not {"cases", "tables"} & set(parts):
                tables.append(p)
            elif suffix in (".csv", ".json") and parts[:2] == ("results", "validation") and len(parts) == 3:
                tables.append(p)  # the published-vs-ours tables (docs/data-contract.md section 5)
        out[f"{stage}_tables"] = sorted(tables, key=_table_rank)
        out[f"{stage}_figures"] = figures
    return out
