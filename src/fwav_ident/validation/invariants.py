"""The trade space's invariants, checked on the mission histories the run actually wrote.

The tests assert the invariants of the continuous trim on a reduced box (tests/test_tradespace.py);
this module checks the same statements on the shipped run's case files
(``results/sim/cases/<wing>_<capacity>_<objective>.json``), so that the report says whether they
hold for the numbers it prints (docs/mission.md, "Invariants on the shipped run"):

1. ``lift_never_rises`` (``max_lift`` cases): at a fixed trim box the trimmed (best achievable)
   lift never rises as the pack voltage falls, by more than ``lift_rise_rel`` (0.5 %); each
   admissible step (status ``ok`` or ``below_weight``) is compared with every admissible step
   at a higher voltage (the smallest of their lifts), so a slow rise over many steps counts
   whole;
2. ``grounded_at_full_charge_never_flies``: a case that does not fly at its first step (full
   charge) never flies later; the row also counts the cases that fly again after a grounded
   step (not part of the invariant as stated, printed because it is its natural extension);
3. ``no_lift_jump_without_active_change``: no step-to-step change of the trimmed lift larger
   than ``lift_jump_rel`` (1 %) unless the trim's status or active constraints change (the same
   key as the reduced-box test); the row states the pack-voltage change at the worst step, which
   tells a trim jump from a lift that follows a fast-falling voltage;
4. ``physical_limit_at_full_charge`` (not one of the issue's numbered invariants, a requirement of
   the continuous trim): at the first step the active constraints include a physical limit
   (servo bandwidth, the Strouhal band, the actuator margin or the 50 deg stroke of the
   mechanism, ``amplitude_rad_hi``) and no convenience bound of the config box;
5. ``verified_against_direct``: the fast path's trims against their direct re-solves (the
   ``verify_lift_rel`` / ``verify_current_rel`` of the histories) within the surrogate's stated
   error (0.5 % in lift, 1 % in current).

Invariant (d) of the issue (continuous trim no worse than a dense search) needs new trims and
stays a test. Nothing here re-computes a trim: the checks read the histories only.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
import pandas as pd

COLUMNS = ("invariant", "wing", "objective", "n_cases", "n_checked", "n_violations", "worst",
           "tolerance", "verdict", "where")

#: Tolerances of the checks (docs/mission.md, "Invariants on the shipped run").
DEFAULT_TOLERANCES: dict[str, float] = {"lift_rise_rel": 0.005, "lift_jump_rel": 0.01,
                                        "verify_lift_rel": 0.005, "verify_current_rel": 0.01}

PASS, FAIL, PARTLY, NA = "pass", "fail", "partly", "n/a"

#: Statuses of a steady-flight trim (the best achievable lift at the step's voltage).
ADMISSIBLE = ("ok", "below_weight")
#: Active constraints that are physical limits (docs/mission.md, "Active constraints").
PHYSICAL = ("servo_bandwidth", "strouhal_min", "strouhal_max", "actuator_margin",
            "amplitude_rad_hi")
#: Always-active equalities of the objectives (neither a limit nor a bound).
EQUALITIES = ("steady_flight", "lift_equals_weight")


def _arr(history: Mapping[str, Any], key: str, dtype=float) -> np.ndarray:
    return np.asarray(history[key], dtype=dtype)


def _label(record: Mapping[str, Any]) -> str:
    return f"{record['wing']}_{record['capacity_mAh']}_{record['objective']}"


def lift_rises(history: Mapping[str, Any]) -> np.ndarray:
    """Relative rise of each admissible step's lift over the lifts at higher voltages.

    Parameters
    ----------
    history : mapping
        A case's ``history`` (``lift_N`` [N], ``voltage_V`` [V], ``status``).

    Returns
    -------
    numpy.ndarray
        ``L_k / min(L_j : V_j > V_k, j admissible) - 1`` [-] per admissible step (NaN for the
        highest-voltage step and for steps that are not admissible).
    """
    lift, volt = _arr(history, "lift_N"), _arr(history, "voltage_V")
    ok = np.isin(np.asarray(history["status"], dtype=str), ADMISSIBLE)
    out = np.full(lift.shape, np.nan)
    idx = np.flatnonzero(ok)
    order = idx[np.argsort(-volt[idx], kind="stable")]
    low = np.inf
    prev_v = np.inf
    pending: list[int] = []
    for k in order:  # steps of equal voltage are compared with strictly higher ones only
        if volt[k] < prev_v:
            for j in pending:
                low = min(low, lift[j])
            pending, prev_v = [], volt[k]
        if np.isfinite(low) and low > 0:
            out[k] = lift[k] / low - 1.0
        pending.append(k)
    return out


def lift_jumps(history: Mapping[str, Any], tol: float) -> list[int]:
    """Steps ``k`` whose lift changes by more than ``tol`` to step ``k + 1`` at the same key.

    The key is ``status|active`` (as in tests/test_tradespace.py); ``tol`` is relative to the
    lift of step ``k`` [-].
    """
    lift = _arr(history, "lift_N")
    if lift.size < 2:
        return []
    jump = np.abs(np.diff(lift)) / np.maximum(np.abs(lift[:-1]), 1e-12)
    key = [f"{s}|{a}" for s, a in zip(history["status"], history["active"], strict=True)]
    return [int(k) for k in np.flatnonzero(jump > tol) if key[k] == key[k + 1]]


def _group(records: Iterable[Mapping[str, Any]]) -> dict[tuple[str, str], list]:
    groups: dict[tuple[str, str], list] = {}
    for r in records:
        groups.setdefault((str(r["wing"]), str(r["objective"])), []).append(r)
    return dict(sorted(groups.items()))


def _row(invariant, wing, objective, n_cases, n_checked, n_viol, worst, tolerance, verdict,
         where) -> dict[str, Any]:
    return dict(zip(COLUMNS, (invariant, wing, objective, n_cases, n_checked, n_viol, worst,
                              tolerance, verdict, where), strict=True))


def _inv1(wing, objective, cases, tol) -> dict[str, Any]:
    if objective != "max_lift":
        return _row("lift_never_rises", wing, objective, len(cases), 0, 0, np.nan,
                    f"{100 * tol:g} %", NA, "endurance trims hold L = W: not the best lift")
    worst, where, n_viol, n_checked = -np.inf, "", 0, 0
    for r in cases:
        rise = lift_rises(r["history"])
        fin = np.isfinite(rise)
        n_checked += int(fin.sum())
        n_viol += int(np.sum(rise[fin] > tol))
        if fin.any() and np.nanmax(rise) > worst:
            k = int(np.nanargmax(rise))
            worst = float(rise[k])
            where = (f"{_label(r)} t={r['history']['t_s'][k]:g} s, "
                     f"V {r['history']['voltage_V'][k]:.3f} V")
    verdict = NA if n_checked == 0 else (PASS if n_viol == 0 else FAIL)
    return _row("lift_never_rises", wing, objective, len(cases), n_checked, n_viol,
                worst if np.isfinite(worst) else np.nan, f"{100 * tol:g} %", verdict,
                (f"largest rise at {where}" if worst > 0 else f"no rise (closest: {where})")
                if where else "")


def _inv2(wing, objective, cases) -> dict[str, Any]:
    grounded0, viol, regained = [], [], []
    for r in cases:
        fly = _arr(r["history"], "flying", bool)
        if fly.size == 0:
            continue
        if not fly[0]:
            grounded0.append(_label(r))
            if fly.any():
                viol.append(_label(r))
        down = np.flatnonzero(fly[:-1] & ~fly[1:])
        if down.size and fly[down[0] + 1:].any():
            regained.append(_label(r))
    verdict = (FAIL if viol else PASS) if grounded0 else NA
    where = (f"{len(grounded0)} grounded at full charge" + (f" ({', '.join(viol)} fly later)"
                                                            if viol else "")
             + ("; vacuous: every case flies at full charge" if not grounded0 else "")
             + f"; {len(regained)} fly again after a grounded step"
             + (f" ({', '.join(regained[:3])})" if regained else ""))
    return _row("grounded_at_full_charge_never_flies", wing, objective, len(cases),
                len(cases), len(viol), np.nan, "none", verdict, where)


def _inv3(wing, objective, cases, tol) -> dict[str, Any]:
    n_viol = n_checked = n_flying = 0
    worst, where = 0.0, ""
    for r in cases:
        h = r["history"]
        lift, volt = _arr(h, "lift_N"), _arr(h, "voltage_V")
        fly = _arr(h, "flying", bool)
        n_checked += max(lift.size - 1, 0)
        ks = lift_jumps(h, tol)
        n_viol += len(ks)
        n_flying += sum(bool(fly[k] and fly[k + 1]) for k in ks)
        for k in ks:
            rel = abs(lift[k + 1] - lift[k]) / abs(lift[k])
            if rel > worst:
                worst = rel
                where = (f"{_label(r)} t={h['t_s'][k]:g} s: lift {lift[k]:.4g} -> "
                         f"{lift[k + 1]:.4g} N, pack {volt[k]:.3f} -> {volt[k + 1]:.3f} V "
                         f"({100 * (volt[k + 1] / volt[k] - 1):+.2f} %), {h['status'][k]}")
    verdict = PASS if n_viol == 0 else FAIL
    text = (f"{n_viol} steps, {n_flying} of them between two flying steps; worst {where}"
            if n_viol else
            "no step above the tolerance at an unchanged active set")
    return _row("no_lift_jump_without_active_change", wing, objective, len(cases), n_checked,
                n_viol, worst if n_viol else np.nan, f"{100 * tol:g} %", verdict, text)


def _inv4(wing, objective, cases) -> dict[str, Any]:
    seen: dict[str, int] = {}
    n_bound = n_none = n_viol = 0
    for r in cases:
        active = [a for a in str(r["history"]["active"][0] or "").split("+") if a]
        for a in active:
            seen[a] = seen.get(a, 0) + 1
        limits = [a for a in active if a in PHYSICAL]
        bounds = [a for a in active if a not in PHYSICAL and a not in EQUALITIES]
        n_bound += bool(bounds)
        n_none += not limits
        n_viol += bool(bounds) or not limits
    verdict = FAIL if n_none else (PARTLY if n_bound else PASS)
    where = ", ".join(f"{a} {n}/{len(cases)}" for a, n in sorted(seen.items()))
    return _row("physical_limit_at_full_charge", wing, objective, len(cases), len(cases),
                n_viol, np.nan, "a physical limit, no config bound", verdict,
                f"active at the first step: {where}" + (
                    f"; a config bound active in {n_bound}" if n_bound else ""))


def _inv5(wing, objective, cases, tol_l, tol_i) -> dict[str, Any]:
    worst_l = worst_i = worst_fly = 0.0
    n_checked = n_viol = 0
    where = ""
    for r in cases:
        h = r["history"]
        ver = _arr(h, "verified", bool)
        if not ver.any():
            continue
        dl = np.abs(_arr(h, "verify_lift_rel")[ver])
        di = np.abs(_arr(h, "verify_current_rel")[ver])
        fly = _arr(h, "flying", bool)[ver]
        n_checked += int(ver.sum())
        n_viol += int(np.sum((dl > tol_l) | (di > tol_i)))
        if fly.any():
            worst_fly = max(worst_fly, float(np.nanmax(dl[fly])))
        if np.nanmax(dl) > worst_l:
            k = int(np.flatnonzero(ver)[int(np.nanargmax(dl))])
            worst_l = float(dl.max())
            where = (f"{_label(r)} t={h['t_s'][k]:g} s, V {h['voltage_V'][k]:.3f} V, "
                     f"{h['status'][k]} ({h['active'][k]})")
        worst_i = max(worst_i, float(np.nanmax(di)))
    verdict = NA if n_checked == 0 else (PASS if n_viol == 0 else FAIL)
    text = (f"lift {100 * worst_l:.2f} % (flying steps {100 * worst_fly:.2f} %), current "
            f"{100 * worst_i:.2f} %; worst lift at {where}" if n_checked else "no verified step")
    return _row("verified_against_direct", wing, objective, len(cases), n_checked, n_viol,
                worst_l if n_checked else np.nan,
                f"lift {100 * tol_l:g} %, current {100 * tol_i:g} %", verdict, text)


def check_cases(records: Iterable[Mapping[str, Any]],
                tolerances: Mapping[str, float] | None = None) -> pd.DataFrame:
    """The invariants' verdicts per wing and objective from the trade space's case records.

    Parameters
    ----------
    records : iterable of mapping
        Case records as ``vehicle_wing_cases`` writes them (``wing``, ``capacity_mAh``,
        ``objective`` and ``history`` with ``t_s`` [s], ``voltage_V`` [V], ``lift_N`` [N],
        ``flying``, ``status``, ``active``, ``verified``, ``verify_lift_rel`` [-],
        ``verify_current_rel`` [-]).
    tolerances : mapping, optional
        Overrides of :data:`DEFAULT_TOLERANCES`.

    Returns
    -------
    pandas.DataFrame
        One row per check, wing and objective, columns :data:`COLUMNS` (``worst`` is relative
        [-]; ``verdict`` one of ``pass``, ``fail``, ``partly``, ``n/a``).
    """
    tol = {**DEFAULT_TOLERANCES, **(tolerances or {})}
    unknown = sorted(set(tol) - set(DEFAULT_TOLERANCES))
    if unknown:
        raise ValueError(f"invariant tolerances: unknown keys {unknown}; expected a subset of "
                         f"{sorted(DEFAULT_TOLERANCES)}")
    rows = []
    for (wing, objective), cases in _group(records).items():
        rows += [_inv1(wing, objective, cases, tol["lift_rise_rel"]),
                 _inv2(wing, objective, cases),
                 _inv3(wing, objective, cases, tol["lift_jump_rel"]),
                 _inv4(wing, objective, cases),
                 _inv5(wing, objective, cases, tol["verify_lift_rel"],
                       tol["verify_current_rel"])]
    if not rows:
        raise ValueError("invariants: no case records to check (expected the trade space's "
                         "results/sim/cases/*.json)")
    df = pd.DataFrame(rows, columns=list(COLUMNS))
    order = {n: i for i, n in enumerate(("lift_never_rises", "grounded_at_full_charge_never_flies",
                                         "no_lift_jump_without_active_change",
                                         "physical_limit_at_full_charge",
                                         "verified_against_direct"))}
    return df.sort_values(["invariant", "wing", "objective"], key=lambda s: s.map(order)
                          if s.name == "invariant" else s, kind="stable").reset_index(drop=True)
