"""Propagation of the joint parameter distribution through the vehicle model's fast path.

Two ways that check each other (docs/uncertainty.md, "Propagation"):

- **sampling**: a nested design of ``W`` wing draws x ``S`` servo-and-geartrain draws x ``K``
  battery draws. A wing draw changes every flapping cycle, so it builds its own cycle table; a
  servo-and-geartrain draw re-derives that table without solving a cycle
  (:meth:`~fwav_ident.simulation.bandtable.BandwidthTable.rederive`: the unsaturated reference
  cycles do not depend on the servo, and the geartrain's acceleration power is electrical only)
  and solves its own trim curves (the ``max_lift`` curve in full for a job's first draw and
  warm-started from it for the others, the endurance curves warm-started along the curve,
  :mod:`fwav_ident.uncertainty.warmcurve`); a battery draw changes only the mission's discharge,
  so its missions run on those curves, all battery draws x cases of one set of curves marched
  together (:mod:`fwav_ident.uncertainty.curvemarch`; :func:`run_inner` is the scalar
  reference). ``W = 0`` holds the wing at its fitted values (one table: the trade space's),
  or, with ``wing_with_servo``, draws the wing together with every servo-and-geartrain draw
  (``M = S`` wing-and-servo draws) on the wing's first-order table expansion
  (:mod:`fwav_ident.uncertainty.wingtable`: no cycle solve);
- **linearised**: finite-difference sensitivities of each output to each drawn parameter on the
  same fast path, combined with the covariance, ``var = g^T C g``.

The battery's ``K2`` enters the missions of the battery draws through the capacity scaling
``K1*Q**(-K2)`` exactly; the cycle moment ``<sign(i)|i|**K2>`` stays at the table's (the fitted)
``K2``: a relative error of the rate term of about ``|dK2 * ln(i)|``, below 1e-3 for the fitted
``K2``'s spread.

Everything here is pure computation on loaded parameters and configuration;
:mod:`fwav_ident.pipeline.propagation` does the file I/O.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fwav_ident.simulation import tradespace
from fwav_ident.simulation.bandtable import BandwidthTable
from fwav_ident.simulation.trimtable import solve_curve, voltage_nodes
from fwav_ident.uncertainty.distribution import Block
from fwav_ident.uncertainty.sampler import JointSampler

#: Scalar outputs of one case per draw (``flies``: the vehicle holds its weight at some step).
OUTPUTS = ("max_net_lift_N", "discharge_time_s", "endurance_s", "flies")
#: The trim at full charge (the mission's first step) per draw.
TRIM_OUTPUTS = ("trim_lift_N", "trim_mean_current_A", "trim_airspeed_m_s",
                "trim_flap_frequency_Hz", "trim_amplitude_rad", "trim_body_angle_rad")
_TRIM_FIELDS = {"trim_lift_N": "lift_N", "trim_mean_current_A": "mean_current_A",
                "trim_airspeed_m_s": "airspeed_m_s", "trim_flap_frequency_Hz": "flap_frequency_Hz",
                "trim_amplitude_rad": "amplitude_rad", "trim_body_angle_rad": "body_angle_rad"}
#: Blocks of the outer draws besides the wing's (``wing/<w>``): the servo-and-geartrain draws.
OUTER_BLOCKS = ("servo", "geartrain")
#: Blocks of the inner draws.
INNER_BLOCKS = ("battery",)


def outer_keys(wing: str) -> list[str]:
    """Block keys of an outer draw of wing ``wing``."""
    return [*OUTER_BLOCKS, f"wing/{wing}"]


def context_with(ctx: tradespace.Context, draw: Mapping[str, Mapping[str, float]],
                 wing: str) -> tradespace.Context:
    """``ctx`` with the parameter values of ``draw`` (``{block key: {parameter: value}}``).

    Only parameters the context already holds are replaced (derived ones the model recomputes
    are not in it); the wing's ``GJ_Nm2`` and ``gk_k2`` come from block ``wing/<wing>``.
    """
    def merged(base: Mapping[str, float], key: str) -> dict[str, float]:
        new = draw.get(key) or {}
        return {k: float(new.get(k, v)) for k, v in base.items()}

    wings = {k: dict(v) for k, v in ctx.wing_params.items()}
    wd = draw.get(f"wing/{wing}")
    if wd:
        wings[wing] = {**wings.get(wing, {}),
                       **{k: float(wd[k]) for k in ("GJ_Nm2", "gk_k2") if k in wd}}
    return dataclasses.replace(ctx, servo=merged(ctx.servo, "servo"),
                               geartrain=merged(ctx.geartrain, "geartrain"),
                               battery=merged(ctx.battery, "battery"), wing_params=wings)


@dataclass
class OuterModel:
    """The fast path of one outer draw of one wing: its trim curves over the voltage.

    Attributes
    ----------
    ctx : Context
        The context with the outer draw's values (battery at its fitted values).
    wing : str
    volts : numpy.ndarray
        Descending voltage nodes of the curves. [V]
    curves : dict
        ``{("max_lift", None): [...], ("endurance", capacity): [...]}`` of trims.
    cycle_solves : int
        Cycle solves of the table.
    full_trims : int
        Endurance nodes trimmed in full (the others warm-started).
    lift_full_trims : int
        ``max_lift`` nodes trimmed in full (all of them without a reference curve).
    """

    ctx: tradespace.Context
    wing: str
    volts: np.ndarray
    curves: dict
    cycle_solves: int
    full_trims: int = 0
    lift_full_trims: int = 0


def build_outer(ctx: tradespace.Context, wing: str, capacities: Sequence[int],
                objectives: Sequence[str], v_top: float | None = None,
                table: BandwidthTable | None = None, warm: bool = True,
                lift_reference: Sequence | None = None) -> OuterModel:
    """Surrogate and trim curves of one outer draw (``ctx`` carries its values).

    ``table`` is the draw's cycle table (e.g. a wing draw's table re-derived for the draw's servo
    and geartrain); without it the table is built. ``v_top`` [V] raises the top voltage node
    above the context's full-charge open-circuit voltage (the battery draws' packs may start
    higher); the nodes keep the trade space's step ``mission.trim_curve.voltage_step_V`` and reach
    one step below the cutoff. ``warm`` solves the endurance curves by warm starts along the curve
    (:func:`~fwav_ident.uncertainty.warmcurve.warm_curve`); the ``max_lift`` curve is solved in
    full, or with ``warm`` and ``lift_reference`` (another draw's ``max_lift`` curve on the same
    nodes) warm-started from it (:func:`~fwav_ident.uncertainty.warmcurve.warm_lift_curve`).
    """
    from fwav_ident.uncertainty.warmcurve import warm_curve, warm_lift_curve

    table = tradespace.build_table(ctx, wing) if table is None else table
    sur = tradespace.surrogate(ctx, table, wing)
    lo, hi = tradespace.voltage_range(ctx)
    step = float(ctx.mission.get("trim_curve", {}).get("voltage_step_V", 0.05))
    hi = max(hi, float(v_top)) if v_top is not None else hi
    volts = voltage_nodes(hi, lo - step, step)
    c = ctx.constraints("max_lift", ctx.weight_N(wing, tradespace.REFERENCE_CAPACITY_mAh))
    if warm and lift_reference is not None and len(lift_reference) == len(volts):
        lift, n_lift = warm_lift_curve(sur, ctx.bounds, c, volts, lift_reference, K2=ctx.K2)
    else:
        lift, n_lift = solve_curve(sur, ctx.bounds, c, volts, K2=ctx.K2), len(volts)
    curves: dict = {("max_lift", None): lift}
    n_full = 0
    if "endurance" in objectives:
        prev = None
        for q in capacities:
            c = ctx.constraints("endurance", ctx.weight_N(wing, q))
            if warm:
                res, n = warm_curve(sur, ctx.bounds, c, volts, lift, K2=ctx.K2, first=prev)
                n_full += n
                prev = next((r for r in res if r.objective == "endurance" and r.status == "ok"),
                            prev)
            else:
                res = solve_curve(sur, ctx.bounds, c, volts, K2=ctx.K2, lift_curve=lift)
            curves[("endurance", int(q))] = res
    return OuterModel(ctx=ctx, wing=wing, volts=volts, curves=curves,
                      cycle_solves=int(table.n_solves), full_trims=n_full,
                      lift_full_trims=n_lift)


def run_inner(outer: OuterModel, battery: Mapping[str, float], capacity_mAh: int,
              objective: str, history: list | None = None) -> dict[str, float]:
    """One case's outputs (:data:`OUTPUTS`, :data:`TRIM_OUTPUTS`) for one inner (battery) draw
    on an outer draw's curves; missions without the direct verification solves. With
    ``history`` (a list), the mission's ``(t_s, net_lift_N)`` arrays are appended to it."""
    ctx = tradespace.without_verification(context_with(outer.ctx, {"battery": battery},
                                                       outer.wing))
    c = ctx.constraints(objective, ctx.weight_N(outer.wing, capacity_mAh))
    curve = outer.curves[(objective, None if objective == "max_lift" else int(capacity_mAh))]
    from fwav_ident.uncertainty.warmcurve import FastCurveTrimmer

    rec = tradespace.run_case(ctx, outer.wing, int(capacity_mAh), objective,
                              trimmer=FastCurveTrimmer(outer.volts, curve, c))
    t = rec.get("initial_trim") or {}
    if history is not None:
        h = rec["history"]
        history.append((np.asarray(h["t_s"], dtype=float),
                        np.asarray(h["net_lift_N"], dtype=float)))
    out = {k: float(rec[k]) for k in OUTPUTS if k != "flies"}
    out["endurance_s"] = interpolated_endurance(rec["history"], out["discharge_time_s"],
                                                ctx.settings().dt_s)
    out["flies"] = float(np.isfinite(out["endurance_s"]) and out["endurance_s"] > 0)
    out.update({k: float(t.get(f, np.nan)) for k, f in _TRIM_FIELDS.items()})
    return out


def run_inners(outer: OuterModel, batteries: Sequence[Mapping[str, float]],
               cases: Sequence[tuple[int, str]], histories: list | None = None
               ) -> list[dict[str, float]]:
    """:func:`run_inner` of every battery draw x case on an outer draw's curves, marched
    together (:func:`fwav_ident.uncertainty.curvemarch.march`): one dict per pair, battery-major
    (the draws of ``batteries`` in order, each with the cases ``(capacity_mAh, objective)`` in
    order). With ``histories`` (a list), the ``(t_s, net_lift_N)`` arrays of every pair's
    mission are appended to it in the same order."""
    from fwav_ident.uncertainty.curvemarch import Curves, march

    keys = list(dict.fromkeys((o, None if o == "max_lift" else int(q)) for q, o in cases))
    curves = Curves.from_results(outer.volts, [outer.curves[k] for k in keys])
    index = {k: i for i, k in enumerate(keys)}
    packs, cons, which, dt_s, settings = [], [], [], None, None
    for b in batteries:
        ctx = tradespace.without_verification(context_with(outer.ctx, {"battery": b},
                                                           outer.wing))
        s = ctx.settings()
        if settings is not None and s != settings:
            raise ValueError("run_inners: the battery draws must share the mission settings")
        settings, dt_s = s, s.dt_s
        for q, obj in cases:
            packs.append(ctx.pack(int(q)))
            cons.append(ctx.constraints(obj, ctx.weight_N(outer.wing, int(q))))
            which.append(index[(obj, None if obj == "max_lift" else int(q))])
    if not packs:
        return []
    res = march(curves, which, packs, cons, settings)
    out = []
    for i in range(len(packs)):
        h = res.mission_history(i)
        net = h["net_lift_N"]
        finite = np.isfinite(net)
        r = {"max_net_lift_N": float(np.max(net[finite])) if finite.any() else float("nan"),
             "discharge_time_s": float(res.discharge_time_s[i])}
        r["endurance_s"] = interpolated_endurance(h, r["discharge_time_s"], dt_s)
        r["flies"] = float(np.isfinite(r["endurance_s"]) and r["endurance_s"] > 0)
        started = bool(res.initial) and res.n_steps[i] > 0     # else discharged at the start
        r.update({k: float(res.initial[f][i]) if started else float("nan")
                  for k, f in _TRIM_FIELDS.items()})
        out.append(r)
        if histories is not None:
            histories.append((np.asarray(h["t_s"], dtype=float), np.asarray(net, dtype=float)))
    return out


def interpolated_endurance(history: Mapping[str, Sequence], discharge_time_s: float,
                           dt_s: float) -> float:
    """Flight endurance resolved inside a step: :func:`~fwav_ident.simulation.mission.flying_time`
    with the step at which the vehicle loses (or gains) its weight credited up to the zero
    crossing of the net lift ``L - W``, interpolated linearly between the two steps. [s]

    The trade space's ``endurance_s`` counts whole steps (up to ``dt_s``, 2 s; ``dt_s`` is used
    only for the last step of a mission that did not reach the cutoff); a parameter change that
    moves the crossing by less than a step would not move it, so its band would be falsely zero.
    Only flips of ``flying`` with a sign change of the net lift are interpolated (a flip for
    another reason, e.g. the trim's status, stays on the step).
    """
    from fwav_ident.simulation.mission import flying_time

    base = flying_time(history, discharge_time_s, dt_s)
    fly = np.asarray(history["flying"], dtype=bool)
    net = np.asarray(history["net_lift_N"], dtype=float)
    step = np.diff(np.asarray(history["t_s"], dtype=float))  # the mission's steps vary in length
    for k in range(len(fly) - 1):
        a, b = net[k], net[k + 1]
        if fly[k] == fly[k + 1] or not (np.isfinite(a) and np.isfinite(b)) or a == b:
            continue
        frac = a / (a - b)
        if fly[k] and a >= 0.0 > b:           # loses the weight inside step k
            base -= (1.0 - frac) * step[k]
        elif fly[k + 1] and a < 0.0 <= b:     # gains it inside step k
            base += (1.0 - frac) * step[k]
    return float(base)


def full_charge_voltage(ctx: tradespace.Context, batteries: Iterable[Mapping[str, float]]) -> float:
    """Highest full-charge open-circuit pack voltage over some battery draws. [V]"""
    return max(tradespace.voltage_range(context_with(ctx, {"battery": b}, ""))[1]
               for b in batteries)


@dataclass(frozen=True)
class Design:
    """A nested design: ``draws_wing`` wing draws (0: the wing held at its fitted values) x
    ``draws_servo`` servo-and-geartrain draws x ``draws_battery`` battery draws of the cases
    ``capacities`` x ``objectives`` of the wings ``wings`` (module docstring)."""

    draws_wing: int
    draws_servo: int
    draws_battery: int
    wings: tuple[str, ...]
    capacities: tuple[int, ...]
    objectives: tuple[str, ...]
    wing_with_servo: bool = False

    def __post_init__(self):
        if self.wing_with_servo and self.draws_wing:
            raise ValueError(f"uncertainty.propagation: wing_with_servo draws the wing with the "
                             f"servo; draws_wing must be 0 (got {self.draws_wing})")

    @property
    def n_wing_tables(self) -> int:
        """Cycle tables per wing (one per wing draw; one for a held wing)."""
        return max(self.draws_wing, 1)

    @property
    def n_draws(self) -> int:
        return self.n_wing_tables * self.draws_servo * self.draws_battery

    @property
    def label(self) -> str:
        """``W x S x K`` (``held`` for ``W = 0``; ``M x K`` with the wing drawn with the servo)."""
        if self.wing_with_servo:
            return (f"wing-servo-geartrain {self.draws_servo} (wing table expanded) x battery "
                    f"{self.draws_battery}")
        w = str(self.draws_wing) if self.draws_wing else "held"
        return f"wing {w} x servo-geartrain {self.draws_servo} x battery {self.draws_battery}"

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> Design:
        """From config ``uncertainty.propagation`` over the trade space's cases
        (``mission.tradespace``)."""
        u = dict(config.get("uncertainty") or {})
        p = dict(u.get("propagation") or {})
        if "draws_wing_servo" in p:
            raise ValueError("uncertainty.propagation.draws_wing_servo: replaced by draws_wing "
                             "(cycle tables) and draws_servo (re-derived tables, trim curves)")
        ts = dict((config.get("mission") or {}).get("tradespace") or {})
        ws = bool(p.get("wing_with_servo", False))
        w, s, k = (int(p.get(n, d)) for n, d in (("draws_wing", 0 if ws else 4),
                                                  ("draws_servo", 2), ("draws_battery", 8)))
        if w < 0 or s < 1 or k < 1:
            raise ValueError(f"uncertainty.propagation: draws_wing ({w}) must be >= 0, "
                             f"draws_servo ({s}) and draws_battery ({k}) >= 1")
        return cls(w, s, k, tuple(str(x) for x in p.get("wings", ts.get("wings", ()))),
                   tuple(int(q) for q in p.get("capacities_mAh", ts.get("capacities_mAh", ()))),
                   tuple(str(o) for o in p.get("objectives", ts.get("objectives", ()))), ws)


def nested_draws(sampler: JointSampler, wing: str, design: Design,
                 ) -> tuple[list[dict], list[dict], list[dict]]:
    """The wing, servo-and-geartrain and battery draws of ``wing``.

    All come from the sampler's one unit cube (rows ``0..W-1``, ``0..S-1`` and ``0..K-1`` of
    disjoint columns), so draw ``(w, s, k)`` is the same for every job that asks for it and the
    wings share their servo and battery draws. A held wing (``W = 0``) is one draw at the fitted
    values; with ``design.wing_with_servo`` the wing's block is drawn in the servo-and-geartrain
    draws instead (the same rows of its own columns).
    """
    keys = {b.key for b in sampler.blocks}
    wk = [f"wing/{wing}"] if f"wing/{wing}" in keys else []
    wings = sampler.draws(design.n_wing_tables, only=wk if design.draws_wing else [])
    servos = sampler.draws(design.draws_servo, only=[k for k in OUTER_BLOCKS if k in keys]
                           + (wk if design.wing_with_servo else []))
    batteries = sampler.draws(design.draws_battery, only=[k for k in INNER_BLOCKS if k in keys])
    return wings, servos, batteries


def propagate_wing(ctx: tradespace.Context, wing: str, w: int, wing_draw: Mapping,
                   servo_draws: Sequence[Mapping], battery_draws: Sequence[Mapping],
                   design: Design, table: BandwidthTable | None = None, expansion=None,
                   histories: list | None = None,
                   ) -> tuple[list[dict[str, Any]], dict[str, float]]:
    """Rows ``{wing, capacity_mAh, objective, draw, wing_draw, servo_draw, inner, outputs...}``
    of wing draw ``w``: its table (``table``, e.g. the trade space's for a held wing; else built),
    re-derived for every servo-and-geartrain draw, their curves and every battery draw's missions.
    With ``design.wing_with_servo`` each servo-and-geartrain draw carries its own wing values:
    its table is ``expansion``'s at them
    (:class:`~fwav_ident.uncertainty.wingtable.WingExpansion`; without one, a cycle table is
    built per draw), re-derived for its servo. With ``histories`` (a list), the net lift over
    the discharge of every ``max_lift`` case and draw is appended to it as rows
    ``{wing, capacity_mAh, objective, draw, t_s, net_lift_N}``. Also returns the counts
    ``cycle_solves``, ``full_trims`` (endurance nodes), ``lift_full_trims`` (``max_lift``
    nodes: the first draw's curve in full, the others warm-started from it),
    ``expanded_points`` and the CPU time [s] of the draws' tables (expansion and re-derivation),
    trim curves and missions, ``cpu_tables_s``, ``cpu_curves_s``, ``cpu_missions_s``."""
    key = f"wing/{wing}"
    wctx = context_with(ctx, {key: wing_draw[key]} if key in wing_draw else {}, wing)
    solves, full, n_exp = 0, 0, 0
    if design.wing_with_servo and expansion is not None:
        table = expansion.nominal
    elif table is None or table.n_rederivable == 0:
        # a table saved without the arrays of its references; one that has them for its
        # unsaturated feasible references re-derives those and solves the others on demand
        table = tradespace.build_table(wctx, wing)
        solves = int(table.n_solves)
    batteries = [d.get("battery", {}) for d in battery_draws]
    v_top = full_charge_voltage(wctx, batteries)
    rows = []
    reference, lift_full = None, 0
    cpu = {"tables": 0.0, "curves": 0.0, "missions": 0.0}
    cases = [(int(q), obj) for q in design.capacities for obj in design.objectives]
    for s, sd in enumerate(servo_draws):
        own = (*OUTER_BLOCKS, key) if design.wing_with_servo else OUTER_BLOCKS
        octx = context_with(wctx, {k: sd[k] for k in own if k in sd}, wing)
        solver = tradespace.make_result_solver(octx, octx.wing(wing))
        c0 = time.process_time()
        wt = table
        if design.wing_with_servo and key in sd:
            if expansion is not None:
                wt = expansion.table(sd[key], solver)
                n_exp += int(wt.n_expanded)
            else:
                wt = tradespace.build_table(octx, wing)
                solves += int(wt.n_solves)
        t = wt.rederive(octx.servo, octx.geartrain, solver)
        c1 = time.process_time()
        # the first draw's max_lift curve solved in full, the others warm-started from it
        model = build_outer(octx, wing, design.capacities, design.objectives, v_top=v_top,
                            table=t, lift_reference=reference)
        c2 = time.process_time()
        reference = model.curves[("max_lift", None)] if reference is None else reference
        solves += model.cycle_solves
        full += model.full_trims
        lift_full += model.lift_full_trims
        hist: list | None = [] if histories is not None else None
        outs = iter(run_inners(model, batteries, cases, histories=hist))
        c3 = time.process_time()
        cpu["tables"] += c1 - c0
        cpu["curves"] += c2 - c1
        cpu["missions"] += c3 - c2
        hists = iter(hist or [])
        for k in range(len(batteries)):
            for q, obj in cases:
                d = (w * design.draws_servo + s) * design.draws_battery + k
                rows.append({"wing": wing, "capacity_mAh": q, "objective": obj,
                             "draw": d, "wing_draw": s if design.wing_with_servo else w,
                             "servo_draw": s, "inner": k, **next(outs)})
                if histories is None:
                    continue
                t_s, net = next(hists)
                if obj == "max_lift":
                    histories.extend({"wing": wing, "capacity_mAh": q, "objective": obj,
                                      "draw": d, "t_s": float(a), "net_lift_N": float(b_)}
                                     for a, b_ in zip(t_s, net, strict=True))
    return rows, {"cycle_solves": solves, "full_trims": full, "expanded_points": n_exp,
                  "lift_full_trims": lift_full, **{f"cpu_{k}_s": v for k, v in cpu.items()}}


# ---- linearised propagation ---------------------------------------------------------------

def parameter_moments(blocks: Iterable[Block]) -> tuple[list[tuple[str, str]], np.ndarray,
                                                         np.ndarray]:
    """Drawn parameters ``(block key, name)``, their means and their covariance.

    Normal parts keep their covariance; profile- and prior-drawn parameters enter with their own
    variance, uncorrelated (the linearisation sees their spread, not their shape).
    """
    labels: list[tuple[str, str]] = []
    means: list[float] = []
    blocks_cov = []
    for b in blocks:
        names = list(b.drawn)
        cov = np.zeros((len(names), len(names)))
        mu = np.array([float(b.values.get(n, np.nan)) for n in names])
        idx = {n: i for i, n in enumerate(names)}
        for i, n in enumerate(b.normal):
            for j, n2 in enumerate(b.normal):
                cov[idx[n], idx[n2]] = b.cov[i, j]
            mu[idx[n]] = b.mean[i]
        for n, prof in b.profiles.items():
            mean, sd = prof.moments()
            mu[idx[n]], cov[idx[n], idx[n]] = mean, sd * sd
        for n, pr in b.priors.items():
            u = np.linspace(0.0005, 0.9995, 1000)
            x = pr.inverse_cdf(u)
            mu[idx[n]], cov[idx[n], idx[n]] = float(np.mean(x)), float(np.var(x))
        labels += [(b.key, n) for n in names]
        means += list(mu)
        blocks_cov.append(cov)
    from scipy.linalg import block_diag

    full = block_diag(*blocks_cov) if blocks_cov else np.zeros((0, 0))
    return labels, np.array(means), full


def linearised(evaluate: Callable[[dict], Mapping[str, float]], blocks: Sequence[Block],
               outputs: Sequence[str], step_sd: float | Mapping[str, float] = 1.0,
               forward: Iterable[str] = ()) -> dict[str, Any]:
    """Linearised standard deviation of each output: ``sqrt(g^T C g)``.

    ``g`` are central differences of ``evaluate(draw)`` (``{block key: {parameter: value}}``,
    every parameter present) at the means, with a step of ``step_sd`` standard deviations of each
    parameter (parameters with zero variance are skipped: zero sensitivity weight), ``C`` the
    covariance of :func:`parameter_moments`; ``step_sd`` may be a mapping ``{block key: step}``
    (missing blocks: 1). Parameters of the blocks listed in ``forward`` take
    a forward difference instead (one evaluation instead of two: for the outer blocks of the fast
    path, each evaluation is a cycle table and its trim curves).

    Returns
    -------
    dict
        ``mean`` (outputs at the means), ``std``, ``gradient`` ``{output: {(block, name): dO/dp}}``,
        ``contribution`` ``{output: {(block, name): (g_i sd_i)**2}}`` and ``n_evaluations``.
    """
    labels, mu, cov = parameter_moments(blocks)
    base = {b.key: dict(b.values) for b in blocks}
    for (key, name), v in zip(labels, mu, strict=True):
        base[key][name] = float(v)

    def at(shift: Mapping[tuple[str, str], float]) -> Mapping[str, float]:
        d = {k: dict(v) for k, v in base.items()}
        for (key, name), dv in shift.items():
            d[key][name] += dv
        return evaluate(d)

    f0 = at({})
    sd = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    grad = {o: np.zeros(len(labels)) for o in outputs}
    n_eval = 1
    fwd = set(forward)
    for i, lab in enumerate(labels):
        if sd[i] <= 0:
            continue
        h = (float(step_sd.get(lab[0], 1.0)) if isinstance(step_sd, Mapping)
             else float(step_sd)) * sd[i]
        fp = at({lab: h})
        fm, span = (f0, h) if lab[0] in fwd else (at({lab: -h}), 2 * h)
        n_eval += 1 if lab[0] in fwd else 2
        for o in outputs:
            grad[o][i] = (float(fp[o]) - float(fm[o])) / span
    std = {o: float(np.sqrt(max(grad[o] @ cov @ grad[o], 0.0))) for o in outputs}
    return {"mean": {o: float(f0[o]) for o in outputs}, "std": std,
            "gradient": {o: dict(zip(labels, grad[o], strict=True)) for o in outputs},
            "contribution": {o: dict(zip(labels, (grad[o] * sd) ** 2, strict=True))
                             for o in outputs},
            "n_evaluations": n_eval}
