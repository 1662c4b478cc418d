"""One-at-a-time sensitivity of the published-comparison quantities (mechanism of each difference).

Every row of ``published_comparison.csv`` that differs from [Roberts2019] by more than 10 % gets a
mechanism: which model parameter moves it toward (or away from) the paper's number, and by how
much. This module computes those moves by re-running the quantities with one parameter changed at
a time, on the trade space's own fast path (the per-wing surrogate tables and the trims tabulated
over the pack voltage), so the whole table costs well under a minute:

* *vehicle-level* parameters (battery specific mass ``k_m`` of the pack mass law, frame weight,
  battery resistance ``r0``, the lower Strouhal bound) do not change a flapping cycle, so they
  reuse the wing's table: the trims, and the missions on them, are re-solved;
* *wing* parameters (torsional stiffness ``GJ``, stall lag ``gk_k2``) change every cycle, so a
  re-trim would need a new table per value (about half a minute of CPU each on the shipped grid).
  Instead the cycle of the baseline's trim point is re-solved with the parameter changed (the
  method of [Roberts2019, Fig. 14] for the spar stiffness): the lift at a fixed trim point, not
  re-trimmed (its thrust no longer balances the drag exactly; the table records ``T - D``).

The quantities are named exactly like the comparison's rows (``item``, ``quantity``), so
:func:`fwav_ident.validation.published.mechanism` joins the two tables. Nothing here is
tuned toward the paper: the swept ranges are the stated uncertainty of each input
(docs/mission.md, docs/vehicle-model.md), and every row is a prediction.

References
----------
[Roberts2019, secs. Results, Discussion, Figs. 9-16]; docs/equations.md section 11;
docs/model-forms.md sections 3, 5, 6; docs/data-contract.md section 5.
"""

from __future__ import annotations

import copy
import dataclasses
import logging
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd

log = logging.getLogger(__name__)

#: Columns of results/validation/published_sensitivity.csv (docs/data-contract.md section 5).
SENSITIVITY_COLUMNS = ("item", "quantity", "unit", "parameter", "parameter_unit", "value",
                       "baseline_value", "is_baseline", "ours", "paper", "method")

#: The swept parameters: ``name -> (unit of the value, description)``. A ``factor`` multiplies the
#: baseline (fitted or configured) value; the others are absolute values.
PARAMETERS = {
    "battery_k_m": ("factor", "battery specific mass k_m (pack mass law)"),
    "frame_weight": ("factor", "frame weight (empty weight without wings)"),
    "battery_r0": ("factor", "battery resistance r0"),
    "strouhal_floor": ("-", "lower Strouhal bound"),
    "GJ": ("factor", "wing torsional stiffness GJ"),
    "gk_k2": ("-", "stall lag gk_k2"),
}


@dataclass(frozen=True)
class Sweep:
    """One parameter and the values it takes (the baseline is evaluated separately).

    Attributes
    ----------
    parameter : str
        A key of :data:`PARAMETERS`.
    values : tuple of float
        Factors (``factor`` parameters) or absolute values.
    """

    parameter: str
    values: tuple[float, ...]

    def __post_init__(self):
        if self.parameter not in PARAMETERS:
            raise ValueError(f"sensitivity: unknown parameter {self.parameter!r}; expected one of "
                             f"{sorted(PARAMETERS)} (config/mission.yaml, mission.sensitivity)")
        vals = tuple(float(v) for v in self.values)
        if not vals or not all(np.isfinite(vals)):
            raise ValueError(f"sensitivity: parameter {self.parameter!r} needs finite values, "
                             f"got {list(self.values)}")
        object.__setattr__(self, "values", vals)


def baseline_value(ctx, parameter: str, wing: str) -> float:
    """The baseline value of ``parameter`` in the units of its sweep (1.0 for factors)."""
    unit = PARAMETERS[parameter][0]
    if unit == "factor":
        return 1.0
    if parameter == "strouhal_floor":
        return ctx.strouhal_bounds[0]
    if parameter == "gk_k2":
        return float(ctx.cycle_options(wing)["aero"]["gk_k2"])
    raise ValueError(f"sensitivity: no baseline for {parameter!r}")


def perturb(ctx, parameter: str, value: float, wing: str):
    """A copy of the vehicle context with one parameter changed (the argument is not modified).

    Parameters
    ----------
    ctx : fwav_ident.simulation.tradespace.Context
    parameter : str
        A key of :data:`PARAMETERS`.
    value : float
        Factor on the baseline, or the absolute value (``strouhal_floor``, ``gk_k2``).
    wing : str
        The wing whose parameters ``GJ`` and ``gk_k2`` change.
    """
    v = float(value)
    if parameter == "battery_k_m":
        from fwav_ident.simulation.tradespace import BATTERY_MASS_DEFAULTS

        mission = copy.deepcopy(dict(ctx.mission))
        m = mission.setdefault("battery_mass", {})
        k_m = m.get("k_m_kg_per_mAh", BATTERY_MASS_DEFAULTS["k_m_kg_per_mAh"])
        m["k_m_kg_per_mAh"] = float(k_m) * v
        return dataclasses.replace(ctx, mission=mission)
    if parameter == "frame_weight":
        # the baseline weight includes the pair of baseline wings: only the frame part scales
        from fwav_ident.vehicle_config import wing_from_config

        vehicle = copy.deepcopy(dict(ctx.vehicle))
        body = vehicle["body"]
        g = float(body.get("gravity_m_s2", 9.80665))
        w_wings = 2 * g * wing_from_config(str(body["baseline_wing"]), vehicle).mass_kg
        frame = float(body["baseline_weight_N"]) - w_wings
        body["baseline_weight_N"] = frame * v + w_wings
        return dataclasses.replace(ctx, vehicle=vehicle)
    if parameter == "battery_r0":
        return dataclasses.replace(ctx, battery={**dict(ctx.battery),
                                                 "r0": float(ctx.battery["r0"]) * v})
    if parameter == "strouhal_floor":
        mission = copy.deepcopy(dict(ctx.mission))
        hi = ctx.strouhal_bounds[1]
        mission["strouhal_bounds"] = [v, max(hi, v)]
        return dataclasses.replace(ctx, mission=mission)
    if parameter in ("GJ", "gk_k2"):
        wp = {k: dict(p) for k, p in ctx.wing_params.items()}
        p = wp.setdefault(wing, {})
        if parameter == "GJ":
            p["GJ_Nm2"] = ctx.wing(wing).GJ_Nm2 * v
        else:
            p["gk_k2"] = v
        return dataclasses.replace(ctx, wing_params=wp)
    raise ValueError(f"sensitivity: unknown parameter {parameter!r}")


#: ``evaluate(ctx, parameter, value) -> [(item, quantity, unit, ours), ...]``
Evaluate = Callable[[Any, str, float], Sequence[tuple[Any, str, str, float]]]


def one_at_a_time(evaluate: Evaluate, ctx, sweeps: Iterable[Sweep], wing: str,
                  method: str = "", paper: Mapping[tuple[Any, str], float] | None = None
                  ) -> pd.DataFrame:
    """Evaluate the quantities at the baseline and with each parameter changed alone.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(ctx, parameter, value)`` returns ``(item, quantity, unit, ours)`` tuples for
        the perturbed context; it is called once with ``parameter=None`` (the baseline).
    ctx : fwav_ident.simulation.tradespace.Context
        The baseline context.
    sweeps : iterable of Sweep
    wing : str
        The wing whose parameters a wing sweep changes.
    method : str
        How the quantities were computed (one line, written to every row).
    paper : dict, optional
        ``{(item, quantity): published value}``.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`SENSITIVITY_COLUMNS`: one row per quantity and parameter value, the
        baseline repeated under every parameter (``is_baseline``) so each sweep reads alone.
    """
    paper = paper or {}
    sweeps = list(sweeps)
    if not sweeps:
        return pd.DataFrame([], columns=list(SENSITIVITY_COLUMNS))
    base = list(evaluate(ctx, None, float("nan")))
    rows = []
    for sw in sweeps:
        unit = PARAMETERS[sw.parameter][0]
        b = baseline_value(ctx, sw.parameter, wing)
        results = [(b, True, base)]
        results += [(v, False, list(evaluate(perturb(ctx, sw.parameter, v, wing), sw.parameter, v)))
                    for v in sw.values if not np.isclose(v, b)]
        for v, is_base, quantities in sorted(results, key=lambda r: r[0]):
            for item, quantity, q_unit, ours in quantities:
                rows.append({"item": item, "quantity": quantity, "unit": q_unit,
                             "parameter": sw.parameter, "parameter_unit": unit, "value": v,
                             "baseline_value": b, "is_baseline": is_base,
                             "ours": float(ours) if ours is not None else np.nan,
                             "paper": paper.get((item, quantity), np.nan), "method": method})
    df = pd.DataFrame(rows, columns=list(SENSITIVITY_COLUMNS))
    return df.astype({"is_baseline": bool})


# ---------------------------------------------------------------------------------------------
# The evaluators of the shipped table (fast path)
# ---------------------------------------------------------------------------------------------

def _curve_volts(ctx, step_V: float) -> np.ndarray:
    from fwav_ident.simulation import tradespace
    from fwav_ident.simulation.trimtable import voltage_nodes

    lo, hi = tradespace.voltage_range(ctx)
    return voltage_nodes(hi, lo - step_V, step_V)


def lift_curve(ctx, wing: str, evaluator, step_V: float):
    """The wing's ``max_lift`` trims over the voltage at nodes ``step_V`` apart (``solve_curve``
    of :mod:`fwav_ident.simulation.trimtable`): ``(volts, trims)``."""
    from fwav_ident.simulation import tradespace
    from fwav_ident.simulation.trimtable import solve_curve

    volts = _curve_volts(ctx, step_V)
    c = ctx.constraints("max_lift", ctx.weight_N(wing, tradespace.REFERENCE_CAPACITY_mAh))
    return volts, solve_curve(evaluator, ctx.bounds, c, volts, K2=ctx.K2)


def capacity_scan(ctx, wing: str, curve, capacities: Sequence[int], start_s: float,
                  full_capacities: Sequence[int] = ()) -> dict[str, Any]:
    """Max net lift of each capacity on a ``max_lift`` curve, and its best capacity.

    Each capacity flies the same curve (its argmax does not depend on the weight); its mission is
    truncated at ``start_s`` (the net lift is largest at full charge, where the loaded voltage is
    highest), except the ``full_capacities``, flown to the end for their drop-off time.

    Returns
    -------
    dict
        ``net`` ({capacity: max net lift [N]}), ``best_capacity`` [mA h], ``best_net`` [N],
        ``best_weight`` [N], ``initial_trim`` (the best capacity's first trim), ``dropoff``
        ({capacity: endurance [s]} of the full missions).
    """
    from fwav_ident.simulation import tradespace
    from fwav_ident.simulation.trimtable import CurveTrimmer

    ctx = tradespace.without_verification(ctx)
    volts, trims = curve
    net, first, drop = {}, {}, {}
    for q in capacities:
        full = int(q) in {int(x) for x in full_capacities}
        c = ctx.constraints("max_lift", ctx.weight_N(wing, q))
        rec = tradespace.run_case(ctx, wing, int(q), "max_lift",
                                  trimmer=CurveTrimmer(volts, trims, c),
                                  max_time_s=None if full else start_s)
        net[int(q)] = float(rec["max_net_lift_N"])
        first[int(q)] = rec["initial_trim"]
        if full:
            drop[int(q)] = float(rec["endurance_s"])
    finite = {q: v for q, v in net.items() if np.isfinite(v)}
    best = max(finite, key=finite.get) if finite else None
    return {"net": net, "best_capacity": float(best) if best is not None else np.nan,
            "best_net": finite.get(best, np.nan) if best is not None else np.nan,
            "best_weight": ctx.weight_N(wing, best) if best is not None else np.nan,
            "initial_trim": first.get(best), "dropoff": drop}


def endurance_at(ctx, wing: str, evaluator, capacity_mAh: int, curve, cache=None) -> float:
    """Flight endurance of one capacity (``endurance`` objective) on trims over the voltage nodes
    of ``curve`` (the wing's ``(volts, max_lift trims)``). [s]

    ``cache`` (a dict) keeps the endurance trims by weight: a parameter that does not change the
    weight (the battery resistance) reuses them and re-runs the mission only.
    """
    from fwav_ident.simulation import tradespace
    from fwav_ident.simulation.trimtable import CurveTrimmer, solve_curve

    ctx = tradespace.without_verification(ctx)
    volts, lift = curve
    weight = ctx.weight_N(wing, capacity_mAh)
    c = ctx.constraints("endurance", weight)
    key = (wing, int(capacity_mAh), round(weight, 12))
    cache = {} if cache is None else cache
    if key not in cache:
        cache[key] = solve_curve(evaluator, ctx.bounds, c, volts, K2=ctx.K2, lift_curve=lift)
    rec = tradespace.run_case(ctx, wing, int(capacity_mAh), "endurance",
                              trimmer=CurveTrimmer(volts, cache[key], c))
    return float(rec["endurance_s"])


def best_endurance(endurance: Callable[[int], float], capacities: Sequence[int],
                   start_mAh: int | None = None) -> dict[str, Any]:
    """The capacity of maximum endurance by a hill climb over the sorted ``capacities``.

    Starting at ``start_mAh`` (the baseline's best capacity; the middle one if None), the climb
    moves to the better neighbour while one is better, so a one-at-a-time change that moves the
    optimum by ``k`` grid steps costs about ``k + 3`` endurance runs instead of a full scan. It
    finds the global maximum where the endurance is unimodal over the capacities (one maximum:
    more charge against more weight) and a local one otherwise; the scan of the baseline in
    ``tradespace.csv`` shows which.

    Parameters
    ----------
    endurance : callable
        ``endurance(capacity_mAh) -> endurance [s]`` (NaN or 0 where the case does not fly).
    capacities : sequence of int
        The trade space's capacities. [mA h]
    start_mAh : int, optional
        Where the climb starts. [mA h]

    Returns
    -------
    dict
        ``capacity_mAh`` (NaN if no capacity flies), ``endurance_s``, ``at_edge`` (the maximum is
        the smallest or largest capacity: the optimum may lie beyond the grid) and ``evaluated``
        ({capacity: endurance}).
    """
    caps = sorted({int(q) for q in capacities})
    if not caps:
        raise ValueError("best_endurance: no capacities")
    memo: dict[int, float] = {}

    def value(i: int) -> float:
        q = caps[i]
        if q not in memo:
            e = float(endurance(q))
            memo[q] = e if np.isfinite(e) else 0.0
        return memo[q]

    i = caps.index(int(start_mAh)) if start_mAh is not None and int(start_mAh) in caps \
        else len(caps) // 2
    while True:
        nbrs = [j for j in (i - 1, i + 1) if 0 <= j < len(caps)]
        j = max(nbrs, key=value) if nbrs else i
        if nbrs and value(j) > value(i):
            i = j
        else:
            break
    best = value(i)
    if best <= 0:
        return {"capacity_mAh": np.nan, "endurance_s": 0.0, "at_edge": False, "evaluated": memo}
    return {"capacity_mAh": float(caps[i]), "endurance_s": best,
            "at_edge": i in (0, len(caps) - 1), "evaluated": dict(memo)}


def strouhal_optimum(sweep: pd.DataFrame, floor: float) -> dict[str, Any]:
    """Maximum lift of a Strouhal sweep (:func:`fwav_ident.simulation.tradespace.strouhal_sweep`)
    over its targets at or above the lower Strouhal bound ``floor``.

    Returns ``strouhal``, ``lift_N``, the trim ``point`` and its loaded ``voltage_V``.
    """
    ok = sweep[sweep["strouhal_target"] >= float(floor) - 1e-9].dropna(subset=["lift_N"])
    if ok.empty:
        return {"strouhal": np.nan, "lift_N": np.nan, "point": None, "voltage_V": np.nan}
    r = ok.loc[ok["lift_N"].idxmax()]
    point = {c: float(r[c]) for c in ("airspeed_m_s", "body_angle_rad", "flap_frequency_Hz",
                                      "amplitude_rad")}
    return {"strouhal": float(r["strouhal"]), "lift_N": float(r["lift_N"]), "point": point,
            "voltage_V": float(r["voltage_V"])}


def point_cycle(ctx, wing: str, point: Mapping[str, float], voltage_V: float) -> dict[str, float]:
    """Lift and ``T - D`` of one cycle at a fixed trim point and voltage. [N]"""
    from fwav_ident.simulation import tradespace

    full = {**ctx.bounds.fixed, **dict(point)}
    a = tradespace.make_solver(ctx, ctx.wing(wing))(full, voltage_V)
    ok = bool(a.converged)
    return {"lift_N": float(a.lift_N) if ok else np.nan,
            "thrust_minus_drag_N": float(a.thrust_N - a.drag_N) if ok else np.nan}


def _sweeps(spec: Mapping[str, Sequence[float]], names: Iterable[str]) -> list[Sweep]:
    return [Sweep(n, tuple(spec[n])) for n in names if n in spec and len(spec[n])]


def published_sensitivity(ctx, evaluators: Mapping[str, Any], ts: pd.DataFrame,
                          settings: Mapping[str, Any], paper: Mapping[tuple[Any, str], float],
                          keys: Mapping[str, tuple[Any, str]]) -> pd.DataFrame:
    """The shipped sensitivity table of the published comparison (fast path).

    Parameters
    ----------
    ctx : fwav_ident.simulation.tradespace.Context
        The trade space's context (identified parameters).
    evaluators : dict
        ``{wing: Surrogate}`` of the wings named in ``settings`` (the trade space's tables).
    ts : pandas.DataFrame
        results/sim/tradespace.csv (the capacity of each wing's best endurance, swept there).
    settings : dict
        ``mission.sensitivity`` of config/mission.yaml: ``sweeps`` ({parameter: values}),
        ``lift_wings``, ``endurance_wings``, ``curve_step_V``, ``endurance_step_V`` (a multiple
        of ``curve_step_V``), ``start_s``,
        ``strouhal_targets`` ({lo, hi, n}), ``dropoff_capacities_mAh``.
    paper : dict
        ``{(item, quantity): published value}``.
    keys : dict
        ``{name: (item, quantity)}`` of the comparison rows
        (:data:`fwav_ident.validation.published.KEYS`), with names ``net_<w>``,
        ``capacity_<w>``, ``endurance_<w>``, ``lift_weight_B``, ``weight_B_1300``,
        ``dropoff_<q>``, ``strouhal_opt``, ``lift_opt``.

    Returns
    -------
    pandas.DataFrame
        Columns :data:`SENSITIVITY_COLUMNS`.
    """
    from fwav_ident.simulation import tradespace

    spec = dict(settings.get("sweeps", {}))
    step = float(settings.get("curve_step_V", 0.1))
    start_s = float(settings.get("start_s", 10.0))
    caps = [int(q) for q in ctx.mission["tradespace"]["capacities_mAh"]]
    # only the wings of the trade space (a reduced run may have fewer)
    lift_wings = [w for w in settings.get("lift_wings", ["B", "C"]) if w in evaluators]
    end_wings = [w for w in settings.get("endurance_wings", ["C"]) if w in evaluators]
    drop = [int(q) for q in settings.get("dropoff_capacities_mAh", [800, 900])]
    drop_wing = str(settings.get("dropoff_wing", "B"))
    sweep_wing = str(ctx.mission.get("strouhal_sweep", {}).get("wing", "C"))
    sweep_q = int(ctx.mission.get("strouhal_sweep", {}).get("capacity_mAh", 850))
    t = settings.get("strouhal_targets", {"lo": 0.26, "hi": 0.40, "n": 8})
    targets = np.linspace(float(t["lo"]), float(t["hi"]), int(t["n"]))
    frames = []

    # -- vehicle-level parameters: the trims of the wing's table, missions re-run --------------
    cpu = time.process_time()

    def lap(what):
        nonlocal cpu
        now = time.process_time()
        log.info("sensitivity: %s, %.1f s of CPU", what, now - cpu)
        cpu = now

    curves = {w: lift_curve(ctx, w, evaluators[w], step)
              for w in sorted({*lift_wings, *end_wings})}
    lap(f"max_lift trims of wings {sorted(curves)}")
    end_caps = {}
    for w in end_wings:
        sub = ts[(ts["wing"] == w) & (ts["objective"] == "endurance")]
        sub = sub.dropna(subset=["endurance_s"])
        if len(sub):
            end_caps[w] = int(sub.loc[sub["endurance_s"].idxmax(), "capacity_mAh"])

    # the endurance trims on every k-th node of the max_lift curve (endurance_step_V)
    stride = max(1, int(round(float(settings.get("endurance_step_V", step)) / step)))
    end_curves = {w: (curves[w][0][::stride], curves[w][1][::stride]) for w in end_wings}
    end_cache: dict = {}

    def vehicle_eval(c, parameter, value):
        out = []
        for w in lift_wings:
            s = capacity_scan(c, w, curves[w], caps, start_s,
                              drop if w == drop_wing else ())
            out.append((*keys[f"net_{w}"], "N", s["best_net"]))
            if f"capacity_{w}" in keys:
                out.append((*keys[f"capacity_{w}"], "mAh", s["best_capacity"]))
            if w == "B" and "lift_weight_B" in keys:
                out.append((*keys["lift_weight_B"], "N", s["best_net"] + s["best_weight"]))
            if w == drop_wing:
                out += [(*keys[f"dropoff_{q}"], "s", s["dropoff"].get(q, np.nan)) for q in drop
                        if f"dropoff_{q}" in keys]
        if "weight_B_1300" in keys:
            out.append((*keys["weight_B_1300"], "N", c.weight_N("B", 1300)))
        for w, q in end_caps.items():
            b = best_endurance(lambda cap, c=c, w=w: endurance_at(c, w, evaluators[w], cap,
                                                                   end_curves[w], end_cache),
                               caps, q)
            out.append((*keys[f"endurance_{w}"], "s", b["endurance_s"]))
            if f"end_capacity_{w}" in keys:
                out.append((*keys[f"end_capacity_{w}"], "mAh", b["capacity_mAh"]))
        return out

    frames.append(one_at_a_time(
        vehicle_eval, ctx, _sweeps(spec, ("battery_k_m", "frame_weight", "battery_r0")), "C",
        f"fast path: each wing's max_lift trims over the voltage ({step:g} V nodes) shared by "
        f"its capacities; missions truncated at {start_s:g} s for the net lift; max endurance "
        f"and its capacity by a hill climb over the capacities from the trade space's best "
        f"({step * stride:g} V nodes)", paper))
    lap("battery mass, frame weight and battery resistance sweeps")

    # -- the lower Strouhal bound: the Fig. 13 sweep, optimum over the targets above it --------
    # one sweep over every target (the trims do not depend on the bound); each bound picks the
    # optimum among the targets at or above it
    has_sweep = sweep_wing in evaluators
    sweep = (tradespace.strouhal_sweep(ctx, evaluators[sweep_wing], sweep_wing, sweep_q, targets)
             if has_sweep else None)

    def strouhal_eval(c, parameter, value):
        r = strouhal_optimum(sweep, c.strouhal_bounds[0])
        return [(*keys["strouhal_opt"], "-", r["strouhal"]), (*keys["lift_opt"], "N", r["lift_N"])]

    frames.append(one_at_a_time(
        strouhal_eval, ctx, _sweeps(spec, ("strouhal_floor",)) if has_sweep else [], sweep_wing,
        f"fast path: max-lift trim at each of {len(targets)} Strouhal targets "
        f"{targets[0]:.2f}-{targets[-1]:.2f}, full charge, optimum over those above the bound",
        paper))
    lap("Strouhal sweep")

    # -- wing parameters: the cycle of the baseline's trim point re-solved --------------------
    opt = (strouhal_optimum(sweep, ctx.strouhal_bounds[0])
           if has_sweep else {"point": None})
    starts = {w: capacity_scan(ctx, w, curves[w], caps, start_s) for w in lift_wings}  # cheap
    for w in lift_wings:
        s = starts[w]
        p = s["initial_trim"]
        point = {k: p[k] for k in ("airspeed_m_s", "body_angle_rad", "flap_frequency_Hz",
                                   "amplitude_rad")} if p else None

        def wing_eval(c, parameter, value, w=w, s=s, p=p, point=point):
            out = []
            if point is not None:
                r = point_cycle(c, w, point, float(p["voltage_V"]))
                out.append((*keys[f"net_{w}"], "N", r["lift_N"] - s["best_weight"]))
                out.append((keys[f"net_{w}"][0], f"wing {w} T - D at that trim point", "N",
                            r["thrust_minus_drag_N"]))
            if w == sweep_wing and opt["point"] is not None:
                r = point_cycle(c, w, opt["point"], opt["voltage_V"])
                out.append((*keys["lift_opt"], "N", r["lift_N"]))
            return out

        frames.append(one_at_a_time(
            wing_eval, ctx, _sweeps(spec, ("GJ", "gk_k2")), w,
            f"cycle of the baseline's trim point re-solved with the wing parameter changed "
            f"(not re-trimmed; wing {w})", paper))
    lap("wing parameters at fixed trim points")
    return pd.concat(frames, ignore_index=True)
