"""The wing's cycle tables in its parameters: a first-order expansion from finite-difference tables.

A wing parameter (``GJ_Nm2``, ``gk_k2``) changes every flapping cycle, so a wing draw would need
its own cycle table (one solve per grid point). Instead, per wing, one table per varied wing
parameter stepped by ``h_j`` (``uncertainty.wing_steps.step_sd`` standard deviations, default 1)
is built once (rule ``uncertainty_wing_steps``), beside the trade space's table at the fitted
values; a wing draw's table is then the expansion ``T0 + sum_j (p_j - p0_j)/h_j (T_j - T0)``
(:meth:`~fwav_ident.simulation.bandtable.BandwidthTable.expanded`), which costs no cycle solve.
The same step tables are the attribution's forward differences of the wing parameters
(docs/uncertainty.md sections 4 and 5), so the two share them.

Where the expansion is not used: a wing drawn from a prior over its bounds (a wing without
identification: its spread is the bounds', far outside a first-order range) keeps one cycle table
per draw; a point at a feasibility edge of the parameters is solved exactly in every draw.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from fwav_ident.simulation import tradespace
from fwav_ident.simulation.bandtable import BandwidthTable
from fwav_ident.uncertainty.distribution import Block

#: Wing parameters the vehicle model reads from a wing's block.
WING_PARAMETERS = ("GJ_Nm2", "gk_k2")


def step_parameters(block: Block, step_sd: float = 1.0) -> dict[str, float] | None:
    """``{parameter: step}`` of the wing parameters with a positive spread in ``block`` [their
    units]: ``step_sd`` standard deviations (the normal part's, or a profile's); ``None`` when
    one is drawn from a prior over its bounds (no expansion for that wing)."""
    from fwav_ident.uncertainty.propagation import parameter_moments

    if any(n in block.priors for n in WING_PARAMETERS):
        return None
    labels, _, cov = parameter_moments([block])
    sd = {n: float(np.sqrt(max(cov[i, i], 0.0))) for i, (_, n) in enumerate(labels)}
    return {n: float(step_sd) * sd[n] for n in WING_PARAMETERS if sd.get(n, 0.0) > 0}


def stepped(ctx: tradespace.Context, wing: str, name: str, h: float) -> tradespace.Context:
    """``ctx`` with wing parameter ``name`` of ``wing`` moved by ``h``."""
    from fwav_ident.uncertainty.propagation import context_with

    v = wing_values(ctx, wing)[name]
    return context_with(ctx, {f"wing/{wing}": {name: v + float(h)}}, wing)


@dataclass
class WingExpansion:
    """The cycle table of one wing as a first-order function of its parameters.

    Attributes
    ----------
    nominal : BandwidthTable
        The table at ``base`` (the trade space's).
    base : dict
        Wing parameter values of ``nominal`` ``{name: value}``.
    steps : dict
        ``{name: (h, table)}``: the table with ``name`` moved by ``h`` [its unit].
    """

    nominal: BandwidthTable
    base: dict[str, float]
    steps: dict[str, tuple[float, BandwidthTable]] = field(default_factory=dict)

    def weights(self, values: Mapping[str, float]) -> list[float]:
        """``(p_j - p0_j) / h_j`` of every step parameter (a missing value: 0)."""
        return [(float(values.get(n, self.base[n])) - self.base[n]) / h
                for n, (h, _) in self.steps.items()]

    def table(self, values: Mapping[str, float], solve=None) -> BandwidthTable:
        """The expanded table at wing values ``values``; the nominal table itself where every
        weight is zero. ``solve`` (the cycle solver at ``values``) solves the points left out."""
        w = self.weights(values)
        if not any(w):
            return self.nominal
        return self.nominal.expanded([t for _, t in self.steps.values()], w, solve)

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The step tables and their steps (not the nominal table, saved by the trade space)."""
        names = list(self.steps)
        out = {"step_names": np.array(names), "step_h": np.array([self.steps[n][0] for n in names]),
               "step_base": np.array([self.base[n] for n in names])}
        for j, n in enumerate(names):
            out.update({f"t{j}__{k}": v for k, v in self.steps[n][1].to_arrays().items()})
        return out

    @classmethod
    def from_arrays(cls, nominal: BandwidthTable, arrays: Mapping[str, np.ndarray]
                    ) -> WingExpansion:
        """Rebuild from :meth:`to_arrays` and the nominal table."""
        names = [str(n) for n in arrays["step_names"]]
        steps = {}
        for j, n in enumerate(names):
            pre = f"t{j}__"
            t = BandwidthTable.from_arrays({k[len(pre):]: v for k, v in arrays.items()
                                            if k.startswith(pre)})
            steps[n] = (float(arrays["step_h"][j]), t)
        return cls(nominal, {n: float(b) for n, b in zip(names, arrays["step_base"], strict=True)},
                   steps)


def wing_values(ctx: tradespace.Context, wing: str) -> dict[str, float]:
    """The context's ``GJ_Nm2`` and ``gk_k2`` of ``wing``."""
    return {"GJ_Nm2": float(ctx.wing(wing).GJ_Nm2),
            "gk_k2": float(ctx.cycle_options(wing)["aero"]["gk_k2"])}


def build_expansion(ctx: tradespace.Context, wing: str, steps: Mapping[str, float],
                    nominal: BandwidthTable | None = None) -> WingExpansion:
    """The step tables of ``wing`` (one cycle table per entry of ``steps`` ``{name: h}``) around
    the context's values; ``nominal`` is the table at those values (built when absent)."""
    nominal = tradespace.build_table(ctx, wing) if nominal is None else nominal
    tables = {n: (float(h), tradespace.build_table(stepped(ctx, wing, n, h), wing))
              for n, h in steps.items()}
    base = wing_values(ctx, wing)
    return WingExpansion(nominal, {n: base[n] for n in tables}, tables)


def expansion_for(sampler_blocks: Sequence[Block], wing: str, step_sd: float = 1.0
                  ) -> dict[str, float] | None:
    """The steps of :func:`step_parameters` for the block ``wing/<wing>`` of ``sampler_blocks``
    (``{}`` when the wing has no block: it is held)."""
    b = next((b for b in sampler_blocks if b.key == f"wing/{wing}"), None)
    return {} if b is None else step_parameters(b, step_sd)


def table_differences(reference: BandwidthTable, other: BandwidthTable, keys=None,
                      voltage_offset_V: float = 0.5) -> dict[str, float]:
    """Largest differences of ``other`` from ``reference`` over their unsaturated points.

    At the reference voltage and ``voltage_offset_V`` above the larger saturation voltage of
    each point: the relative difference of every average (thrust and drag relative to the lift,
    their convergence scale) and of ``V_sat``, and ``flags``, the number of lookups whose
    feasible or converged flag differs; ``compared``, the points compared; ``lift_N_median``, the
    median over the points of the lift's relative difference at the reference voltage (the
    maxima sit at a few points where the cycle solver's iteration ended elsewhere inside its
    tolerance). ``keys`` defaults to
    the reference's points with a finite ``V_sat``; a key ``other`` lacks (a point left out of an
    expansion, solved exactly when needed) is skipped.
    """
    from fwav_ident.simulation.cyclecache import NUMERIC_FIELDS

    keys = [k for k, p in reference._points.items() if np.isfinite(p.v_sat)] \
        if keys is None else list(keys)
    err = {c: 0.0 for c in (*NUMERIC_FIELDS, "v_sat")}
    err["flags"] = err["compared"] = 0
    lift = []
    for k in keys:
        a, b = reference._points[k], other._points.get(k)
        if b is None:
            continue
        err["compared"] += 1
        lift.append(abs(b.ref.lift_N / a.ref.lift_N - 1))
        err["v_sat"] = max(err["v_sat"], abs(b.v_sat / a.v_sat - 1))
        for v in (reference.reference_V, max(a.v_sat, b.v_sat) + voltage_offset_V):
            fa, fb = reference(k, {}, v), other(k, {}, v)
            if (fa.feasible, fa.converged) != (fb.feasible, fb.converged):
                err["flags"] += 1
            for c in NUMERIC_FIELDS:
                x, y = getattr(fa, c), getattr(fb, c)
                d = (abs(y - x) / abs(fa.lift_N) if c in ("thrust_N", "drag_N")
                     else abs(y / x - 1) if x else abs(y))
                err[c] = max(err[c], float(d))
    err["lift_N_median"] = float(np.median(lift)) if lift else float("nan")
    return err
