"""The report summary's checks: each prediction beside what it is compared with, and a verdict.

A check compares one model output with a measurement or a published number and passes when the
difference is within the tolerance stated in the configuration (``report.tolerances`` in
``config/config.yaml``; the drive-line claims use ``driveline.claim_tolerance`` and the table's
own ``agrees`` column). The only arithmetic is the difference itself (relative, in %) - the
numbers come from the validation files as the stages wrote them:

- ``results/validation/battery/<group>.csv``: time to the cutoff, measured vs model, per log and
  form (``time_to_cutoff_error_pct``);
- ``results/validation/flight/<run_id>.json``: lift per steady segment, estimated from mass and
  climb rate vs predicted by the coupled model;
- ``results/validation/driveline_conclusions.csv``: [ISMA2018]'s claims beside our numbers;
- ``published_comparison.csv``: [Roberts2019]'s numbers beside ours (``ratio`` = ours/paper).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

#: Tolerances when the configuration states none (docs/report.md, "Summary checks").
DEFAULT_TOLERANCES = {
    "battery_time_to_cutoff_pct": 5.0,
    "flight_lift_rel": 0.10,
    "published_ratio_rel": 0.10,
}

PASS, FAIL, WARN, NA = "pass", "fail", "partly", "n/a"


def tolerances(config: dict[str, Any] | None) -> dict[str, float]:
    """The configured tolerances (``report.tolerances``) over :data:`DEFAULT_TOLERANCES`."""
    given = ((config or {}).get("report") or {}).get("tolerances") or {}
    unknown = sorted(set(given) - set(DEFAULT_TOLERANCES))
    if unknown:
        raise ValueError(f"report.tolerances: unknown keys {unknown}; expected a subset of "
                         f"{sorted(DEFAULT_TOLERANCES)}")
    return {**DEFAULT_TOLERANCES, **{k: float(v) for k, v in given.items()}}


def _num(x) -> float | None:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) else None


def _fmt(x: float | None, unit: str = "") -> str:
    if x is None:
        return "–"
    return f"{x:.4g}{(' ' + unit) if unit else ''}"


def _row(check, subject, compared_with, predicted, difference, tolerance, verdict, anchor, source):
    return {"check": check, "subject": subject, "compared_with": compared_with,
            "predicted": predicted, "difference": difference, "tolerance": tolerance,
            "verdict": verdict, "anchor": anchor, "source": source}


def _csv_rows(path: str | Path) -> list[dict[str, str]]:
    p = Path(path)
    if p.suffix.lower() != ".csv" or not p.is_file():
        return []
    with open(p, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def battery_checks(paths: list[str], tol: dict[str, float]) -> list[dict]:
    """One check per log and form of the battery validation tables."""
    out = []
    limit = tol["battery_time_to_cutoff_pct"]
    for path in paths:
        for r in _csv_rows(path):
            if "time_to_cutoff_error_pct" not in r:
                continue
            err = _num(r["time_to_cutoff_error_pct"])
            verdict = NA if err is None else (PASS if abs(err) <= limit else FAIL)
            out.append(_row("battery: time to the cutoff",
                            f"{r.get('group', '')} {r.get('run_id', '')} ({r.get('form', '')})",
                            f"measured {_fmt(_num(r.get('time_to_cutoff_measured_s')), 's')}",
                            _fmt(_num(r.get("time_to_cutoff_model_s")), "s"),
                            "–" if err is None else f"{err:+.2f} %", f"|error| <= {limit:g} %",
                            verdict, "realdata", str(path)))
    return out


def flight_checks(validations: dict[str, dict], tol: dict[str, float],
                  sources: dict[str, str] | None = None) -> list[dict]:
    """One check per compared steady segment of each flight validation file."""
    out = []
    limit = tol["flight_lift_rel"]
    for rid, v in sorted(validations.items()):
        for seg in v.get("segments") or []:
            meas, pred = _num(seg.get("lift_measured_N")), _num(seg.get("lift_predicted_N"))
            subject = f"{rid}, segment {seg.get('index', '?')}"
            if seg.get("status") != "compared" or meas is None or pred is None or meas == 0:
                out.append(_row("flight: cycle-mean lift", subject, f"estimated {_fmt(meas, 'N')}",
                                _fmt(pred, "N"), "–", f"|diff| <= {100 * limit:g} %", NA,
                                f"flight-{rid}", (sources or {}).get(rid, "")))
                continue
            rel = (pred - meas) / meas
            out.append(_row("flight: cycle-mean lift", subject, f"estimated {meas:.4g} N",
                            f"{pred:.4g} N", f"{100 * rel:+.1f} %", f"|diff| <= {100 * limit:g} %",
                            PASS if abs(rel) <= limit else FAIL, f"flight-{rid}",
                            (sources or {}).get(rid, "")))
    return out


def table_checks(paths: list[str], tol: dict[str, float], claim_tolerance: float | None
                 ) -> list[dict]:
    """Checks of the published-vs-ours tables: drive-line claims and the published comparison."""
    out = []
    for path in paths:
        rows, name = _csv_rows(path), Path(path).name
        if not rows:
            continue
        h = list(rows[0])

        def cell(row, key):
            return row.get(key) or ""

        if name.startswith("driveline_conclusions") and "agrees" in h:
            tol_text = ("the claim's own test" if claim_tolerance is None else
                        f"the claim's own test (f-ratios within {100 * claim_tolerance:g} %)")
            for row in rows:
                agrees = cell(row, "agrees")
                if agrees not in ("yes", "no", "partly"):
                    continue
                verdict = {"yes": PASS, "no": FAIL, "partly": WARN}[agrees]
                out.append(_row("drive line: [ISMA2018] claim", cell(row, "claim"),
                                f"paper: {cell(row, 'paper')}", cell(row, "ours"), "–", tol_text,
                                verdict, "driveline-analyses", str(path)))
        elif name.startswith("published_comparison") and "ratio" in h:
            limit = tol["published_ratio_rel"]
            for row in rows:
                ratio = _num(cell(row, "ratio"))
                unit = cell(row, "unit")
                basis = cell(row, "basis")
                verdict = NA if ratio is None else (PASS if abs(ratio - 1) <= limit else FAIL)
                if basis == "calibration":
                    verdict = NA  # fitted to the paper's number: not a test of the model
                out.append(_row(f"vehicle: [Roberts2019] {cell(row, 'item')}"
                                + (f" ({basis})" if basis else ""),
                                cell(row, "quantity"), f"paper {cell(row, 'paper')} {unit}".strip(),
                                f"{_fmt(_num(cell(row, 'ours')))} {unit}".strip(),
                                "–" if ratio is None else f"{100 * (ratio - 1):+.1f} %",
                                ("calibrated to this number: not a test" if basis == "calibration"
                                 else f"|ours/paper - 1| <= {100 * limit:g} %"), verdict,
                                "vehicle", str(path)))
    return out


def summarise(checks: list[dict]) -> dict[str, int]:
    """Number of checks per verdict (pass, fail, partly, n/a)."""
    counts = {PASS: 0, FAIL: 0, WARN: 0, NA: 0}
    for c in checks:
        counts[c["verdict"]] += 1
    return counts
