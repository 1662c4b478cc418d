"""The wing x battery trade space of [Roberts2019, secs. Results, Discussion]: cases, cycle tables and the summary.

A *case* is one wing, one rated capacity and one objective (``max_lift`` or ``endurance``). Its
mission (:mod:`fwav_ident.simulation.mission`) trims continuously on the fast path's surrogate
(:class:`~fwav_ident.simulation.surrogate.Surrogate`): a per-wing
:class:`~fwav_ident.simulation.bandtable.BandwidthTable` on a grid over the trim box (one
reference cycle per node, exact at every voltage where its servo is unsaturated, voltage nodes
below that), interpolated in the trim variables. A flapping cycle depends on the wing, the trim
point and the voltage only, not on the battery capacity or the objective, so the 30 cases of a
wing share one table. The direct path solves the cycle at the exact voltage instead.

Everything here is pure computation on already-loaded parameters and configuration;
:mod:`fwav_ident.pipeline.vehicle` does the file I/O.

References
----------
[Roberts2019, secs. Results, Discussion, Figs. 9-16, Table 2];
docs/equations.md sections 8-11; docs/model-forms.md section 5; docs/mission.md ("Two time scales").
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident.models import battery
from fwav_ident.models.battery_mass import battery_weight
from fwav_ident.models.cycle import CycleInput, cycle_options_from_config, solve_cycle
from fwav_ident.models.wing import Wing
from fwav_ident.progress import progress
from fwav_ident.simulation.bandtable import BandwidthTable
from fwav_ident.simulation.cyclecache import (
    CycleAverages,
    DirectPoints,
    averages_from_result,
)
from fwav_ident.simulation.mission import BatterySpec, MissionSettings, run_mission, step_settings
from fwav_ident.simulation.surrogate import (
    Corrected,
    DirectWithinBandwidth,
    Grid,
    Surrogate,
    correction,
)
from fwav_ident.simulation.trim import VARIABLES, TrimBounds, TrimConstraints, trim
from fwav_ident.simulation.trimtable import CurveTrimmer, solve_curve, voltage_nodes
from fwav_ident.vehicle_config import empty_weight_N, wing_from_config

#: Pack mass law when config ``mission.battery_mass`` omits a constant (docs/equations.md
#: section 3.5): ``m_0`` [kg] and ``k_m`` [kg/(mA h)].
BATTERY_MASS_DEFAULTS = {"m_0_kg": 0.002, "k_m_kg_per_mAh": 5.5e-5}

#: Columns of results/sim/tradespace.csv (docs/data-contract.md section 5), in order.
TRADESPACE_COLUMNS = ("wing", "capacity_mAh", "objective", "max_net_lift_N", "discharge_time_s",
                      "endurance_s", "strouhal_min", "strouhal_max", "wing_basis")


@dataclass(frozen=True)
class Context:
    """Everything a vehicle simulation needs, loaded once.

    Attributes
    ----------
    servo, geartrain, battery : dict
        Parameter values of the fitted models (``paramfile.values``).
    n_s : int
        Cells in series.
    vehicle : dict
        The ``vehicle`` mapping of config/vehicle.yaml.
    mission : dict
        The ``mission`` mapping of config/mission.yaml.
    wing_params : dict
        ``{wing: {"GJ_Nm2": ..., "gk_k2": ..., "EI_Nm2": ...}}``: the identified wing parameters
        (``results/params/wing/<wing>.json``, docs/model-forms.md section 6). A wing absent here
        keeps its config values (``wing_not_identified``).
    wing_bases : dict
        ``{wing: basis}`` of the wings of ``wing_params``: ``identified`` (a bench fit, the
        default) or ``flight_calibrated`` (calibrated on flight cruise segments).
    """

    servo: Mapping[str, float]
    geartrain: Mapping[str, float]
    battery: Mapping[str, float]
    n_s: int
    vehicle: Mapping[str, Any]
    mission: Mapping[str, Any]
    wing_params: Mapping[str, Mapping[str, float]] = field(default_factory=dict)
    wing_bases: Mapping[str, str] = field(default_factory=dict)

    @property
    def bounds(self) -> TrimBounds:
        return TrimBounds.from_config(self.mission["trim"])

    @property
    def strouhal_axis(self) -> tuple[float, float] | None:
        """The surrogate's commanded-Strouhal domain (``mission.surrogate.strouhal_domain`` with
        ``airspeed_axis: strouhal``), ``None`` for an airspeed axis. [-]"""
        s = self.mission["surrogate"]
        if str(s.get("airspeed_axis", "airspeed")) != "strouhal":
            return None
        lo, hi = s["strouhal_domain"]
        return float(lo), float(hi)

    @property
    def grid(self) -> Grid:
        """The surrogate grid of an airspeed axis (the same for every wing); a Strouhal axis
        depends on the wing (:meth:`wing_grid`)."""
        if self.strouhal_axis is not None:
            raise ValueError("surrogate grid on a Strouhal axis: it depends on the wing's "
                             "semispan, use Context.wing_grid(wing)")
        return Grid.from_config(self.bounds, self.mission["surrogate"]["nodes"],
                                frequency_power=self.frequency_power)

    def wing_grid(self, name: str | None) -> Grid:
        """The surrogate grid of wing ``name`` (:class:`Grid`; on a Strouhal axis its nodes'
        airspeeds follow the wing's tip excursion ``2 R cos(phi_mean)``)."""
        st = self.strouhal_axis
        if st is None:
            return self.grid
        if name is None:
            raise ValueError("surrogate grid on a Strouhal axis: the wing is needed")
        mean = float(self.bounds.fixed.get("mean_angle_rad", 0.0))
        e = 2.0 * float(self.wing(name).semispan_m) * float(np.cos(mean))
        return Grid.from_config(self.bounds, self.mission["surrogate"]["nodes"], st, e,
                                frequency_power=self.frequency_power)

    @property
    def frequency_power(self) -> float:
        """``p`` of ``mission.surrogate.frequency_power`` (default 1): the surrogate's frequency
        nodes uniform in ``f^p`` (``ln f`` for 0), closer together at low frequency for
        ``p < 1``. [-]"""
        return float(self.mission.get("surrogate", {}).get("frequency_power", 1.0))

    @property
    def K2(self) -> float:
        return float(self.battery["K2"])

    def wing_identified(self, name: str) -> bool:
        """Whether wing ``name`` carries identified parameters (else its config values)."""
        return name in self.wing_params

    def wing_basis(self, name: str) -> str:
        """``identified``, ``flight_calibrated`` or ``wing_not_identified`` (config values)."""
        if name not in self.wing_params:
            return "wing_not_identified"
        return str(self.wing_bases.get(name, "identified"))

    def wing(self, name: str, stiffness_factor: float = 1.0) -> Wing:
        w = wing_from_config(name, dict(self.vehicle))
        p = self.wing_params.get(name, {})
        w = dataclasses.replace(w, GJ_Nm2=float(p.get("GJ_Nm2", w.GJ_Nm2)),
                                EI_root_Nm2=float(p.get("EI_Nm2", w.EI_root_Nm2)))
        if stiffness_factor != 1.0:
            w = dataclasses.replace(w, EI_root_Nm2=w.EI_root_Nm2 * stiffness_factor)
        return w

    def cycle_options(self, wing: str | None = None, **overrides) -> dict:
        """Cycle-solver options; with ``wing``, its identified stall lag ``gk_k2``."""
        ov = {**dict(self.mission.get("cycle_overrides", {})), **overrides}
        opt = cycle_options_from_config(dict(self.vehicle), **ov)
        k2 = self.wing_params.get(wing, {}).get("gk_k2") if wing is not None else None
        if k2 is not None:
            opt["aero"] = {**opt["aero"], "gk_k2": float(k2)}
        return opt

    def weight_N(self, wing_name: str, capacity_mAh: float) -> float:
        """Vehicle weight with the wing and the modelled battery. [N]"""
        m = self.mission.get("battery_mass", {})
        g = float(self.vehicle.get("body", {}).get("gravity_m_s2", 9.80665))
        d = BATTERY_MASS_DEFAULTS
        wb = battery_weight(capacity_mAh, gravity=g, m_0=float(m.get("m_0_kg", d["m_0_kg"])),
                            k_m=float(m.get("k_m_kg_per_mAh", d["k_m_kg_per_mAh"])))
        return float(empty_weight_N(self.wing(wing_name), dict(self.vehicle)) + wb)

    def pack(self, capacity_mAh: float) -> BatterySpec:
        return BatterySpec.from_values(self.battery, Q_Ah=capacity_mAh / 1000.0, n_s=self.n_s,
                                       cutoff_V_per_cell=float(self.mission.get("cutoff_V_per_cell", 3.0)),
                                       soc0=float(self.mission.get("initial_soc", 1.0)))

    @property
    def strouhal_bounds(self) -> tuple[float, float]:
        """``mission.strouhal_bounds`` (default 0.3-0.4, [Roberts2019]). [-]"""
        lo, hi = self.mission.get("strouhal_bounds", (0.3, 0.4))
        return float(lo), float(hi)

    def constraints(self, objective: str, weight_N: float, bounds=None) -> TrimConstraints:
        lo, hi = bounds or self.strouhal_bounds
        return TrimConstraints(objective, weight_N, float(lo), float(hi),
                               float(self.mission.get("thrust_tol_N", 1e-3)),
                               float(self.mission.get("thrust_tol_N", 1e-3)))

    def settings(self, bench: bool = False, max_time_s: float | None = None) -> MissionSettings:
        m = self.mission
        return step_settings(MissionSettings(
            dt_s=float(m.get("dt_s", 2.0)),
            max_time_s=float(max_time_s or m.get("max_time_s", 7200.0)), bench=bench,
            verify_move=float(m.get("surrogate", {}).get("verify_move", 0.05))), m)

    @property
    def voltage_step_V(self) -> float:
        return float(self.mission.get("surrogate", {}).get("voltage_step_V", 0.3))

    @property
    def min_ratio(self) -> float:
        return float(self.cycle_options()["min_amplitude_ratio"])


def make_result_solver(ctx: Context, wing: Wing, **option_overrides):
    """``solve(point, voltage_V) -> CycleResult`` with the fitted servo and geartrain."""
    opt = ctx.cycle_options(wing.name, **option_overrides)

    def solve(point: Mapping[str, float], voltage_V: float):
        # a diverging cycle overflows inside the strip model; it comes back non-finite or
        # unconverged and the trim rejects it, so the floating-point warnings are silenced here
        with np.errstate(all="ignore"):
            return solve_cycle(CycleInput(voltage_V=float(voltage_V), **point), wing,
                               dict(ctx.servo), dict(ctx.geartrain), opt)

    return solve


def make_solver(ctx: Context, wing: Wing, **option_overrides):
    """``solve(point, voltage_V) -> CycleAverages`` with the fitted servo and geartrain."""
    solve_result = make_result_solver(ctx, wing, **option_overrides)

    def solve(point: Mapping[str, float], voltage_V: float) -> CycleAverages:
        return averages_from_result(solve_result(point, voltage_V), ctx.K2)

    return solve


def voltage_range(ctx: Context) -> tuple[float, float]:
    """``(cutoff, full-charge open-circuit voltage)`` of the pack. [V]"""
    ocv = {k: v for k, v in ctx.battery.items() if k.startswith("ocv_")}
    v_max = ctx.n_s * float(battery.open_circuit_voltage(1.0, **ocv))
    return ctx.n_s * float(ctx.mission.get("cutoff_V_per_cell", 3.0)), v_max


def within_bandwidth(ctx: Context) -> bool:
    """Whether the trim admits only commands the servo follows (``mission.surrogate.command``)."""
    return str(ctx.mission.get("surrogate", {}).get("command", "within_bandwidth")) \
        == "within_bandwidth"


def new_table(ctx: Context, wing: Wing, within: bool | None = None,
              **option_overrides) -> BandwidthTable:
    """An empty fast-path table of one wing.

    Within-bandwidth trims (``mission.surrogate.command: within_bandwidth``, shipped): reference
    cycles at ``reference_factor`` (2) times the full-charge open-circuit voltage, where the servo
    follows every command of the box; each node's exact unsaturated cycle and its saturation
    voltage are all the surrogate needs. Otherwise (``saturating``): reference cycles at the
    full-charge voltage and every node solved down to the cutoff below its ``V_sat`` (no pruning:
    the surrogate interpolates between nodes, so an inadmissible node still carries the values
    its neighbours need). ``within`` overrides the configured choice (the bench mission, which
    flaps at a fixed command, uses the saturating table).
    """
    v_ref = voltage_range(ctx)[1]
    if within_bandwidth(ctx) if within is None else within:
        v_ref *= float(ctx.mission.get("surrogate", {}).get("reference_factor", 2.0))
    return BandwidthTable(make_result_solver(ctx, wing, **option_overrides), ctx.K2, ctx.servo,
                          reference_V=v_ref, voltage_step_V=ctx.voltage_step_V)


def nodes(grid: Grid) -> list[tuple[tuple[int, ...], dict[str, float]]]:
    """Every (key, point) of the surrogate grid."""
    return [(k, grid.point(k)) for k in grid.keys]


def build_table(ctx: Context, wing_name: str, *, stream=None) -> BandwidthTable:
    """The fast path's table of one wing: its reference cycles (within-bandwidth trims), or
    filled down to one node step below the cutoff (saturating trims). A one-line progress of
    the reference cycles goes to ``stream`` (default: standard error, i.e. the job's log)."""
    table = new_table(ctx, ctx.wing(wing_name))
    if within_bandwidth(ctx):
        points = list(nodes(ctx.wing_grid(wing_name)))
        for key, point in progress(points, f"cycle table wing {wing_name}", unit="cycles",
                                   stream=stream):
            table.entry(key, point)
    else:
        table.fill(nodes(ctx.wing_grid(wing_name)), voltage_range(ctx)[0] - ctx.voltage_step_V)
    return table


def surrogate(ctx: Context, table: BandwidthTable, wing_name: str | None = None) -> Surrogate:
    """The surrogate of a wing's table on the configured grid (``wing_name`` needed on a
    Strouhal axis, :meth:`Context.wing_grid`)."""
    return Surrogate(table, ctx.wing_grid(wing_name), ctx.servo, ctx.min_ratio,
                     str(ctx.mission["surrogate"].get("method", "linear")),
                     within_bandwidth=within_bandwidth(ctx))


def without_verification(ctx: Context) -> Context:
    """``ctx`` with the missions' direct verification solves off (``mission.surrogate.verify``):
    for runs that read differences between missions (sensitivity, parameter draws); the trade
    space itself verifies."""
    m = dict(ctx.mission)
    m["surrogate"] = {**dict(m.get("surrogate", {})), "verify": False}
    return dataclasses.replace(ctx, mission=m)


def direct_points(ctx: Context, wing_name: str):
    """The direct path's points evaluator of one wing (the within-bandwidth trim's: each point's
    cycle solved at the reference voltage, exact at every voltage above its ``V_sat``)."""
    if within_bandwidth(ctx):
        return DirectWithinBandwidth(new_table(ctx, ctx.wing(wing_name)), ctx.servo,
                                     ctx.bounds.fixed, ctx.min_ratio)
    return DirectPoints(make_result_solver(ctx, ctx.wing(wing_name)), ctx.K2, ctx.bounds.fixed,
                        ctx.min_ratio)


class Corrector:
    """Model management of the fast path at a failed verification (``run_mission``,
    ``corrector``): the shift of the wing's surrogate to the exact within-bandwidth values at a
    point (one cycle solve, its exact ``V_sat``), and the trim on the shifted surrogate."""

    def __init__(self, ctx: Context, evaluator, constraints: TrimConstraints):
        self.ctx, self.ev, self.c = ctx, evaluator, constraints
        self.exact = DirectWithinBandwidth(evaluator.table, ctx.servo, ctx.bounds.fixed,
                                           ctx.min_ratio)

    def shift(self, point: Mapping[str, float], voltage_V: float) -> dict[str, float]:
        """Exact-minus-surrogate differences at ``point`` and ``voltage_V`` [V]."""
        return correction(self.ev, self.exact, [point[n] for n in VARIABLES], voltage_V)

    def trim(self, voltage_V: float, shift: Mapping[str, float], start: Mapping[str, float]):
        """The trim at ``voltage_V`` [V] on the surrogate shifted by ``shift``, from ``start``."""
        return trim(Corrected(self.ev, shift), self.ctx.bounds, self.c, voltage_V, K2=self.ctx.K2,
                    starts=[[start[n] for n in VARIABLES]])


def run_case(ctx: Context, wing_name: str, capacity_mAh: float, objective: str,
             evaluator=None, max_time_s: float | None = None, trimmer=None,
             corrector_evaluator=None) -> dict[str, Any]:
    """Run one trade-space case and return its record (summary, history, initial trim).

    Parameters
    ----------
    ctx : Context
    wing_name : str
    capacity_mAh : float
        Rated capacity. [mA h]
    objective : str
        ``max_lift`` or ``endurance``.
    evaluator : callable, optional
        The points evaluator (a :class:`~fwav_ident.simulation.surrogate.Surrogate` for the fast
        path, whose trimmed points are then verified by direct solves at each accepted trim
        change); by default the direct path (a cycle solved for every point of every trim).
    max_time_s : float, optional
        Truncate the mission (tests, benchmarks). [s]
    trimmer : callable, optional
        Trims tabulated over the voltage (:class:`~fwav_ident.simulation.trimtable.CurveTrimmer`,
        see :func:`wing_cases`) in place of a trim on ``evaluator`` at every step.
    corrector_evaluator : Surrogate, optional
        With ``trimmer``: the surrogate the curves were trimmed on; a verification beyond the
        stated error then re-trims on it shifted to the exact values (:class:`Corrector`,
        ``mission.surrogate.correct``).
    """
    weight = ctx.weight_N(wing_name, capacity_mAh)
    verify = None
    if trimmer is not None:
        if ctx.mission.get("surrogate", {}).get("verify", True):
            verify = make_solver(ctx, ctx.wing(wing_name))
    elif evaluator is None:
        evaluator = direct_points(ctx, wing_name)
    elif ctx.mission.get("surrogate", {}).get("verify", True):
        verify = make_solver(ctx, ctx.wing(wing_name))
    settings = ctx.settings(max_time_s=max_time_s)
    if trimmer is not None:
        # interpolated trims move smoothly with the voltage: verified at each new active set and
        # at moves of more than mission.trim_curve.verify_move of a range
        settings = dataclasses.replace(settings, verify_move=float(
            ctx.mission.get("trim_curve", {}).get("verify_move", 0.25)))
    constraints = ctx.constraints(objective, weight)
    corrector = None
    if (verify is not None and corrector_evaluator is not None
            and ctx.mission.get("surrogate", {}).get("correct", False)):
        corrector = Corrector(ctx, corrector_evaluator, constraints)
    res = run_mission(evaluator, ctx.pack(capacity_mAh), ctx.bounds, constraints, settings,
                      verify=verify, trimmer=trimmer, corrector=corrector)
    h = res.history
    checked = np.asarray(h["verified"], dtype=bool)
    ver = {"n_verified": int(checked.sum()),
           "verify_max_lift_rel": float(np.max(np.abs(np.asarray(h["verify_lift_rel"])[checked])))
           if checked.any() else float("nan"),
           "verify_max_current_rel": float(np.max(np.abs(np.asarray(
               h["verify_current_rel"])[checked]))) if checked.any() else float("nan")}
    basis = ctx.wing_basis(wing_name)
    return {"wing": wing_name, "capacity_mAh": int(capacity_mAh), "objective": objective,
            "wing_basis": basis, **res.summary(weight), "first_grounded_s": res.first_grounded_s,
            "end_reason": res.end_reason, "n_steps": res.n_steps,
            "n_evaluations": res.n_evaluations, "cycle_solves": getattr(evaluator, "n_solves", None),
            "wall_time_s": res.wall_time_s, "initial_trim": res.initial_trim, **ver,
            "history": res.history}


#: Capacity whose weight scales the objective of a wing's shared ``max_lift`` curve (the argmax
#: does not depend on the weight). [mA h]
REFERENCE_CAPACITY_mAh = 1000


def curve_nodes(ctx: Context) -> np.ndarray:
    """Descending voltage nodes of the trim curves (``mission.trim_curve.voltage_step_V``). [V]"""
    lo, hi = voltage_range(ctx)
    step = float(ctx.mission.get("trim_curve", {}).get("voltage_step_V", 0.05))
    return voltage_nodes(hi, lo - step, step)


def wing_curves(ctx: Context, wing_name: str, evaluator, capacities, objectives):
    """The trim curves of one wing: ``{("max_lift", None): [...], ("endurance", q): [...]}``.

    One ``max_lift`` curve serves every capacity; ``endurance`` has one per capacity (its weight),
    which takes the ``max_lift`` node wherever that one cannot hold the weight.
    """
    volts = curve_nodes(ctx)
    out = {}
    lift = None
    scans: dict = {}          # the coarse scan at each node, shared by the wing's curves
    if "max_lift" in objectives or "endurance" in objectives:
        c = ctx.constraints("max_lift", ctx.weight_N(wing_name, REFERENCE_CAPACITY_mAh))
        lift = solve_curve(evaluator, ctx.bounds, c, volts, K2=ctx.K2, scans=scans)
    if "max_lift" in objectives:
        out[("max_lift", None)] = lift
    if "endurance" in objectives:
        for q in capacities:
            c = ctx.constraints("endurance", ctx.weight_N(wing_name, q))
            out[("endurance", int(q))] = solve_curve(evaluator, ctx.bounds, c, volts, K2=ctx.K2,
                                                     lift_curve=lift, scans=scans)
    return volts, out


def wing_cases(ctx: Context, wing_name: str, evaluator, capacities, objectives,
               max_time_s: float | None = None) -> list[dict[str, Any]]:
    """Every case of one wing on the fast path: trim curves over the voltage, then the missions.

    Parameters
    ----------
    ctx : Context
    wing_name : str
    evaluator : callable
        The wing's surrogate (:func:`surrogate`).
    capacities : sequence of int
        Rated capacities. [mA h]
    objectives : sequence of str
    max_time_s : float, optional
        Truncate the missions. [s]

    Returns
    -------
    list of dict
        The records of :func:`run_case`, in the order capacities x objectives, each with the
        number of voltage nodes and the node step of its curve.
    """
    volts, curves = wing_curves(ctx, wing_name, evaluator, capacities, objectives)
    step = float(volts[0] - volts[1]) if len(volts) > 1 else float("nan")
    records = []
    for q in capacities:
        for obj in objectives:
            c = ctx.constraints(obj, ctx.weight_N(wing_name, q))
            res = curves[(obj, None if obj == "max_lift" else int(q))]
            rec = run_case(ctx, wing_name, q, obj, max_time_s=max_time_s,
                           trimmer=CurveTrimmer(volts, res, c), corrector_evaluator=evaluator)
            rec.update(trim_curve_nodes=len(volts), trim_curve_step_V=step,
                       cycle_solves=getattr(evaluator, "n_solves", None))
            records.append(rec)
    return records


def collect(records: list[Mapping[str, Any]]) -> pd.DataFrame:
    """The trade-space table with exactly the contract's columns, sorted by wing, capacity, objective."""
    rows = [{c: r[c] for c in TRADESPACE_COLUMNS} for r in records]
    df = pd.DataFrame(rows, columns=list(TRADESPACE_COLUMNS))
    return df.sort_values(["wing", "capacity_mAh", "objective"], kind="stable").reset_index(drop=True)


def table2(records: list[Mapping[str, Any]]) -> pd.DataFrame:
    """Recommended initial conditions for maximum lift (analogue of [Roberts2019, Table 2]), one row per wing.

    For each wing the ``max_lift`` case with the largest net lift over its discharge is chosen and
    its trim at the start of the mission reported ([Roberts2019, sec. Discussion]: "targets for flight at the start").
    """
    out = []
    for wing in sorted({r["wing"] for r in records}):
        cases = [r for r in records if r["wing"] == wing and r["objective"] == "max_lift"
                 and r.get("initial_trim")]
        if not cases:
            continue
        best = max(cases, key=lambda r: -np.inf if r["max_net_lift_N"] is None
                   or not np.isfinite(r["max_net_lift_N"]) else r["max_net_lift_N"])
        t = best["initial_trim"]
        out.append({"wing": wing, "capacity_mAh": best["capacity_mAh"],
                    "max_net_lift_N": best["max_net_lift_N"], "weight_N": best["weight_N"],
                    "voltage_V": t["voltage_V"], "airspeed_m_s": t["airspeed_m_s"],
                    "body_angle_rad": t["body_angle_rad"], "tail_angle_rad": t["tail_angle_rad"],
                    "flap_frequency_Hz": t["flap_frequency_Hz"], "amplitude_rad": t["amplitude_rad"],
                    "achieved_amplitude_rad": t["achieved_amplitude_rad"],
                    "strouhal": t["strouhal"], "lift_N": t["lift_N"],
                    "mean_current_A": t["mean_current_A"], "mean_power_W": t["mean_power_W"]})
    return pd.DataFrame(out)


def strouhal_sweep(ctx: Context, evaluator, wing_name: str, capacity_mAh: float,
                   targets) -> pd.DataFrame:
    """Maximum lift trimmed at each Strouhal target at full charge (cf. [Roberts2019], Fig. 13).

    The continuous trim is solved with ``St`` held at the target (both Strouhal bounds equal to
    it), at the loaded full-charge voltage of the trim's own current; the trim at the previous
    target is one more start (the sweep follows a branch of optima instead of jumping between
    coarse starts).
    """
    pack = ctx.pack(capacity_mAh)
    weight = ctx.weight_N(wing_name, capacity_mAh)
    v0 = pack.voltage(pack.soc0, 0.0, 0.0)
    rows = []
    prev: list = []
    for st in targets:
        c = ctx.constraints("max_lift", weight, (float(st), float(st)))
        res = trim(evaluator, ctx.bounds, c, v0, K2=ctx.K2, starts=prev)
        v = pack.voltage(pack.soc0, 0.0, res.averages.mean_current_A)
        res = trim(evaluator, ctx.bounds, c, v, K2=ctx.K2, starts=[res.x, *prev])
        if res.status in ("ok", "below_weight"):
            prev = [res.x]
        a = res.averages
        ok = res.status in ("ok", "below_weight")
        rows.append({"strouhal_target": float(st), "strouhal": a.strouhal if ok else np.nan,
                     "lift_N": a.lift_N if ok else np.nan, "weight_N": weight,
                     "feasible": ok, "status": res.status, "active": "+".join(res.active),
                     "voltage_V": v,
                     **{k: res.point[k] for k in ("airspeed_m_s", "body_angle_rad",
                                                  "flap_frequency_Hz", "amplitude_rad")}})
    return pd.DataFrame(rows)


def bench_mission(ctx: Context, wing_name: str, capacity_mAh: float) -> dict[str, Any]:
    """Stationary flapping at the bench command until the voltage cutoff (docs/model-forms.md section 5)."""
    b = ctx.mission.get("bench", {})
    point = {"airspeed_m_s": 0.0, "body_angle_rad": 0.0, "tail_angle_rad": 0.0,
             "flap_frequency_Hz": float(b.get("flap_frequency_Hz", 4.0)),
             "amplitude_rad": float(b.get("amplitude_rad", 0.436)),
             "mean_angle_rad": float(b.get("mean_angle_rad", 0.0))}
    # structure: "rigid" by default, because the flexible structures feather to ~80 deg of tip
    # twist at zero airspeed (docs/vehicle-model.md); config mission.bench.structure selects another
    table = new_table(ctx, ctx.wing(wing_name), within=False, mode="bench",
                      structure=str(b.get("structure", "rigid")))
    res = run_mission(table, ctx.pack(capacity_mAh), None, ctx.constraints("max_lift", 0.0),
                      ctx.settings(bench=True), bench_point=point)
    i = np.asarray(res.history["mean_current_A"], dtype=float)
    return {"wing": wing_name, "capacity_mAh": int(capacity_mAh), "point": point,
            "discharge_time_s": res.discharge_time_s, "end_reason": res.end_reason,
            "mean_current_A": float(np.mean(i)) if i.size else float("nan"),
            "cycle_solves": table.n_solves, "history": res.history}


def bending_cases(ctx: Context, evaluator, wing_name: str, capacity_mAh: float, strouhal: float,
                  factors) -> list[dict[str, Any]]:
    """Spar bending over span and cycle for several stiffness factors (analogue of [Roberts2019, Fig. 14]).

    The trim point is the maximum-lift trim at full charge at the Strouhal target ``strouhal``
    for the material stiffness (the whole band if the target is infeasible); each factor then
    re-solves that point with ``EI`` scaled.
    """
    pack = ctx.pack(capacity_mAh)
    weight = ctx.weight_N(wing_name, capacity_mAh)
    v0 = pack.voltage(pack.soc0, 0.0, 0.0)
    res = trim(evaluator, ctx.bounds, ctx.constraints("max_lift", weight, (strouhal, strouhal)),
               v0, K2=ctx.K2)
    if res.status not in ("ok", "below_weight"):
        res = trim(evaluator, ctx.bounds, ctx.constraints("max_lift", weight), v0, K2=ctx.K2)
    point = res.point
    v = pack.voltage(pack.soc0, 0.0, res.averages.mean_current_A)
    out = []
    for f in factors:
        with np.errstate(all="ignore"):
            r = solve_cycle(CycleInput(voltage_V=v, **point), ctx.wing(wing_name, f), dict(ctx.servo),
                            dict(ctx.geartrain), ctx.cycle_options(wing_name, structure="fd"))
        out.append({"stiffness_factor": float(f), "point": point, "voltage_V": v,
                    "lift_N": r.lift_N, "strouhal": r.strouhal, "feasible": r.feasible,
                    "converged": r.converged,
                    "t_s": np.asarray(r.t_s), "y_m": None if r.bending_y_m is None
                    else np.asarray(r.bending_y_m),
                    "bending_m": None if r.bending_m is None else np.asarray(r.bending_m),
                    "semispan_m": ctx.wing(wing_name).semispan_m})
    return out
