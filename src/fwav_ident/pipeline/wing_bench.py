"""Ingest QC of wing-bench logs: airspeed source, dwells and rests.

See docs/data-contract.md section 6.

A ``wing_bench`` log is read like every CSV kind (:func:`fwav_ident.io.csvlog.read_csv_log`); this
module adds what only this kind needs, on the canonical (windowed) table:

- the tunnel speed must come from somewhere: ``stand.airspeed_m_s`` in the sidecar (0 for still
  air) or an ``airspeed_m_s`` column; neither rejects the log (``missing_field``);
- the dwells are found from the plunge angle (:func:`fwav_ident.signal.dwells.find_dwells`: cycles
  cut at the upward zero crossings, a dwell a run of cycles at one frequency and amplitude within
  2 %, its first two cycles dropped) and listed in the QC record; a log with none is rejected
  (``no_dwell``);
- with ``stand.tare: rests`` the load-cell zero is interpolated between rests with the wing
  stopped, so a log without any rest is rejected (``no_rest``) and a dwell without a rest on one
  side is a warning (``dwell_without_rest``);
- a dwell more than 2 % off the logged ``drive_frequency_Hz`` is a warning
  (``dwell_frequency_mismatch``: the stroke did not follow the command).

The raw table is not tared here: the canonical parquet keeps the calibrated load-cell signal, and
the wing fit applies the rest tare (taring at ingest would hide the drift from the QC record).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident.exceptions import Problem
from fwav_ident.signal.dwells import DWELL_REL_TOL, find_dwells, find_rests

#: Shortest rest the contract asks for on each side of a dwell [s].
CONTRACT_REST_S = 2.0


def _problem(severity: str, code: str, file: str | Path, text: str, **where: Any) -> Problem:
    where = {k: v for k, v in where.items() if v is not None}
    return Problem(severity, code, f"{Path(file).name}: {text}", {"file": str(file), **where})


def _sidecar_of(log_path: str | Path) -> Path:
    p = Path(log_path)
    return p.with_name(p.stem + ".yaml")


def _airspeed_problem(table: pd.DataFrame, metadata: dict, log_path: str) -> Problem | None:
    """Error when neither ``stand.airspeed_m_s`` nor an ``airspeed_m_s`` column gives the speed."""
    stand = metadata.get("stand") or {}
    if stand.get("airspeed_m_s") is not None or "airspeed_m_s" in table.columns:
        return None
    return _problem(
        "error",
        "missing_field",
        _sidecar_of(log_path),
        f"stand.airspeed_m_s is missing and {Path(log_path).name} has no airspeed column "
        f"(columns {', '.join(table.columns)}); expected the tunnel speed in the sidecar "
        "(stand: {airspeed_m_s: 5.0}, 0 for still air) or an airspeed column "
        "(airspeed_m_s, or mapped under columns: airspeed)",
        key="stand.airspeed_m_s",
    )


def _median_in(table: pd.DataFrame, column: str, t0: float, t1: float) -> float | None:
    if column not in table.columns:
        return None
    t = table["time_s"].to_numpy()
    v = table[column].to_numpy()[(t >= t0) & (t <= t1)]
    v = v[np.isfinite(v)]
    return float(np.median(v)) if v.size else None


def _dwell_record(k: int, d, table: pd.DataFrame, stand: dict) -> dict[str, Any]:
    rec: dict[str, Any] = {
        "index": k,
        "t_start_s": float(d.t_start_s),
        "t_end_s": float(d.t_end_s),
        "frequency_Hz": float(d.frequency_Hz),
        "amplitude_rad": float(d.amplitude_rad),
        "n_cycles": int(d.n_cycles),
    }
    speed = _median_in(table, "airspeed_m_s", d.t_start_s, d.t_end_s)
    rec["airspeed_m_s"] = speed if speed is not None else stand.get("airspeed_m_s")
    command = _median_in(table, "drive_frequency_Hz", d.t_start_s, d.t_end_s)
    if command is not None:
        rec["drive_frequency_Hz"] = command
    return rec


def _no_dwell_problem(t: np.ndarray, a: np.ndarray, log_path: str, why: str = "") -> Problem:
    span = float(np.nanmax(a) - np.nanmin(a)) if a.size else 0.0
    if why:
        what = why
    elif span < 0.04:
        what = f"the plunge angle spans only {span:.3g} rad peak-to-peak: the wing never flaps"
    else:
        what = (
            f"the plunge angle moves ({span:.3g} rad peak-to-peak) but no run of cycles holds one "
            "frequency and amplitude"
        )
    t0, t1 = (float(t[0]), float(t[-1])) if t.size else (0.0, 0.0)
    return _problem(
        "error",
        "no_dwell",
        log_path,
        f"no dwell found in angle_rad over t = {t0:.3f}..{t1:.3f} s: {what}; expected at "
        "least one dwell: cycles (cut at the upward zero crossings) at one frequency and "
        "amplitude within 2 %, after dropping its first two cycles as transient",
        column="angle_rad",
        time_s=t0,
    )


def _rest_problems(
    dwells: list, rests: list[tuple[float, float]], t: np.ndarray, log_path: str
) -> list[Problem]:
    """``no_rest`` (error) or ``dwell_without_rest`` (warning) for ``stand.tare: rests``."""
    if not rests:
        return [
            _problem(
                "error",
                "no_rest",
                log_path,
                f"stand.tare is 'rests' but the log has no rest with the wing stopped over "
                f"t = {t[0]:.3f}..{t[-1]:.3f} s; expected a rest of at least "
                f"{CONTRACT_REST_S:g} s before and after each dwell (or stand.tare: none for "
                "a load cell that is already tared)",
                column="angle_rad",
                time_s=float(t[0]),
            )
        ]
    out = []
    for k, d in enumerate(dwells):
        lo = dwells[k - 1].t_end_s if k else -np.inf
        hi = dwells[k + 1].t_start_s if k + 1 < len(dwells) else np.inf
        before = any(lo <= r1 <= d.t_start_s for _r0, r1 in rests)
        after = any(d.t_end_s <= r0 <= hi for r0, _r1 in rests)
        sides = [s for s, ok in (("before", before), ("after", after)) if not ok]
        if sides:
            out.append(
                _problem(
                    "warning",
                    "dwell_without_rest",
                    log_path,
                    f"dwell {k} (t = {d.t_start_s:.3f}..{d.t_end_s:.3f} s, "
                    f"{d.frequency_Hz:.3g} Hz) has no rest with the wing stopped "
                    f"{' or '.join(sides)} it; the rest tare extrapolates the zero there "
                    f"(expected a rest of at least {CONTRACT_REST_S:g} s on each side)",
                    column="angle_rad",
                    time_s=float(d.t_start_s),
                )
            )
    return out


def _command_problems(records: list[dict[str, Any]], log_path: str) -> list[Problem]:
    """``dwell_frequency_mismatch`` (warning): a dwell off its logged drive frequency by > 2 %."""
    out = []
    for rec in records:
        command = rec.get("drive_frequency_Hz")
        if command is None or command <= 0:
            continue
        off = rec["frequency_Hz"] / command - 1.0
        if abs(off) > DWELL_REL_TOL:
            out.append(
                _problem(
                    "warning",
                    "dwell_frequency_mismatch",
                    log_path,
                    f"dwell {rec['index']} (t = {rec['t_start_s']:.3f}..{rec['t_end_s']:.3f} s) "
                    f"flaps at {rec['frequency_Hz']:.4g} Hz but drive_frequency_Hz is "
                    f"{command:.4g} Hz ({100 * off:+.1f} %); expected within "
                    f"{100 * DWELL_REL_TOL:g} % (the stroke did not follow the command)",
                    column="drive_frequency_Hz",
                    time_s=rec["t_start_s"],
                )
            )
    return out


def check_wing_bench(
    table: pd.DataFrame, metadata: dict, log_path: str | Path
) -> tuple[list[Problem], dict[str, Any]]:
    """QC of one canonical wing-bench table: airspeed source, dwells, rests.

    Parameters
    ----------
    table : DataFrame
        The canonical table after the use window (``time_s``, ``lift_N``, ``thrust_N``,
        ``angle_rad`` [s, N, N, rad], optional ``airspeed_m_s`` [m/s], ``drive_frequency_Hz`` [Hz]).
    metadata : dict
        The merged, validated sidecar (``stand.airspeed_m_s``, ``stand.tare``).
    log_path : str or Path
        The log, named in the messages.

    Returns
    -------
    problems : list of Problem
        Errors ``missing_field`` (no airspeed), ``no_dwell``, ``no_rest``; warnings
        ``dwell_without_rest``, ``dwell_frequency_mismatch``.
    facts : dict
        ``dwells``: one dict per dwell (``index``, ``t_start_s``, ``t_end_s`` [s],
        ``frequency_Hz`` [Hz], ``amplitude_rad`` [rad], ``n_cycles``, ``airspeed_m_s`` [m/s],
        ``drive_frequency_Hz`` when logged); ``rests``: ``[t_start_s, t_end_s]`` pairs [s].
    """
    log_path = str(log_path)
    stand = metadata.get("stand") or {}
    problems: list[Problem] = []
    facts: dict[str, Any] = {"dwells": [], "rests": []}
    airspeed = _airspeed_problem(table, metadata, log_path)
    if airspeed is not None:
        problems.append(airspeed)
    if table.empty or "angle_rad" not in table.columns:
        return problems, facts
    t = table["time_s"].to_numpy(dtype=float)
    a = table["angle_rad"].to_numpy(dtype=float)
    try:
        dwells = find_dwells(t, a)
        rests = find_rests(t, a)
    except ValueError as exc:  # too few samples for cycles
        problems.append(_no_dwell_problem(t, a, log_path, why=str(exc)))
        return problems, facts
    facts["dwells"] = [_dwell_record(k, d, table, stand) for k, d in enumerate(dwells)]
    facts["rests"] = [[float(r0), float(r1)] for r0, r1 in rests]
    if not dwells:
        problems.append(_no_dwell_problem(t, a, log_path))
    else:
        if stand.get("tare") == "rests":
            problems += _rest_problems(dwells, rests, t, log_path)
        problems += _command_problems(facts["dwells"], log_path)
    return problems, facts
