"""Published-vs-ours table for the check numbers of [Roberts2019] (docs/equations.md section 11).

Every number of section 11 that the vehicle model predicts is put beside ours, with the ratio
``ours / paper`` and the assumption that most plausibly drives a difference. Nothing here is tuned:
the table is computed from the trade space, the Strouhal sweep, the bending runs and the bench runs
as they came out.

References
----------
[Roberts2019]; docs/equations.md section 11 (items 8-24, D2,
D7).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import pandas as pd

COLUMNS = ("item", "quantity", "unit", "paper", "ours", "ratio", "basis", "assumption")

_GEOMETRY = ("wings A-D are our documented choice ([Roberts2019, Table 1] not recovered, config/vehicle.yaml), "
             "so absolute lift and the capacity optimum move with span and chord")
_TWIST = ("wing_not_identified: torsional stiffness GJ and stall lag gk_k2 are config values "
          "(config/vehicle.yaml), not fitted; flight-point lift is 2.2/3.0/3.5 N at GJ 0.05/0.1/0.2 "
          "(docs/vehicle-model.md)")


def _twist(wing_params: Mapping[str, Mapping[str, float]] | None, wing: str = "C") -> str:
    """How the wing's aeroelastic parameters were obtained (identified or config values)."""
    p = (wing_params or {}).get(wing)
    if not p:
        return _TWIST
    return (f"wing {wing} identified from its wing-bench logs (GJ = {p['GJ_Nm2']:.4g} N m^2, "
            f"gk_k2 = {p['gk_k2']:.3g}; results/params/wing/{wing}.json)")
_FITS = "servo/geartrain/battery from the fitted parameter files, not the paper's Appendix 2"
_CAPACITY = ("the max-lift trim (continuous, steady flight T = D) is one curve of the pack voltage "
             "per wing, the same for every capacity (docs/mission.md, 'Trim over the voltage'), so "
             "a capacity's max net lift is that curve at its loaded full-charge voltage minus its "
             "weight: the optimum is where the lift a larger pack gains from its smaller sag "
             "(r0/Q of the fitted battery) stops paying for its 0.054 N per 100 mAh")
_ST = ("St bounds 0.3-0.4 enforced on the achieved amplitude, steady level flight |T - D| <= 1e-3 N "
       "(continuous trim)")
_MASS = "battery mass law 2 g + 0.055 g/mAh (docs/equations.md section 3.5) and empty weight 2.65 N with wing C"


def _row(item, quantity, unit, paper, ours, assumption) -> dict[str, Any]:
    ours = float(ours) if ours is not None and np.isfinite(ours) else np.nan
    ratio = ours / paper if paper not in (0, None) and np.isfinite(ours) else np.nan
    # No published number is used to fit anything: every row is a prediction of the model from
    # the fitted sub-model parameters (design: calibration is not validation).
    return {"item": item, "quantity": quantity, "unit": unit, "paper": paper, "ours": ours,
            "ratio": ratio, "basis": "prediction", "assumption": assumption}


def _best(ts: pd.DataFrame, wing: str, objective: str, column: str):
    sub = ts[(ts["wing"] == wing) & (ts["objective"] == objective)].dropna(subset=[column])
    if sub.empty:
        return np.nan, np.nan
    k = sub[column].idxmax()
    return float(sub.loc[k, column]), float(sub.loc[k, "capacity_mAh"])


def _at(ts, wing, objective, capacity, column):
    sub = ts[(ts["wing"] == wing) & (ts["objective"] == objective) & (ts["capacity_mAh"] == capacity)]
    return float(sub[column].iloc[0]) if len(sub) else np.nan


def comparison(ts: pd.DataFrame, sweep: pd.DataFrame, bending: list[Mapping[str, Any]],
               bench: list[Mapping[str, Any]], weights: Mapping[tuple[str, int], float],
               wing_params: Mapping[str, Mapping[str, float]] | None = None) -> pd.DataFrame:
    """Build the published-vs-ours table.

    Parameters
    ----------
    ts : pandas.DataFrame
        results/sim/tradespace.csv.
    sweep : pandas.DataFrame
        Strouhal sweep of wing C (Fig. 13 data).
    bending : list of dict
        Bending runs (Fig. 14 data) with ``stiffness_factor`` and ``lift_N``.
    bench : list of dict
        Bench runs with ``capacity_mAh``, ``discharge_time_s``, ``mean_current_A``.
    weights : dict
        ``{(wing, capacity_mAh): weight_N}`` of the cases.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`COLUMNS`.
    """
    rows = []
    a = ts[(ts["wing"] == "A")]
    n_fly_a = int((a["endurance_s"].fillna(0) > 0).sum())
    rows.append(_row(8, "wing A: cases with feasible flight", "-", 0, n_fly_a,
                     f"{_GEOMETRY}; {_ST}"))
    lift_a, _ = _best(ts, "A", "max_lift", "max_net_lift_N")
    rows.append(_row(8, "wing A: best max net lift over capacities (paper: < 0)", "N", np.nan,
                     lift_a, _GEOMETRY))
    lift_b, cap_b = _best(ts, "B", "max_lift", "max_net_lift_N")
    rows.append(_row(9, "wing B max instantaneous net lift", "N", 0.32, lift_b, f"{_GEOMETRY}; {_FITS}"))
    rows.append(_row(9, "wing B capacity of max net lift", "mAh", 1300, cap_b, f"{_CAPACITY}; {_MASS}"))
    end_b, cap_eb = _best(ts, "B", "endurance", "endurance_s")
    rows.append(_row(10, "wing B max endurance", "s", 777.3, end_b, f"{_FITS}; {_ST}"))
    rows.append(_row(10, "wing B capacity of max endurance", "mAh", 1400, cap_eb, _MASS))
    lift_c, cap_c = _best(ts, "C", "max_lift", "max_net_lift_N")
    rows.append(_row(11, "wing C max net lift", "N", 0.15, lift_c, _GEOMETRY))
    rows.append(_row(11, "wing C capacity of max net lift", "mAh", 1000, cap_c, f"{_CAPACITY}; {_MASS}"))
    end_c, cap_ec = _best(ts, "C", "endurance", "endurance_s")
    rows.append(_row(11, "wing C max endurance", "s", 280.3, end_c, f"{_FITS}; {_ST}"))
    rows.append(_row(11, "wing C capacity of max endurance", "mAh", 1300, cap_ec, _MASS))
    ok = sweep.dropna(subset=["lift_N"])
    if len(ok):
        k = ok["lift_N"].idxmax()
        st_opt, lift_opt = float(ok.loc[k, "strouhal"]), float(ok.loc[k, "lift_N"])
    else:
        st_opt = lift_opt = np.nan
    rows.append(_row(13, "wing C Strouhal of maximum lift (full charge)", "-", 0.320, st_opt,
                     f"{_ST}; continuous sweep of the Strouhal target, trim solved at each"))
    rows.append(_row(13, "wing C maximum lift vs experimental 3.39 N", "N", 3.39, lift_opt,
                     f"{_twist(wing_params)}; {_GEOMETRY}"))
    # an unconverged cycle (a diverged structural iteration) has no lift to compare
    by_f = {round(float(r["stiffness_factor"]), 6): float(r["lift_N"]) if r.get("converged", True)
            else np.nan for r in bending}
    rows.append(_row(18, "wing C lift, section modulus / 10", "N", 3.36, by_f.get(0.1, np.nan),
                     "EI of a 3 mm CFRP rod (config/vehicle.yaml); FD structure; same trim point"))
    rows.append(_row(18, "wing C lift, material stiffness", "N", 3.23, by_f.get(1.0, np.nan),
                     "EI of a 3 mm CFRP rod (config/vehicle.yaml); FD structure; same trim point"))
    w_b13 = weights.get(("B", 1300), np.nan)
    rows.append(_row(21, "wing B simulated max lift incl. weight", "N", 3.922,
                     (lift_b + weights.get(("B", int(cap_b)), np.nan)) if np.isfinite(cap_b) else np.nan,
                     f"{_GEOMETRY}; {_MASS}"))
    rows.append(_row("D7", "wing B vehicle weight at 1.3 Ah", "N", 3.602, w_b13, _MASS))
    by_q = {int(r["capacity_mAh"]): r for r in bench}
    b850 = by_q.get(850, {})
    rows.append(_row(23, "bench endurance, 850 mAh to 3.0 V/cell", "s", 884.0,
                     b850.get("discharge_time_s", np.nan),
                     "bench command 4 Hz x 50 deg stroke assumed ([Roberts2019] does not print it); no motor heating"))
    rows.append(_row("D2", "bench mean pack current, 850 mAh", "A", 3.46,
                     b850.get("mean_current_A", np.nan), "servo current model i0 + |tau|/k_tau + P_acc/V"))
    for q, paper in ((800, 858.0), (900, 933.0)):
        rows.append(_row(24, f"simulated drop-off time, {q} mAh (wing B, max lift)", "s", paper,
                         _at(ts, "B", "max_lift", q, "endurance_s"),
                         f"{_FITS}; flight ends when no admissible trim holds the weight"))
        rows.append(_row(24, f"bench discharge time, {q} mAh", "s", paper,
                         by_q.get(q, {}).get("discharge_time_s", np.nan),
                         "bench mode (stationary flapping), compared with the paper's simulated value"))
    return pd.DataFrame(rows, columns=list(COLUMNS))
