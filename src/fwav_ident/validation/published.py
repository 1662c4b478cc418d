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

COLUMNS = ("item", "quantity", "unit", "paper", "ours", "ratio", "basis", "assumption", "mechanism")

#: ``{name: (item, quantity)}`` of the rows that the sensitivity table
#: (:mod:`fwav_ident.validation.sensitivity`) re-computes, so the two tables join on them.
KEYS = {
    "net_A": (8, "wing A: best max net lift over capacities (paper: < 0)"),
    "net_B": (9, "wing B max instantaneous net lift"),
    "capacity_B": (9, "wing B capacity of max net lift"),
    "endurance_B": (10, "wing B max endurance"),
    "end_capacity_B": (10, "wing B capacity of max endurance"),
    "net_C": (11, "wing C max net lift"),
    "capacity_C": (11, "wing C capacity of max net lift"),
    "endurance_C": (11, "wing C max endurance"),
    "end_capacity_C": (11, "wing C capacity of max endurance"),
    "strouhal_opt": (13, "wing C Strouhal of maximum lift (full charge)"),
    "lift_opt": (13, "wing C maximum lift vs experimental 3.39 N"),
    "lift_weight_B": (21, "wing B simulated max lift incl. weight"),
    "weight_B_1300": ("D7", "wing B vehicle weight at 1.3 Ah"),
    "dropoff_800": (24, "simulated drop-off time, 800 mAh (wing B, max lift)"),
    "dropoff_900": (24, "simulated drop-off time, 900 mAh (wing B, max lift)"),
}

#: Published values of the rows of :data:`KEYS` ([Roberts2019]; docs/equations.md section 11).
PAPER = {"net_A": np.nan, "net_B": 0.32, "capacity_B": 1300, "endurance_B": 777.3, "net_C": 0.15,
         "capacity_C": 1000, "endurance_C": 280.3, "end_capacity_B": 1400, "end_capacity_C": 1300,
         "strouhal_opt": 0.320, "lift_opt": 3.39, "lift_weight_B": 3.922, "weight_B_1300": 3.602,
         "dropoff_800": 858.0, "dropoff_900": 933.0}

_GEOMETRY = ("wings A-D are our documented choice ([Roberts2019, Table 1] not recovered, config/vehicle.yaml), "
             "so absolute lift and the capacity optimum move with span and chord")
_TWIST = ("wing_not_identified: torsional stiffness GJ and stall lag gk_k2 are config values "
          "(config/vehicle.yaml), not fitted; flight-point lift is 2.2/3.0/3.5 N at GJ 0.05/0.1/0.2 "
          "(docs/vehicle-model.md)")


def _twist(wing_params: Mapping[str, Mapping[str, float]] | None, wing: str = "C",
           wing_bases: Mapping[str, str] | None = None) -> str:
    """How the wing's aeroelastic parameters were obtained (identified, flight_calibrated or
    config values, ``wing_not_identified``)."""
    p = (wing_params or {}).get(wing)
    if not p:
        return _TWIST
    if (wing_bases or {}).get(wing) == "flight_calibrated":
        return (f"flight_calibrated: wing {wing} has no wing-bench logs; GJ = "
                f"{p['GJ_Nm2']:.4g} N m^2 calibrated on the lift and pack current of its flight "
                f"cruise segments, gk_k2 = {p['gk_k2']:.3g} its config value "
                f"(results/params/wing/{wing}.json)")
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


def _wing_note(ts: pd.DataFrame, wing: str) -> str:
    """``; wing <w>: <basis>`` from the trade space's ``wing_basis`` column (empty without it)."""
    if "wing_basis" not in ts.columns:
        return ""
    b = sorted({str(x) for x in ts.loc[ts["wing"] == wing, "wing_basis"].dropna()})
    return f"; wing {wing}: {'/'.join(b)}" if b else ""


def _edge(ts: pd.DataFrame, capacity: float) -> str:
    """The assumption's note when a best capacity is the grid's smallest or largest."""
    caps = pd.to_numeric(ts["capacity_mAh"], errors="coerce").dropna()
    if not np.isfinite(capacity) or caps.empty or capacity not in (caps.min(), caps.max()):
        return ""
    return (f"; {capacity:.0f} mAh is the {'largest' if capacity == caps.max() else 'smallest'} "
            f"capacity of the trade space: the optimum may lie beyond it")


def _at(ts, wing, objective, capacity, column):
    sub = ts[(ts["wing"] == wing) & (ts["objective"] == objective) & (ts["capacity_mAh"] == capacity)]
    return float(sub[column].iloc[0]) if len(sub) else np.nan


def comparison(ts: pd.DataFrame, sweep: pd.DataFrame, bending: list[Mapping[str, Any]],
               bench: list[Mapping[str, Any]], weights: Mapping[tuple[str, int], float],
               wing_params: Mapping[str, Mapping[str, float]] | None = None,
               sensitivity: pd.DataFrame | None = None, *,
               wing_bases: Mapping[str, str] | None = None) -> pd.DataFrame:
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
    wing_params : dict, optional
        The identified wing parameters (``{wing: {"GJ_Nm2": ..., "gk_k2": ...}}``).
    sensitivity : pandas.DataFrame, optional
        results/validation/published_sensitivity.csv: fills the ``mechanism`` column
        (:func:`mechanism`); without it a row beyond 10 % reads "not swept".
    wing_bases : dict, optional
        ``{wing: basis}`` of the wings of ``wing_params`` (``identified`` when absent,
        ``flight_calibrated`` for a wing calibrated on flight segments).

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
    rows.append(_row(*KEYS["net_A"], "N", PAPER["net_A"],
                     lift_a, _GEOMETRY + _wing_note(ts, "A")))
    lift_b, cap_b = _best(ts, "B", "max_lift", "max_net_lift_N")
    rows.append(_row(*KEYS["net_B"], "N", PAPER["net_B"], lift_b,
                     f"{_GEOMETRY}; {_FITS}{_wing_note(ts, 'B')}"))
    rows.append(_row(*KEYS["capacity_B"], "mAh", PAPER["capacity_B"], cap_b,
                     f"{_CAPACITY}; {_MASS}{_edge(ts, cap_b)}"))
    end_b, cap_eb = _best(ts, "B", "endurance", "endurance_s")
    rows.append(_row(*KEYS["endurance_B"], "s", PAPER["endurance_B"], end_b, f"{_FITS}; {_ST}"))
    rows.append(_row(*KEYS["end_capacity_B"], "mAh", PAPER["end_capacity_B"], cap_eb,
                     _MASS + _edge(ts, cap_eb)))
    lift_c, cap_c = _best(ts, "C", "max_lift", "max_net_lift_N")
    rows.append(_row(*KEYS["net_C"], "N", PAPER["net_C"], lift_c,
                     _GEOMETRY + _wing_note(ts, "C")))
    rows.append(_row(*KEYS["capacity_C"], "mAh", PAPER["capacity_C"], cap_c,
                     f"{_CAPACITY}; {_MASS}{_edge(ts, cap_c)}"))
    end_c, cap_ec = _best(ts, "C", "endurance", "endurance_s")
    rows.append(_row(*KEYS["endurance_C"], "s", PAPER["endurance_C"], end_c, f"{_FITS}; {_ST}"))
    rows.append(_row(*KEYS["end_capacity_C"], "mAh", PAPER["end_capacity_C"], cap_ec,
                     _MASS + _edge(ts, cap_ec)))
    ok = sweep.dropna(subset=["lift_N"])
    if len(ok):
        k = ok["lift_N"].idxmax()
        st_opt, lift_opt = float(ok.loc[k, "strouhal"]), float(ok.loc[k, "lift_N"])
    else:
        st_opt = lift_opt = np.nan
    rows.append(_row(*KEYS["strouhal_opt"], "-", PAPER["strouhal_opt"], st_opt,
                     f"{_ST}; continuous sweep of the Strouhal target, trim solved at each"))
    rows.append(_row(*KEYS["lift_opt"], "N", PAPER["lift_opt"], lift_opt,
                     f"{_twist(wing_params, 'C', wing_bases)}; {_GEOMETRY}"))
    # an unconverged cycle (a diverged structural iteration) has no lift to compare
    by_f = {round(float(r["stiffness_factor"]), 6): float(r["lift_N"]) if r.get("converged", True)
            else np.nan for r in bending}
    rows.append(_row(18, "wing C lift, section modulus / 10", "N", 3.36, by_f.get(0.1, np.nan),
                     "EI of a 3 mm CFRP rod (config/vehicle.yaml); FD structure; same trim point"))
    rows.append(_row(18, "wing C lift, material stiffness", "N", 3.23, by_f.get(1.0, np.nan),
                     "EI of a 3 mm CFRP rod (config/vehicle.yaml); FD structure; same trim point"))
    w_b13 = weights.get(("B", 1300), np.nan)
    rows.append(_row(*KEYS["lift_weight_B"], "N", PAPER["lift_weight_B"],
                     (lift_b + weights.get(("B", int(cap_b)), np.nan)) if np.isfinite(cap_b) else np.nan,
                     f"{_GEOMETRY}; {_MASS}"))
    rows.append(_row(*KEYS["weight_B_1300"], "N", PAPER["weight_B_1300"], w_b13, _MASS))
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
    return with_mechanisms(pd.DataFrame(rows, columns=list(COLUMNS)), sensitivity)


#: Rows without a sweep of their own, explained by the sweep of a closely related row.
LINKS = {
    (8, "wing A: cases with feasible flight"): "net_A",
    (18, "wing C lift, section modulus / 10"): "lift_opt",
    (18, "wing C lift, material stiffness"): "lift_opt",
}

#: The measurement that would settle the two headline differences ([Roberts2019] asks for them
#: at 1.0-1.4 Ah and 280 s; docs/decisions.md).
SETTLE = {
    "capacity_B": "settle: pack mass and loaded-voltage sag vs capacity (discharge logs of "
                  "several capacities at the flight current)",
    "capacity_C": "settle: pack mass and loaded-voltage sag vs capacity (discharge logs of "
                  "several capacities at the flight current)",
    "end_capacity_B": "settle: weighed packs of several capacities and their discharge at the "
                      "flight current (the pack mass law and the sag decide the optimum)",
    "end_capacity_C": "settle: weighed packs of several capacities and their discharge at the "
                      "flight current (the pack mass law and the sag decide the optimum)",
    "endurance_C": "settle: wing C's lift at the flight point (wing-bench or tethered-flight "
                   "lift vs voltage at 4-5 Hz, 50 deg) and the vehicle's measured weight",
}

_WITHIN = "within 10 %"


def _fmt(x: float) -> str:
    return "nan" if not np.isfinite(x) else f"{x:.4g}"


def _crossing(g: pd.DataFrame, paper: float) -> float | None:
    """The parameter value, interpolated between two swept values, at which ours reaches
    ``paper`` (the one nearest the baseline), or None if no sweep interval brackets it."""
    d = g.dropna(subset=["ours"]).sort_values("value")
    v, o = d["value"].to_numpy(dtype=float), d["ours"].to_numpy(dtype=float) - paper
    b = float(d["baseline_value"].iloc[0]) if len(d) else np.nan
    best = None
    for i in range(len(v) - 1):
        if o[i] == 0 or o[i] * o[i + 1] < 0:
            x = v[i] if o[i] == 0 else v[i] + (v[i + 1] - v[i]) * o[i] / (o[i] - o[i + 1])
            if best is None or abs(x - b) < abs(best - b):
                best = float(x)
    return best


def _parameter_moves(sens: pd.DataFrame, paper: float) -> list[tuple[float, str]]:
    """``(score, text)`` per swept parameter: its largest move of ours, toward or away from the
    paper (score: the fraction of the gap it closes; the move itself without a paper number)."""
    from fwav_ident.validation.sensitivity import PARAMETERS

    out = []
    for (parameter, method), g in sens.groupby(["parameter", "method"], sort=False):
        is_base = g["is_baseline"].astype(bool)
        base = g[is_base]["ours"]
        if base.empty or not np.isfinite(base.iloc[0]):
            continue
        b = float(base.iloc[0])
        other = g[~is_base].dropna(subset=["ours"])
        if other.empty:
            continue
        if np.isfinite(paper) and paper != b:
            gap = abs(b - paper)
            score = (gap - (other["ours"] - paper).abs()) / gap
        else:
            score = (other["ours"] - b).abs() / max(abs(b), 1e-12)
        k = score.idxmax()
        r = other.loc[k]
        unit, desc = PARAMETERS[parameter]

        def val(v, unit=unit):
            return f"x{v:.3g}" if unit == "factor" else f"{v:.3g}"

        fixed = " (fixed trim point)" if method.startswith("cycle of the baseline") else ""
        head = f"{desc}{fixed} {val(r['value'])}: {_fmt(b)} -> {_fmt(r['ours'])}"
        cross = _crossing(g, paper) if np.isfinite(paper) else None
        if cross is not None:
            text = f"{head} (reaches the paper at {val(cross)}, interpolated)"
            score.loc[k] = max(float(score[k]), 1.0)
        elif not np.isfinite(paper):
            text = head
        elif abs(r["ours"] - b) <= 1e-9 * max(1.0, abs(b)):
            text = f"{desc}{fixed} {val(r['value'])}: unchanged at {_fmt(b)}"
        else:
            way = "toward" if score[k] > 0 else "away from"
            frac = f", {score[k]:.0%} of the gap" if score[k] > 0 else ""
            text = f"{head} ({way} the paper{frac})"
        out.append((float(score[k]), text))
    return sorted(out, key=lambda t: -t[0])


def mechanism(item, quantity, paper: float, ours: float, sens: pd.DataFrame | None,
              max_parameters: int = 3) -> str:
    """One line: within 10 %, or which swept parameters move ``ours`` toward the paper by how much.

    Parameters
    ----------
    item, quantity
        The comparison row.
    paper, ours : float
        Its published and our value.
    sens : pandas.DataFrame or None
        The sensitivity table (:data:`fwav_ident.validation.sensitivity.SENSITIVITY_COLUMNS`).
    max_parameters : int
        Parameters named, largest gap closure first.
    """
    ratio = ours / paper if paper not in (0, None) and np.isfinite(paper) else np.nan
    if np.isfinite(ratio) and abs(ratio - 1.0) <= 0.10:
        return _WITHIN
    if not np.isfinite(ours):
        return "no value of ours (the case did not fly or the cycle diverged)"
    key = next((k for k, v in KEYS.items() if v == (item, quantity)), None)
    link = LINKS.get((item, quantity))
    prefix = ""
    if key is None and link is not None:
        key, prefix = link, f"as for item {KEYS[link][0]} '{KEYS[link][1]}': "
    if sens is None or key is None:
        return ("not swept (no sensitivity of this row; its assumption column names the "
                "choices it rests on)")
    it, q = KEYS[key]
    rows = sens[(sens["item"].astype(str) == str(it)) & (sens["quantity"] == q)]
    target = float(paper) if np.isfinite(paper) and not prefix else (
        float(PAPER[key]) if prefix else np.nan)
    moves = _parameter_moves(rows, target)
    if not moves:
        return "not swept (the sensitivity run has no value for this row)"
    text = prefix + "; ".join(t for _, t in moves[:max_parameters])
    if np.isfinite(target):
        reach = rows[~rows["is_baseline"].astype(bool)]["ours"].dropna()
        if (len(reach) and not ((reach / target - 1.0).abs() <= 0.10).any()
                and "reaches the paper" not in text):
            text += "; no swept parameter alone brings it within 10 %"
    if key in SETTLE:
        text += f"; {SETTLE[key]}"
    return text


def with_mechanisms(table: pd.DataFrame, sens: pd.DataFrame | None) -> pd.DataFrame:
    """The comparison with its ``mechanism`` column filled from the sensitivity table."""
    out = table.copy()
    out["mechanism"] = [mechanism(r["item"], r["quantity"], float(r["paper"]), float(r["ours"]),
                                  sens) for _, r in table.iterrows()]
    return out[list(COLUMNS)]
