"""Cycle averages and the two ways of getting them during a mission (design.md, "Two time scales").

The battery discharges over minutes while the wing flaps at a few hertz. A mission step needs only
the averages of one converged flapping cycle (lift, thrust, drag, power, current moments, achieved
amplitude, Strouhal number). This module turns a :class:`~fwav_ident.simulation.cycle.CycleResult`
into those averages (:class:`CycleAverages`) and offers two evaluators with one call signature
``evaluator(key, point, voltage_V) -> CycleAverages``:

* :class:`DirectEvaluator` solves the cycle at the exact voltage on every call (the paper's way:
  a cycle inside every battery step and every trim iteration);
* :class:`VoltageTable` solves converged cycles only at voltage nodes ``V_j = j*dV`` and
  interpolates every average linearly in voltage between the two bracketing nodes. Each
  (trim point, node) pair is solved once and reused for every later mission step and trim
  iteration that needs it (the fast path).

Battery moments. The polarisation of the rate-kernel battery is driven by ``<g(i)>``, the cycle
mean of the nonlinear rate term, not ``g(<i>)`` (models.md section 5). Because
``g(i) = K1*sign(i)*|i/Q_Ah|**K2 = K1*Q_Ah**(-K2) * sign(i)*|i|**K2``, the capacity-independent
moment ``<sign(i)*|i|**K2>`` is stored for the fitted ``K2``; :meth:`CycleAverages.rate_term_mean`
scales it by ``K1*Q_Ah**(-K2)``. ``<i>`` and ``<i**2>`` are stored too.

Stated error of the table: linear interpolation in voltage has an error bounded by
``dV**2/8 * max|d2y/dV2|`` for each smooth average ``y``; where the servo bandwidth switches a
trim point between saturated and unsaturated the averages have a kink and the error is first order
in ``dV`` over one node interval. :func:`interpolation_error` measures it against direct solves at
mid-node voltages (benchmarks/bench_vehicle.py prints it; tests/test_mission.py bounds the effect
on a truncated mission to 2 %).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

#: Averages interpolated linearly in voltage by the table.
_NUMERIC = ("lift_N", "thrust_N", "drag_N", "mean_current_A", "mean_current_sq_A2",
            "rate_moment", "mean_power_W", "strouhal", "achieved_amplitude_rad", "torque_peak_Nm")


@dataclass(frozen=True)
class CycleAverages:
    """Averages of one converged flapping cycle, all that a mission step needs.

    Attributes
    ----------
    lift_N, thrust_N, drag_N : float
        Cycle-mean lift, wing thrust and body/tail drag. [N]
    mean_current_A : float
        Cycle-mean pack current of both servos ``<i>``. [A]
    mean_current_sq_A2 : float
        Cycle mean of the squared pack current ``<i**2>``. [A^2]
    rate_moment : float
        ``<sign(i)*|i|**K2>`` for the battery's fitted ``K2``. [A^K2]
    K2 : float
        The exponent the moment was taken with. [-]
    mean_power_W : float
        Cycle-mean electrical power. [W]
    strouhal : float
        Strouhal number on the achieved amplitude (models.md section 5). [-]
    achieved_amplitude_rad : float
        Achieved half-amplitude of the flapping angle. [rad]
    torque_peak_Nm : float
        Largest absolute servo torque over the cycle. [N m]
    feasible, converged : bool
        Actuator feasibility and convergence flags of the cycle solver.
    """

    lift_N: float
    thrust_N: float
    drag_N: float
    mean_current_A: float
    mean_current_sq_A2: float
    rate_moment: float
    K2: float
    mean_power_W: float
    strouhal: float
    achieved_amplitude_rad: float
    torque_peak_Nm: float
    feasible: bool
    converged: bool

    def rate_term_mean(self, Q_Ah: float, K1: float) -> float:
        """``<g(i)> = K1*Q_Ah**(-K2)*<sign(i)|i|**K2>`` for a pack of capacity ``Q_Ah``. [V]"""
        return float(K1 * Q_Ah ** (-self.K2) * self.rate_moment)

    def as_dict(self) -> dict[str, Any]:
        """Plain dict of the fields (for JSON histories)."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def cycle_mean(y, t_s) -> float:
    """Mean of a periodic signal over one cycle sampled at ``t_s``.

    Parameters
    ----------
    y : array_like
        Samples over one cycle. [any]
    t_s : array_like
        Sample times. [s]

    Returns
    -------
    float
        The plain sample mean for uniformly spaced samples over an open period (the cycle
        solver's ``t_s = arange(n)*dt``), the trapezoidal mean over ``[t0, t_end]`` otherwise.
    """
    y = np.asarray(y, dtype=float)
    t = np.asarray(t_s, dtype=float)
    if y.size == 0:
        return float("nan")
    if y.size == 1 or t.size != y.size:
        return float(np.mean(y))
    dt = np.diff(t)
    if np.allclose(dt, dt[0], rtol=1e-6):
        return float(np.mean(y))
    return float(np.trapezoid(y, t) / (t[-1] - t[0]))


def averages_from_result(result: Any, K2: float) -> CycleAverages:
    """Turn a cycle solver's result into :class:`CycleAverages`.

    Parameters
    ----------
    result : CycleResult
        Result of :func:`fwav_ident.simulation.cycle.solve_cycle` (or a test double with the same
        fields: ``t_s, current_A, lift_N, thrust_N, drag_N, mean_power_W, strouhal,
        achieved_amplitude_rad, torque_Nm, feasible, converged``).
    K2 : float
        Rate exponent of the battery fit. [-]

    Returns
    -------
    CycleAverages
    """
    i = np.asarray(result.current_A, dtype=float)
    t = np.asarray(result.t_s, dtype=float)
    mean_i = getattr(result, "mean_current_A", None)
    if mean_i is None or not np.isfinite(mean_i):
        mean_i = cycle_mean(i, t)
    torque = np.asarray(getattr(result, "torque_Nm", np.zeros(1)), dtype=float)
    return CycleAverages(
        lift_N=float(result.lift_N), thrust_N=float(result.thrust_N), drag_N=float(result.drag_N),
        mean_current_A=float(mean_i),
        mean_current_sq_A2=cycle_mean(i * i, t),
        rate_moment=cycle_mean(np.sign(i) * np.abs(i) ** K2, t),
        K2=float(K2),
        mean_power_W=float(result.mean_power_W), strouhal=float(result.strouhal),
        achieved_amplitude_rad=float(result.achieved_amplitude_rad),
        torque_peak_Nm=float(np.max(np.abs(torque))) if torque.size else 0.0,
        feasible=bool(result.feasible), converged=bool(result.converged),
    )


def interpolate(a: CycleAverages, b: CycleAverages, w: float) -> CycleAverages:
    """Linear interpolation ``(1-w)*a + w*b`` of every average; flags must hold at both ends."""
    vals = {name: (1.0 - w) * getattr(a, name) + w * getattr(b, name) for name in _NUMERIC}
    return CycleAverages(K2=a.K2, feasible=a.feasible and b.feasible,
                         converged=a.converged and b.converged, **vals)


Solver = Callable[[Mapping[str, float], float], CycleAverages]


class DirectEvaluator:
    """Solve the flapping cycle at the exact voltage on every call (the paper's direct path).

    Parameters
    ----------
    solve : callable
        ``solve(point, voltage_V) -> CycleAverages``.
    """

    def __init__(self, solve: Solver):
        self._solve = solve
        self.n_solves = 0

    def __call__(self, key: Hashable, point: Mapping[str, float], voltage_V: float) -> CycleAverages:
        self.n_solves += 1
        return self._solve(point, voltage_V)


class VoltageTable:
    """Cycle averages tabulated at voltage nodes and interpolated linearly in between (fast path).

    Parameters
    ----------
    solve : callable
        ``solve(point, voltage_V) -> CycleAverages``.
    voltage_step_V : float
        Node spacing ``dV``; nodes sit at integer multiples of it. [V]

    Notes
    -----
    Entries are keyed by the trim point's lattice key and the node index, so the table is exact
    at the nodes and its content does not depend on the order of the calls (deterministic).
    """

    def __init__(self, solve: Solver, voltage_step_V: float):
        if not voltage_step_V > 0:
            raise ValueError(f"VoltageTable: voltage_step_V must be > 0 [V], got {voltage_step_V!r}")
        self._solve = solve
        self.dV = float(voltage_step_V)
        self._table: dict[tuple[Hashable, int], CycleAverages] = {}
        self._dense_cache: dict = {}
        self.n_solves = 0
        self.n_calls = 0

    def node(self, key: Hashable, point: Mapping[str, float], j: int) -> CycleAverages:
        """Averages at node ``j`` (voltage ``j*dV``), solved on first use."""
        entry = self._table.get((key, j))
        if entry is None:
            entry = self._solve(point, j * self.dV)
            self._table[(key, j)] = entry
            self.n_solves += 1
        return entry

    def __call__(self, key: Hashable, point: Mapping[str, float], voltage_V: float) -> CycleAverages:
        self.n_calls += 1
        x = voltage_V / self.dV
        j = math.floor(x)
        w = x - j
        if w < 1e-9:
            return self.node(key, point, j)
        return interpolate(self.node(key, point, j), self.node(key, point, j + 1), w)

    def __len__(self) -> int:
        return len(self._table)

    def _dense(self, space, j: int):
        """All lattice points of ``space`` at node ``j`` as arrays (solved on first use)."""
        entry = self._dense_cache.get((space, j))
        if entry is None:
            avs = [self.node(k, space.point(k), j) for k in space.keys]
            entry = (np.array([[getattr(a, n) for n in _NUMERIC] for a in avs], dtype=float),
                     np.array([a.feasible and a.converged for a in avs], dtype=bool))
            self._dense_cache[(space, j)] = entry
        return entry

    def batch(self, space, voltage_V: float, constraints=None) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Interpolated averages of every lattice point of ``space`` (in ``space.keys`` order).

        Returns ``({average name: array}, ok)`` where ``ok`` is feasible and converged at both
        bracketing nodes; the same numbers as calling the table point by point, vectorised.
        ``constraints`` is accepted for the interface of :class:`RefinedTable` and unused.
        """
        x = voltage_V / self.dV
        j = math.floor(x)
        w = x - j
        va, oka = self._dense(space, j)
        if w < 1e-9:
            vals, ok = va, oka
        else:
            vb, okb = self._dense(space, j + 1)
            vals, ok = (1.0 - w) * va + w * vb, oka & okb
        return {n: vals[:, i] for i, n in enumerate(_NUMERIC)}, ok

    def fill(self, keys_points: list[tuple[Hashable, Mapping[str, float]]], nodes: list[int]) -> int:
        """Solve every (point, node) pair not yet in the table; returns how many were solved."""
        before = self.n_solves
        for j in nodes:
            for key, point in keys_points:
                self.node(key, point, j)
        return self.n_solves - before

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The table as arrays (integer lattice keys only), for ``numpy.savez``."""
        items = sorted(self._table.items(), key=lambda kv: (kv[0][1], kv[0][0]))
        return {
            "keys": np.array([k for (k, _), _ in items], dtype=np.int64),
            "nodes": np.array([j for (_, j), _ in items], dtype=np.int64),
            "values": np.array([[getattr(a, n) for n in _NUMERIC] for _, a in items], dtype=float),
            "flags": np.array([[a.feasible, a.converged] for _, a in items], dtype=bool),
            "K2": np.array([items[0][1].K2 if items else np.nan]),
            "voltage_step_V": np.array([self.dV]),
            "columns": np.array(_NUMERIC),
        }

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray], solve: Solver | None = None) -> VoltageTable:
        """Rebuild a table saved with :meth:`to_arrays`; ``solve`` fills entries it lacks."""
        cols = [str(c) for c in arrays["columns"]]
        if cols != list(_NUMERIC):
            raise ValueError(f"cycle table columns {cols}: expected {list(_NUMERIC)}")

        def missing(point, voltage_V):
            raise KeyError(f"cycle table has no entry for {dict(point)} at {voltage_V:.3f} V")

        table = cls(solve or missing, float(arrays["voltage_step_V"][0]))
        K2 = float(arrays["K2"][0])
        for key, j, vals, flags in zip(arrays["keys"], arrays["nodes"], arrays["values"],
                                       arrays["flags"], strict=True):
            table._table[(tuple(int(k) for k in key), int(j))] = CycleAverages(
                K2=K2, feasible=bool(flags[0]), converged=bool(flags[1]),
                **{n: float(v) for n, v in zip(_NUMERIC, vals, strict=True)})
        return table


class RefinedTable:
    """Voltage table that re-solves, at the exact voltage, the few candidates on which a decision hinges.

    The table's interpolation error (a few tenths of a percent) is harmless except where a
    decision hinges on it: (1) the vehicle flies if the chosen trim has ``L >= W``, so a candidate
    whose lift is within ``margin`` of the weight, and that is (nearly) the best one, decides it;
    (2) a candidate feasible at one bracketing node and infeasible (stalled, unconverged) at the
    other has its feasibility boundary inside the interval, and the table rejects it over the whole
    interval. For at most ``max_points`` candidates of each kind per step that could win,
    :meth:`batch` replaces the interpolated averages by a direct solve at the exact voltage ("solve
    the cycle where it is needed", design.md). Everything else comes from the table.

    Parameters
    ----------
    table : VoltageTable
    solve : callable
        ``solve(point, voltage_V) -> CycleAverages``.
    margin : float
        Relative margin ``|L - W| <= margin*W``; also the score window of "nearly the best". [-]
    max_points : int
        Most candidates re-solved per step.
    """

    def __init__(self, table: VoltageTable, solve: Solver, margin: float = 0.01,
                 max_points: int = 3):
        self.table = table
        self._solve = solve
        self.margin = float(margin)
        self.max_points = int(max_points)
        self.n_direct = 0
        self._fixed: dict[tuple[Hashable, float], CycleAverages] = {}

    @property
    def n_solves(self) -> int:
        return self.table.n_solves + self.n_direct

    def __call__(self, key: Hashable, point: Mapping[str, float], voltage_V: float) -> CycleAverages:
        hit = self._fixed.get((key, voltage_V))
        return hit if hit is not None else self.table(key, point, voltage_V)

    def _marginal(self, vals, ok, c) -> np.ndarray:
        m, W = self.margin, abs(c.weight_N)
        lift, st = vals["lift_N"], vals["strouhal"]
        adm = ok & np.isfinite(lift) & (st >= c.strouhal_min) & (st <= c.strouhal_max)
        if c.require_thrust:
            adm &= vals["thrust_N"] >= vals["drag_N"]
        near = adm & (np.abs(lift - W) <= m * W)
        if not near.any():
            return np.zeros(0, dtype=int)
        if c.objective == "max_lift":
            # only if it could be the argmax: lift within the window of the best admissible lift
            near &= lift >= np.max(lift[adm]) - 2 * m * W
            order = np.argsort(-lift, kind="stable")
        else:
            power = vals["mean_power_W"]
            feas = adm & (lift >= W)
            if feas.any():
                near &= power <= np.min(power[feas]) * (1 + m)
            order = np.argsort(power, kind="stable")
        return np.array([i for i in order if near[i]][: self.max_points], dtype=int)

    def _uncertain(self, space, voltage_V, vals, ok, c) -> np.ndarray:
        """Candidates feasible at one bracketing node only, that would win if feasible."""
        x = voltage_V / self.table.dV
        j = math.floor(x)
        if x - j < 1e-9:
            return np.zeros(0, dtype=int)
        mixed = self.table._dense(space, j)[1] ^ self.table._dense(space, j + 1)[1]
        if not mixed.any():
            return np.zeros(0, dtype=int)
        lift, st = vals["lift_N"], vals["strouhal"]
        crit = np.isfinite(lift) & (st >= c.strouhal_min) & (st <= c.strouhal_max)
        if c.require_thrust:
            crit &= vals["thrust_N"] >= vals["drag_N"]
        if c.objective == "max_lift":
            score = lift - c.weight_N
        else:
            score = np.where(lift >= c.weight_N, -vals["mean_power_W"], -np.inf)
        certain = np.where(crit & ok, score, -np.inf)
        best = np.max(certain)
        window = self.margin * (abs(c.weight_N) if c.objective == "max_lift"
                                else np.nanmax(np.abs(vals["mean_power_W"])))
        cand = mixed & crit & np.isfinite(score) & (score >= best - window)
        order = np.argsort(-score, kind="stable")
        return np.array([i for i in order if cand[i]][: self.max_points], dtype=int)

    def batch(self, space, voltage_V: float, constraints=None):
        vals, ok = self.table.batch(space, voltage_V)
        if constraints is None or self.margin <= 0:
            return vals, ok
        idx = np.union1d(self._marginal(vals, ok, constraints),
                         self._uncertain(space, voltage_V, vals, ok, constraints)).astype(int)
        if idx.size == 0:
            return vals, ok
        vals = {k: v.copy() for k, v in vals.items()}
        ok = ok.copy()
        self._fixed = {kv: a for kv, a in self._fixed.items() if kv[1] == voltage_V}
        for i in idx:
            key = space.keys[i]
            a = self._fixed.get((key, voltage_V))
            if a is None:
                a = self._solve(space.point(key), voltage_V)
                self.n_direct += 1
                self._fixed[(key, voltage_V)] = a
            for name in _NUMERIC:
                vals[name][i] = getattr(a, name)
            ok[i] = a.feasible and a.converged
        return vals, ok


def interpolation_error(solve: Solver, points: list[Mapping[str, float]], voltages_V,
                        voltage_step_V: float) -> dict[str, float]:
    """Largest relative error of the table at mid-node voltages, per average.

    Parameters
    ----------
    solve : callable
        ``solve(point, voltage_V) -> CycleAverages``.
    points : list of dict
        Trim points to test.
    voltages_V : array_like
        Voltages at which to compare (typically mid-node). [V]
    voltage_step_V : float
        Node spacing of the table. [V]

    Returns
    -------
    dict
        ``{average name: max |table - direct| / max(|direct|, tiny)}`` over the feasible pairs.
    """
    table = VoltageTable(solve, voltage_step_V)
    worst = {name: 0.0 for name in ("lift_N", "mean_current_A", "mean_power_W", "strouhal")}
    for k, p in enumerate(points):
        for v in np.atleast_1d(voltages_V):
            ref = solve(p, float(v))
            est = table(k, p, float(v))
            if not (ref.feasible and est.feasible):
                continue
            for name in worst:
                r = getattr(ref, name)
                worst[name] = max(worst[name], abs(getattr(est, name) - r) / max(abs(r), 1e-9))
    return worst
