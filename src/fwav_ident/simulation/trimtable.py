"""Trims tabulated over the pack voltage: one continuous trim per voltage node, shared by missions.

A mission step needs the trim at its loaded pack voltage ``V``. Two facts make most of those
trims the same work:

* ``max_lift`` maximises ``L - W`` subject to constraints that do not contain ``W``: its argmax
  does not depend on the vehicle mass, so one curve of trims over the voltage serves every
  capacity of a wing (whether a case flies follows from its own weight, ``L >= W``);
* ``endurance`` (least power subject to ``L = W`` and ``T = D``) depends on ``W`` and ``V``: one
  curve per weight, i.e. per capacity of the trade space.

:func:`solve_curve` solves the continuous trim (:func:`fwav_ident.simulation.trim.trim`) at
descending voltage nodes ``V_0 > V_1 > ...`` (uniform spacing ``dV``, from the full-charge
open-circuit voltage to below the cutoff). Each node is trimmed afresh from the coarse multi-start
plus the neighbouring node's trim as one more start (a downward sweep); an upward sweep then
re-trims, from its lower-voltage neighbour's trim, every node that this neighbour beats
(``max_lift``: more lift; both objectives: the neighbour is admissible, or ``ok``, and the node
is not). The neighbour's trim competes unrefined as well as refined. A node therefore never
keeps a trim that its neighbour's optimum beats at its own voltage: the curve is history
independent (a function of the nodes only), and a rise of the best lift as the voltage falls is
left only where the cycle itself produces it
(docs/mission.md, "Trim over the voltage").

:class:`CurveTrimmer` answers a mission's voltage by linear interpolation of every cycle average
and trim variable between the two bracketing nodes. Both nodes' trims satisfy ``|T - D| <=
thrust_tol_N`` (and ``|L - W| <= lift_tol_N`` for endurance), so the interpolated averages do too;
the interpolated point is re-solved directly at each accepted trim change
(:func:`fwav_ident.simulation.mission.run_mission`, ``verify``), which measures the interpolation
error. The active constraints reported are those of the nearer node.

References
----------
docs/mission.md ("Trim over the voltage"); [Roberts2019, sec. Results] (trade space).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from fwav_ident.simulation.cyclecache import interpolate
from fwav_ident.simulation.trim import (
    TrimBounds,
    TrimConstraints,
    TrimResult,
    coarse_scan,
    trim,
)

#: Statuses of a trim that is admissible (steady flight inside the Strouhal band).
ADMISSIBLE = ("ok", "below_weight", "lift_above_weight")


def voltage_nodes(v_max: float, v_min: float, step_V: float) -> np.ndarray:
    """Descending nodes ``v_max - k*step_V`` down to the first node at or below ``v_min``. [V]"""
    if not (step_V > 0 and v_max > v_min):
        raise ValueError(f"voltage nodes: need step_V > 0 and v_max > v_min, got step_V={step_V},"
                         f" v_max={v_max}, v_min={v_min} [V]")
    n = int(np.ceil((v_max - v_min) / step_V - 1e-9)) + 1
    return v_max - step_V * np.arange(n)


def _better(a: TrimResult, b: TrimResult, objective: str) -> bool:
    """Whether trim ``a`` beats ``b``: admissible before inadmissible, then the objective."""
    ra, rb = a.status in ADMISSIBLE, b.status in ADMISSIBLE
    if ra != rb:
        return ra
    if (a.status == "ok") != (b.status == "ok"):
        return a.status == "ok"
    if objective == "max_lift" or a.objective != b.objective:
        return a.averages.lift_N > b.averages.lift_N + 1e-12
    return a.averages.mean_power_W < b.averages.mean_power_W - 1e-12


def up_sweep(out: list[TrimResult], objective: str,
             refine: Callable[[int, np.ndarray], TrimResult | None]) -> None:
    """The up sweep of a trim curve, in place: from the lowest node up, a node beaten by the node
    below it (``max_lift``: more lift; either objective: admissible, or ``ok``, where it is not)
    is trimmed again by ``refine(k, x)`` from the lower node's trim ``x`` and keeps the better
    (:func:`_better`; a refinement that returns ``None`` keeps the node)."""
    for k in range(len(out) - 2, -1, -1):
        lower, here = out[k + 1], out[k]
        if (objective == "max_lift" and lower.averages.lift_N > here.averages.lift_N) or (
                here.status not in ADMISSIBLE and lower.status in ADMISSIBLE) or (
                here.status != "ok" and lower.status == "ok"):
            r = refine(k, lower.x)
            if r is not None and _better(r, here, objective):
                out[k] = r


def solve_curve(evaluate, bounds: TrimBounds, constraints: TrimConstraints, volts: Sequence[float],
                K2: float = 1.0, lift_curve: Sequence[TrimResult] | None = None,
                scans: dict | None = None) -> list[TrimResult]:
    """The continuous trim at every voltage node (module docstring: the two sweeps).

    Parameters
    ----------
    evaluate : callable
        Points evaluator (:mod:`fwav_ident.simulation.trim`).
    bounds : TrimBounds
    constraints : TrimConstraints
        For ``max_lift`` the weight enters the objective only as a constant: any weight gives the
        same trims (the curve of a wing is solved once, with a reference weight).
    volts : sequence of float
        Descending voltage nodes. [V]
    K2 : float, optional
        Rate exponent stored in the averages. [-]
    lift_curve : sequence of TrimResult, optional
        Endurance only: the ``max_lift`` curve on the same nodes. Where its best lift does not
        hold the weight (or it is not admissible) no endurance trim can, and the node is that
        trim, not flying (what :func:`~fwav_ident.simulation.trim.trim` falls back to), without
        solving again, and where no coarse steady-flight root holds the weight (the endurance
        trim's fallback, :func:`~fwav_ident.simulation.trim.trim` ``lift_trim``).
    scans : dict, optional
        ``{voltage: coarse-scan values}``, filled and reused (the scan depends on neither the
        objective nor the weight: pass one dict to every curve of a wing).

    Returns
    -------
    list of TrimResult
        One per node, in the order of ``volts``.
    """
    volts = [float(v) for v in volts]
    if any(b >= a for a, b in zip(volts, volts[1:], strict=False)):
        raise ValueError(f"solve_curve: voltage nodes must descend, got {volts}")
    obj = constraints.objective
    if lift_curve is not None and (obj != "endurance" or len(lift_curve) != len(volts)):
        raise ValueError("solve_curve: lift_curve is for endurance, one trim per node")
    scans = {} if scans is None else scans
    memos: list[dict] = [{} for _ in volts]     # refinements per node, reused by the up sweep

    def solve(k, starts):
        v = volts[k]
        if v not in scans:
            scans[v] = coarse_scan(evaluate, bounds, v)
        return trim(evaluate, bounds, constraints, v, K2=K2, starts=starts, scan=scans[v],
                    lift_trim=None if lift_curve is None else lift_curve[k], memo=memos[k])

    out: list[TrimResult] = []
    for k in range(len(volts)):
        best = lift_curve[k] if lift_curve is not None else None
        if best is not None and (best.status not in ADMISSIBLE or best.averages.lift_N
                                 < constraints.weight_N - constraints.lift_tol_N):
            out.append(dataclasses.replace(
                best, flying=False, objective="max_lift", n_evals=0,
                status="below_weight" if best.status in ADMISSIBLE else best.status))
            continue
        starts = [out[-1].x] if out and out[-1].objective == obj else []
        out.append(solve(k, starts))
    up_sweep(out, obj, lambda k, x: solve(k, [x]))
    return out


@dataclass
class CurveTrimmer:
    """A mission's trim at any voltage from a curve of node trims (module docstring).

    Parameters
    ----------
    volts : sequence of float
        Descending voltage nodes. [V]
    results : sequence of TrimResult
        Trims at the nodes (:func:`solve_curve`).
    constraints : TrimConstraints
        The case's constraints; its weight decides ``flying`` and the status.

    Notes
    -----
    Calling it returns a :class:`~fwav_ident.simulation.trim.TrimResult` (``n_evals`` 0). Below
    the lowest node or above the highest the end node's trim is used unchanged.
    """

    volts: Sequence[float]
    results: Sequence[TrimResult]
    constraints: TrimConstraints

    def __post_init__(self):
        self._v = -np.asarray(self.volts, dtype=float)          # ascending
        if self._v.size != len(self.results) or self._v.size < 1:
            raise ValueError("CurveTrimmer: one trim per voltage node needed")
        self.n_calls = 0

    def __call__(self, voltage_V: float) -> TrimResult:
        self.n_calls += 1
        x = -float(voltage_V)
        j = int(np.clip(np.searchsorted(self._v, x, side="right") - 1, 0, self._v.size - 1))
        if j >= self._v.size - 1 or x <= self._v[0]:
            j = 0 if x <= self._v[0] else self._v.size - 1
            return self._status(self.results[j], self.results[j], self.results[j].averages)
        a, b = self.results[j], self.results[j + 1]
        w = (x - self._v[j]) / (self._v[j + 1] - self._v[j])
        avg = interpolate(a.averages, b.averages, w)
        near = a if w < 0.5 else b
        point = {k: (1 - w) * a.point[k] + w * b.point[k] for k in a.point}
        return self._status(dataclasses.replace(near, point=point), b if w < 0.5 else a, avg)

    def _status(self, near: TrimResult, other: TrimResult, avg) -> TrimResult:
        flying, status = flying_status(self.constraints, near, other, avg)
        return dataclasses.replace(near, averages=avg, flying=flying, status=status, n_evals=0)


def flying_status(c: TrimConstraints, near: TrimResult, other: TrimResult, avg
                  ) -> tuple[bool, str]:
    """Whether an interpolated trim holds the weight, and its status.

    ``near`` and ``other`` are the bracketing nodes' trims (nearer first), ``avg`` the
    interpolated cycle averages; both nodes must be admissible for the interpolated point to be.
    """
    adm = near.status in ADMISSIBLE and other.status in ADMISSIBLE
    if c.objective == "endurance" and near.objective == "endurance" and adm:
        flying = abs(avg.lift_N - c.weight_N) <= c.lift_tol_N or (
            near.status == "lift_above_weight" and avg.lift_N >= c.weight_N)
        status = near.status if flying else "below_weight"
    elif adm:
        flying = avg.lift_N >= c.weight_N - c.lift_tol_N
        status = "ok" if flying else "below_weight"
    else:
        flying, status = False, near.status if near.status not in ADMISSIBLE else other.status
    return bool(flying), status
