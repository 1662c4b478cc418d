"""The end-of-ingest gate: counts of the inventory, and ``strict`` mode."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from fwav_ident.atomic import write_json
from fwav_ident.exceptions import DataFormatError, Problem


def write_summary(inventory_tsv: str, out_json: str, *, strict: bool = False) -> dict:
    """Write the status counts; with ``strict`` raise if any log was rejected.

    Raises
    ------
    DataFormatError
        In strict mode, naming every rejected log and its reason.
    """
    from fwav_ident.pipeline.ingest import INVENTORY_COLUMNS, read_inventory

    df = pd.DataFrame(read_inventory(inventory_tsv), columns=list(INVENTORY_COLUMNS))
    counts = {s: int((df["status"] == s).sum()) for s in ("accepted", "rejected", "excluded", "ignored")}
    rejected = df[df["status"] == "rejected"]
    summary = {"counts": counts,
               "rejected": [{"run_id": r.run_id, "kind": r.kind, "path": r.path, "reason": r.reason}
                            for r in rejected.itertuples()]}
    if strict and len(rejected):
        lines = "; ".join(f"{r.path}: {r.reason}" for r in rejected.itertuples())
        raise DataFormatError(f"strict mode: {len(rejected)} log(s) rejected: {lines}")
    write_json(out_json, summary)
    Path(out_json).touch()
    return summary


# ------------------------------------------------------------------------------ ingest limits
#: QC codes of the ingest limits (docs/qc-codes.md, "Limits"): code -> (severity, meaning).
LIMIT_CODES: dict[str, tuple[str, str]] = {
    "implausible_value": ("error", "a sample outside the configured plausible range of its column"),
    "too_short": ("error", "fewer samples or a shorter duration than the kind's minimum"),
    "read_timeout": ("error", "the reader ran past the per-file time budget"),
    "outside_raw_data": ("error", "the log or its sidecar resolves outside raw_data/ (not read)"),
}

#: Flag code of a downstream result (a fit, a flight analysis, a model comparison) whose stage
#: failed for that log or group: the result file is written with the reason and the report lists it.
STAGE_FAILED = "stage_failed"

#: Per-file time budget of a reader when config sets none [s].
DEFAULT_READ_BUDGET_S = 600.0


def _limit_problem(code: str, text: str, **where) -> Problem:
    return Problem(LIMIT_CODES[code][0], code, text, {k: v for k, v in where.items() if v is not None})


def _columns_of(table: pd.DataFrame, kind: str):
    """(name, time_s, values) per canonical column (CSV kinds) or signal (flight, long format)."""
    if kind == "flight":
        for name, part in table.groupby("signal", sort=True, observed=True):
            yield str(name), part["time_s"].to_numpy(), part["value"].to_numpy(dtype=float)
    else:
        t = table["time_s"].to_numpy()
        for name in table.columns:
            yield str(name), t, table[name].to_numpy(dtype=float)


def check_limits(table: pd.DataFrame, kind: str, path: str, limits: dict | None) -> list[Problem]:
    """Problems of an accepted table against config ``qc`` (plausible ranges, minimum size).

    Parameters
    ----------
    table : DataFrame
        The canonical table (wide for CSV kinds, long ``time_s, signal, value`` for flight).
    kind : str
        Log kind.
    path : str
        The log, for the messages.
    limits : dict or None
        Config ``qc``: ``plausible.<kind>.<column>: [min, max]`` in the column's canonical unit,
        ``min_samples.<kind>`` and ``min_duration_s.<kind>`` [s]. ``None``: no checks.

    Returns
    -------
    list of Problem
        ``implausible_value`` per column with a sample outside its range (count, first time,
        value, range), ``too_short`` when the log has fewer samples or a shorter duration than
        the kind's minimum.
    """
    from fwav_ident.exceptions import printable

    if not limits or table.empty:
        return []
    name = printable(Path(path).name)
    problems: list[Problem] = []
    ranges = (limits.get("plausible") or {}).get(kind) or {}
    for column, t, v in _columns_of(table, kind):
        if column not in ranges:
            continue
        lo, hi = (float(x) for x in ranges[column])
        bad = np.flatnonzero(np.isfinite(v) & ((v < lo) | (v > hi)))
        if bad.size:
            i = int(bad[0])
            problems.append(_limit_problem(
                "implausible_value", f"{name}: {column} is {v[i]:.6g} at t = {t[i]:.6g} s ({bad.size} of "
                f"{v.size} samples outside the plausible range [{lo:g}, {hi:g}] of config "
                f"qc.plausible.{kind}.{column}); expected a physical value in its canonical unit",
                file=str(path), column=column, time_s=float(t[i])))
    n_min = (limits.get("min_samples") or {}).get(kind)
    d_min = (limits.get("min_duration_s") or {}).get(kind)
    if kind == "flight":
        counts = table.groupby("signal", observed=True)["time_s"].size()
        n = int(counts.max()) if len(counts) else 0
    else:
        n = len(table)
    t = table["time_s"].to_numpy()
    duration = float(np.nanmax(t) - np.nanmin(t)) if t.size else 0.0
    short = []
    if n_min is not None and n < n_min:
        short.append(f"{n} samples (the most of any signal) where a {kind} log needs at least {n_min}"
                     if kind == "flight" else f"{n} samples where a {kind} log needs at least {n_min}")
    if d_min is not None and duration < d_min:
        short.append(f"{duration:.3g} s of data where a {kind} log needs at least {d_min:g} s")
    if short:
        problems.append(_limit_problem("too_short", f"{name}: too short to use: {'; '.join(short)} "
                                       f"(config qc.min_samples / qc.min_duration_s)", file=str(path)))
    return problems
