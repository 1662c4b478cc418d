"""The invariants partial of the report (``_invariants.html.j2``) and its summary checks.

Reads ``results/validation/tradespace_invariants.csv`` (rule ``validate_invariants``,
:mod:`fwav_ident.validation.invariants`) as written; computes nothing but the worst verdict of
each invariant over the wings and objectives (docs/mission.md, "Invariants on the shipped run").
"""

from __future__ import annotations

import csv
from pathlib import Path

FILE_NAME = "tradespace_invariants.csv"

#: What each invariant states (the partial's first column).
STATEMENTS = {
    "lift_never_rises": "(1) at a fixed trim box the best lift never rises as the pack "
                        "voltage falls (max_lift cases)",
    "grounded_at_full_charge_never_flies": "(2) a case that cannot lift its weight at full "
                                           "charge never flies later",
    "no_lift_jump_without_active_change": "(3) no step-to-step lift change above the tolerance "
                                          "unless the active constraints change",
    "physical_limit_at_full_charge": "a physical limit (servo bandwidth, Strouhal band, stroke) "
                                     "and no config bound active at full charge",
    "verified_against_direct": "the fast path's trims against their direct re-solves, within "
                               "the surrogate's stated error",
}
_RANK = {"fail": 0, "partly": 1, "pass": 2, "n/a": 3}


def find(paths: list[str]) -> str | None:
    """The invariants table among the report's vehicle tables (None when not produced)."""
    return next((p for p in paths if Path(p).name == FILE_NAME and Path(p).is_file()), None)


def _rows(path: str) -> list[dict[str, str]]:
    with open(path, encoding="utf-8", newline="") as fh:
        return list(csv.DictReader(fh))


def _worst(row: dict[str, str]) -> float:
    try:
        v = float(row["worst"])
    except (TypeError, ValueError):
        return float("-inf")
    return v if v == v else float("-inf")


def summary(path: str) -> list[dict[str, str]]:
    """One row per invariant: its worst verdict over wings and objectives, with the counts and
    the row of that verdict with the largest ``worst`` value."""
    groups: dict[str, list[dict[str, str]]] = {}
    for r in _rows(path):
        groups.setdefault(r["invariant"], []).append(r)
    out = []
    for name, rows in groups.items():
        verdict = min((r["verdict"] for r in rows), key=lambda v: _RANK.get(v, 3))
        top = max((r for r in rows if r["verdict"] == verdict),
                  key=lambda r: (_worst(r), float(r["n_violations"] or 0)))
        out.append({"invariant": name, "statement": STATEMENTS.get(name, name),
                    "verdict": verdict,
                    "n_checked": str(sum(int(float(r["n_checked"] or 0)) for r in rows)),
                    "n_violations": str(sum(int(float(r["n_violations"] or 0)) for r in rows)),
                    "tolerance": rows[0]["tolerance"],
                    "worst_where": f"{top['wing']} {top['objective']}: {top['where']}"})
    return out


def context(vehicle_tables: list[str]) -> dict:
    """The partial's context: ``produced``, the per-invariant summary and every row."""
    path = find(vehicle_tables)
    if path is None:
        return {"produced": False}
    return {"produced": True, "source": path, "summary": summary(path), "rows": _rows(path)}


def checks(vehicle_tables: list[str]) -> list[dict]:
    """The report summary's checks: one per invariant, the worst verdict over the cases."""
    path = find(vehicle_tables)
    if path is None:
        return []
    return [{"check": f"trade space: {s['statement']}", "subject": "every case of the run",
             "compared_with": "the run's own mission histories",
             "predicted": f"{s['n_violations']} of {s['n_checked']} checked",
             "difference": "–", "tolerance": s["tolerance"], "verdict": s["verdict"],
             "anchor": "tradespace-invariants", "source": path} for s in summary(path)]
