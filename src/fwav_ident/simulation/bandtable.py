"""The fast path's cycle table: exact above each trim point's saturation voltage, tabulated below.

The flapping cycle depends on the battery voltage only through the servo bandwidth (eqs. 1, 27,
28) and the geartrain term ``P_acc/V`` of the current. While the servo follows its command
(unsaturated) the whole converged cycle is the same at every voltage, so one solve per trim point
gives its averages *exactly* at every voltage above the point's saturation voltage ``V_sat``
(:func:`fwav_ident.models.cycle.saturation_voltage`), with the current recomputed from the
stored cycle arrays (``i_k(V) = base_k + n_servos*P_acc,k/V``). Only below ``V_sat``, where the
servo saturates and the amplitude falls, is the cycle solved at voltage nodes
``V_sat - m*dV`` (``m = 1, 2, ...``) and every average interpolated linearly between the two
bracketing nodes; the node at ``V_sat`` is the exact unsaturated cycle, so the kink of the averages
at the onset of saturation is a node and not interpolated across.

Where a point is feasible at one bracketing node and infeasible at the other (stall, amplitude
below the minimum, unconverged), the interval is bisected towards the boundary until it is at most
``min_step_V`` wide; a candidate is feasible only if both bracketing nodes are. The nodes of an
interval are always the same dyadic points, so the table's answer at a voltage does not depend on
the order of the calls.

Stated error: zero (the cycle solver's convergence tolerance) above ``V_sat``; below it the linear
interpolation error of the saturated averages over one node interval, which
``benchmarks/bench_vehicle.py`` measures against direct solves (tenths of a percent in lift,
up to about 1 % in current at ``dV = 0.3 V``, of the order of the solver's own convergence noise
there).

References
----------
docs/mission.md ("Two time scales"); docs/model-forms.md section 5; [Roberts2019, eqs. 1, 27, 28].
"""

from __future__ import annotations

import bisect
from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fwav_ident.models.cycle import saturation_voltage
from fwav_ident.models.geartrain import acceleration_power
from fwav_ident.models.servo import supply_current
from fwav_ident.simulation.cyclecache import (
    NUMERIC_FIELDS,
    CycleAverages,
    averages_from_result,
    interpolate,
)

ResultSolver = Callable[[Mapping[str, float], float], Any]


@dataclass(frozen=True)
class _Raw:
    """What the servo and geartrain act on in an unsaturated reference cycle (per wing)."""

    torque: np.ndarray                # required servo output torque tau_k [N m]
    servo_torque: np.ndarray          # torque the servo delivers (its demand, unsaturated) [N m]
    phi: np.ndarray                   # stroke angle [rad]
    phi_ddot: np.ndarray              # stroke acceleration (the geartrain's input) [rad/s^2]
    dt: float                         # sample step [s]
    n_servos: int

    @classmethod
    def from_result(cls, res: Any) -> _Raw | None:
        """The arrays of a cycle result, ``None`` when it lacks one (a test double)."""
        need = (getattr(res, "torque_Nm", None), getattr(res, "servo_torque_Nm", None),
                getattr(res, "phi_rad", None), getattr(res, "info", {}).get("phi_ddot_rad_s2"))
        if any(a is None for a in need) or len(res.t_s) < 2:
            return None
        return cls(*(np.asarray(a, dtype=float) for a in need),
                   dt=float(res.t_s[1] - res.t_s[0]), n_servos=int(res.info.get("n_servos", 2)))

    def result_view(self, voltage_V: float) -> Any:
        """The fields :func:`~fwav_ident.models.cycle.saturation_voltage` reads."""
        from types import SimpleNamespace

        return SimpleNamespace(info={"drive": "servo", "voltage_V": float(voltage_V)},
                               converged=True, saturated_fraction=0.0,
                               servo_torque_Nm=self.servo_torque, phi_rad=self.phi,
                               torque_Nm=self.torque, t_s=np.arange(self.phi.size) * self.dt)


@dataclass
class _Point:
    """One trim point: the reference cycle and its saturated voltage nodes (ascending)."""

    v_sat: float                      # exact at V >= v_sat; inf if the reference saturates
    ref: CycleAverages                # reference cycle (averages at its own voltage)
    base: np.ndarray | None           # voltage-independent pack current over the cycle [A]
    pacc: np.ndarray | None           # n_servos * P_acc over the cycle [W]
    anchor: float                     # top node voltage (v_sat, or the reference voltage)
    volts: list[float] = field(default_factory=list)
    nodes: list[CycleAverages] = field(default_factory=list)
    n_grid: int = 0                   # grid nodes anchor - m*dV solved so far (m = 1..n_grid)
    raw: _Raw | None = None           # arrays of the unsaturated reference (for :meth:`rederive`)


def _exact(p: _Point, v: float, K2: float) -> CycleAverages:
    """The unsaturated reference cycle with its current taken at voltage ``v``."""
    i = p.base + p.pacc / v
    mean_i = float(np.mean(i))
    r = p.ref
    return CycleAverages(lift_N=r.lift_N, thrust_N=r.thrust_N, drag_N=r.drag_N,
                         mean_current_A=mean_i, mean_current_sq_A2=float(np.mean(i * i)),
                         rate_moment=float(np.mean(np.sign(i) * np.abs(i) ** K2)), K2=K2,
                         mean_power_W=v * mean_i, strouhal=r.strouhal,
                         achieved_amplitude_rad=r.achieved_amplitude_rad,
                         torque_peak_Nm=r.torque_peak_Nm, feasible=r.feasible,
                         converged=r.converged)


class BandwidthTable:
    """Cycle averages, exact where the servo is unsaturated and tabulated where it saturates.

    Parameters
    ----------
    solve : callable
        ``solve(point, voltage_V) -> CycleResult`` (the full result: its current and
        acceleration-power arrays are needed).
    K2 : float
        Rate exponent of the battery fit. [-]
    servo : dict
        Bandwidth coefficients ``a0, a1, b0, b1``.
    reference_V : float
        Voltage of the reference solve; the highest voltage of the mission (full-charge
        open-circuit voltage). [V]
    voltage_step_V : float
        Node spacing ``dV`` below ``V_sat``. [V]
    min_step_V : float, optional
        Width to which a feasibility boundary is bisected (default ``dV/8``). [V]

    Notes
    -----
    The call signature is ``table(key, point, voltage_V)``, plus :meth:`batch` for every node of
    a grid at one voltage (the surrogate's input). ``n_solves`` counts cycle solves. Every node is
    solved down to the requested voltage: the surrogate interpolates between grid points, so a
    node outside the admissible set still carries values its neighbours need.
    """

    def __init__(self, solve: ResultSolver, K2: float, servo: Mapping[str, float],
                 reference_V: float, voltage_step_V: float, min_step_V: float | None = None):
        if not voltage_step_V > 0 or not reference_V > 0:
            raise ValueError(f"BandwidthTable: voltage_step_V ({voltage_step_V!r}) and reference_V "
                             f"({reference_V!r}) must be > 0 [V]")
        self._solve = solve
        self.K2 = float(K2)
        self.servo = {k: float(servo[k]) for k in ("a0", "a1", "b0", "b1")}
        self.reference_V = float(reference_V)
        self.dV = float(voltage_step_V)
        self.min_step_V = float(min_step_V if min_step_V is not None else voltage_step_V / 8)
        self._points: dict[Hashable, _Point] = {}
        self._stacks: dict = {}
        self.n_solves = 0
        self.n_calls = 0
        self.n_expanded = 0

    # ---- construction -------------------------------------------------------------------
    def _cycle(self, point: Mapping[str, float], v: float) -> Any:
        self.n_solves += 1
        return self._solve(point, v)

    def entry(self, key: Hashable, point: Mapping[str, float]) -> _Point:
        """The point's table entry; its reference cycle is solved on first use."""
        p = self._points.get(key)
        if p is None:
            res = self._cycle(point, self.reference_V)
            ref = averages_from_result(res, self.K2)
            v_sat = saturation_voltage(res, self.servo) if ref.feasible else float("nan")
            if np.isfinite(v_sat):
                n = int(res.info.get("n_servos", 2))
                pacc = n * np.asarray(res.acceleration_power_W, dtype=float)
                base = np.asarray(res.current_A, dtype=float) - pacc / self.reference_V
                p = _Point(v_sat=v_sat, ref=ref, base=base, pacc=pacc, anchor=v_sat,
                           raw=_Raw.from_result(res))
                p.volts, p.nodes = [v_sat], [_exact(p, v_sat, self.K2)]
            else:
                p = _Point(v_sat=float("inf"), ref=ref, base=None, pacc=None,
                           anchor=self.reference_V, volts=[self.reference_V], nodes=[ref])
            self._points[key] = p
            self._stacks.clear()
        return p

    def _insert(self, p: _Point, point: Mapping[str, float], v: float) -> None:
        a = averages_from_result(self._cycle(point, v), self.K2)
        j = bisect.bisect_left(p.volts, v)
        p.volts.insert(j, v)
        p.nodes.insert(j, a)

    def _extend(self, p: _Point, point: Mapping[str, float], v: float) -> None:
        """Solve grid nodes ``anchor - m*dV`` until one lies at or below ``v``."""
        while p.volts[0] > v:
            p.n_grid += 1
            self._insert(p, point, p.anchor - p.n_grid * self.dV)

    def _bracket(self, p: _Point, point: Mapping[str, float], v: float) -> int:
        """Index ``j`` with ``volts[j] <= v < volts[j+1]``, the feasibility boundary bisected."""
        while True:
            j = bisect.bisect_right(p.volts, v) - 1
            if not self._mixed(p, j) or p.volts[j + 1] - p.volts[j] <= self.min_step_V * (1 + 1e-9):
                return j
            self._insert(p, point, 0.5 * (p.volts[j] + p.volts[j + 1]))

    @staticmethod
    def _mixed(p: _Point, j: int) -> bool:
        """Feasible (and converged) at one end of node interval ``j`` only."""
        lo, hi = p.nodes[j], p.nodes[j + 1]
        return (lo.feasible and lo.converged) != (hi.feasible and hi.converged)

    # ---- evaluation -----------------------------------------------------------------------
    def __call__(self, key: Hashable, point: Mapping[str, float], voltage_V: float) -> CycleAverages:
        self.n_calls += 1
        return self._lookup(key, point, voltage_V)

    def _lookup(self, key: Hashable, point: Mapping[str, float], voltage_V: float) -> CycleAverages:
        p = self.entry(key, point)
        v = float(voltage_V)
        if v >= p.v_sat:
            return _exact(p, v, self.K2)
        if v >= p.anchor:
            return p.nodes[-1]
        self._extend(p, point, v)
        j = self._bracket(p, point, v)
        v0, v1 = p.volts[j], p.volts[j + 1]
        w = (v - v0) / (v1 - v0)
        return p.nodes[j] if w < 1e-12 else interpolate(p.nodes[j], p.nodes[j + 1], w)

    def _stack(self, space) -> tuple[list, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Arrays of the exact region of every point of ``space`` (rows in ``space.keys`` order)."""
        s = self._stacks.get(space)
        if s is None:
            pts = [self.entry(k, space.point(k)) for k in space.keys]
            n = max((len(p.base) for p in pts if p.base is not None), default=1)
            v_sat = np.array([p.v_sat for p in pts])
            base = np.array([p.base if p.base is not None else np.zeros(n) for p in pts])
            pacc = np.array([p.pacc if p.pacc is not None else np.zeros(n) for p in pts])
            ref = np.array([[getattr(p.ref, c) for c in NUMERIC_FIELDS] for p in pts], dtype=float)
            s = (pts, v_sat, base, pacc, ref)
            self._stacks[space] = s
        return s

    def batch(self, space, voltage_V: float) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """Averages of every node of ``space`` (a surrogate grid) at ``voltage_V``.

        Returns ``({average name: array}, ok)`` in ``space.keys`` order, ``ok`` feasible and
        converged; the same numbers as calling the table point by point, the exact region
        vectorised.
        """
        pts, v_sat, base, pacc, ref = self._stack(space)
        v = float(voltage_V)
        vals = ref.copy()
        ok = np.array([p.ref.feasible and p.ref.converged for p in pts], dtype=bool)
        exact = v >= v_sat
        if exact.any():
            i = base[exact] + pacc[exact] / v
            mean_i = i.mean(axis=1)
            col = {c: n for n, c in enumerate(NUMERIC_FIELDS)}
            vals[exact, col["mean_current_A"]] = mean_i
            vals[exact, col["mean_current_sq_A2"]] = (i * i).mean(axis=1)
            vals[exact, col["rate_moment"]] = (np.sign(i) * np.abs(i) ** self.K2).mean(axis=1)
            vals[exact, col["mean_power_W"]] = v * mean_i
        for r in np.flatnonzero(~exact):
            a = self._lookup(space.keys[r], space.point(space.keys[r]), v)
            vals[r] = [getattr(a, c) for c in NUMERIC_FIELDS]
            ok[r] = a.feasible and a.converged
        return {c: vals[:, n] for n, c in enumerate(NUMERIC_FIELDS)}, ok

    # ---- filling and persistence -----------------------------------------------------------
    def fill(self, keys_points, floor_V: float) -> int:
        """Solve every reference and every node down to ``floor_V`` (feasibility boundaries
        bisected), so that a saved table answers every mission voltage without solving."""
        before = self.n_solves
        for key, point in keys_points:
            p = self.entry(key, point)
            if floor_V >= p.anchor:
                continue
            self._extend(p, point, floor_V)
            j = 0
            while j < len(p.volts) - 1:
                if self._mixed(p, j) and p.volts[j + 1] - p.volts[j] > self.min_step_V * (1 + 1e-9):
                    self._insert(p, point, 0.5 * (p.volts[j] + p.volts[j + 1]))
                else:
                    j += 1
        return self.n_solves - before

    def __len__(self) -> int:
        """Stored cycles: one per point (reference or ``V_sat`` node) plus its saturated nodes."""
        return sum(len(p.nodes) for p in self._points.values())

    @property
    def n_points(self) -> int:
        """Trim points with a reference cycle."""
        return len(self._points)

    # ---- other servo and geartrain parameters ---------------------------------------------
    def rederive(self, servo: Mapping[str, float], geartrain: Mapping[str, float],
                 solve: ResultSolver | None = None) -> BandwidthTable:
        """The table of the same wing for other servo and geartrain parameters, without solving
        the cycles again where the reference is unsaturated under both.

        An unsaturated servo follows its command exactly, so the converged reference cycle
        (stroke, deformation, loads, required torque ``tau_k``) does not depend on the servo's
        parameters, and the geartrain's acceleration power is electrical only (no torque): only
        the current ``i_k(V) = n (i0 + |tau_k|/k_tau) + n P_acc(phi_ddot_k)/V`` [A] and the
        saturation voltage ``V_sat`` (:func:`~fwav_ident.models.cycle.saturation_voltage` on the
        stored demand and stroke, with the new ``a0, a1, b0, b1``) change. Each point whose
        reference is unsaturated at ``reference_V`` under the new servo is re-derived that way;
        the others (saturated or unconverged references, or no stored arrays) and every voltage
        node below ``V_sat`` are solved again by ``solve`` (the cycle solver with the new
        parameters) when first needed. ``n_solves`` of the new table counts those solves only.

        Stated error: zero at the fixed point; a fresh solve with the new parameters can end its
        iteration at another iterate inside the cycle solver's convergence tolerance (its path
        differs where an intermediate iterate saturates), tested against freshly built tables.

        Parameters
        ----------
        servo : dict
            ``a0, a1, b0, b1, i0, k_tau`` (docs/model-forms.md section 1).
        geartrain : dict
            ``p0, p1, p2`` (docs/model-forms.md section 2).
        solve : callable, optional
            ``solve(point, voltage_V) -> CycleResult`` with the new parameters; without it a
            point that needs a solve raises ``KeyError``.
        """
        def missing(point, voltage_V):
            raise KeyError(f"re-derived cycle table: {dict(point)} at {voltage_V:.3f} V needs a "
                           "cycle solve and no solver was given")

        table = BandwidthTable(solve or missing, self.K2, servo, self.reference_V, self.dV,
                               self.min_step_V)
        i0, k_tau = float(servo["i0"]), float(servo["k_tau"])
        p0, p1, p2 = (float(geartrain[k]) for k in ("p0", "p1", "p2"))
        for key, p in self._points.items():
            r = p.raw
            if r is None or not np.isfinite(p.v_sat):
                continue
            v_sat = saturation_voltage(r.result_view(self.reference_V), table.servo)
            if not np.isfinite(v_sat):
                continue
            q = _Point(v_sat=v_sat, ref=p.ref, base=r.n_servos * supply_current(r.torque, i0, k_tau),
                       pacc=r.n_servos * acceleration_power(r.phi_ddot, p0, p1, p2),
                       anchor=v_sat, raw=r)
            # the reference unsaturated under both servos is not stalled under either (V_sat's
            # margin includes the stall torque), so its feasibility is the stored one
            q.ref = _exact(q, self.reference_V, self.K2)
            q.volts, q.nodes = [v_sat], [_exact(q, v_sat, self.K2)]
            table._points[key] = q
        return table

    # ---- other wing parameters: a first-order expansion ----------------------------------
    def expanded(self, steps: list[BandwidthTable], weights: list[float],
                 solve: ResultSolver | None = None) -> BandwidthTable:
        """The first-order expansion ``T0 + sum_j w_j (T_j - T0)`` of this table, without solving
        a cycle.

        ``steps[j]`` is the table of the same grid with one parameter ``p_j`` stepped by ``h_j``
        (a wing parameter: it changes every cycle), ``w_j = (p_j - p0_j) / h_j``. Per point the
        unsaturated reference's arrays (required torque, servo demand, stroke and stroke
        acceleration, and the current arrays) and its averages are expanded linearly; its
        saturation voltage is **not** expanded but recomputed
        (:func:`~fwav_ident.models.cycle.saturation_voltage`) from the expanded demand and stroke,
        so the kink at the onset of saturation stays where the expanded cycle puts it. A point
        that is not an unsaturated, feasible and converged reference in this table *and* every
        step table (a feasibility edge in the parameters), or whose expanded cycle saturates at
        the reference voltage, is left out: ``solve`` (the cycle solver with the new parameters)
        solves it when first needed, as the voltage nodes below ``V_sat`` are. ``n_solves`` of
        the new table counts those solves, ``n_expanded`` the expanded points.

        The result re-derives for other servo and geartrain parameters like a built table
        (:meth:`rederive`). Stated error: the expansion's second-order remainder, measured
        against freshly built tables in tests/test_bandtable_expansion.py.
        """
        if len(steps) != len(weights):
            raise ValueError(f"expanded: {len(steps)} step tables but {len(weights)} weights")
        for t in steps:
            if (t.K2, t.reference_V, t.dV) != (self.K2, self.reference_V, self.dV):
                raise ValueError("expanded: the step tables differ in K2, reference voltage or "
                                 "node step from the base table")

        def missing(point, voltage_V):
            raise KeyError(f"expanded cycle table: {dict(point)} at {voltage_V:.3f} V needs a "
                           "cycle solve and no solver was given")

        table = BandwidthTable(solve or missing, self.K2, self.servo, self.reference_V, self.dV,
                               self.min_step_V)
        w = [float(x) for x in weights]

        def exact(p: _Point | None) -> bool:
            return (p is not None and p.raw is not None and np.isfinite(p.v_sat)
                    and p.ref.feasible and p.ref.converged)

        for key, p in self._points.items():
            others = [t._points.get(key) for t in steps]
            if not exact(p) or not all(exact(q) for q in others):
                continue
            r = p.raw
            if any(q.raw.phi.shape != r.phi.shape or q.raw.dt != r.dt for q in others):
                continue

            def lin(a, bs):
                return a + sum(wj * (b - a) for wj, b in zip(w, bs, strict=True))

            raw = _Raw(*(lin(getattr(r, f), [getattr(q.raw, f) for q in others])
                         for f in _RAW_FIELDS), dt=r.dt, n_servos=r.n_servos)
            v_sat = saturation_voltage(raw.result_view(self.reference_V), self.servo)
            if not np.isfinite(v_sat):
                continue
            vals = {c: float(lin(getattr(p.ref, c), [getattr(q.ref, c) for q in others]))
                    for c in NUMERIC_FIELDS}
            ref = CycleAverages(K2=self.K2, feasible=True, converged=True, **vals)
            q = _Point(v_sat=v_sat, ref=ref, base=lin(p.base, [o.base for o in others]),
                       pacc=lin(p.pacc, [o.pacc for o in others]), anchor=v_sat, raw=raw)
            q.ref = _exact(q, self.reference_V, self.K2)
            q.volts, q.nodes = [v_sat], [_exact(q, v_sat, self.K2)]
            table._points[key] = q
        table.n_expanded = len(table._points)
        return table

    @property
    def n_rederivable(self) -> int:
        """Points whose unsaturated reference arrays are stored (:meth:`rederive`)."""
        return sum(1 for p in self._points.values() if p.raw is not None and np.isfinite(p.v_sat))

    def to_arrays(self) -> dict[str, np.ndarray]:
        """The table as arrays (integer grid keys only), for ``numpy.savez``."""
        keys = list(self._points)
        pts = [self._points[k] for k in keys]
        n = max((len(p.base) for p in pts if p.base is not None), default=1)
        nodes = [(i, v, a) for i, p in enumerate(pts) for v, a in zip(p.volts, p.nodes, strict=True)]
        return {
            "keys": np.array(keys, dtype=np.int64),
            "v_sat": np.array([p.v_sat for p in pts]), "anchor": np.array([p.anchor for p in pts]),
            "n_grid": np.array([p.n_grid for p in pts], dtype=np.int64),
            "ref": np.array([[getattr(p.ref, c) for c in NUMERIC_FIELDS] for p in pts], dtype=float),
            "ref_flags": np.array([[p.ref.feasible, p.ref.converged] for p in pts], dtype=bool),
            "base": np.array([p.base if p.base is not None else np.full(n, np.nan) for p in pts]),
            "pacc": np.array([p.pacc if p.pacc is not None else np.full(n, np.nan) for p in pts]),
            "node_point": np.array([i for i, _, _ in nodes], dtype=np.int64),
            "node_V": np.array([v for _, v, _ in nodes], dtype=float),
            "node_values": np.array([[getattr(a, c) for c in NUMERIC_FIELDS] for _, _, a in nodes], dtype=float),
            "node_flags": np.array([[a.feasible, a.converged] for _, _, a in nodes], dtype=bool),
            "scalars": np.array([self.K2, self.reference_V, self.dV, self.min_step_V]),
            "servo": np.array([self.servo[k] for k in ("a0", "a1", "b0", "b1")]),
            "columns": np.array(NUMERIC_FIELDS),
            **_raw_arrays(pts),
        }

    @classmethod
    def from_arrays(cls, arrays: Mapping[str, np.ndarray], solve: ResultSolver | None = None) -> BandwidthTable:
        """Rebuild a table saved with :meth:`to_arrays`; ``solve`` fills entries it lacks."""
        cols = [str(c) for c in arrays["columns"]]
        if cols != list(NUMERIC_FIELDS):
            raise ValueError(f"cycle table columns {cols}: expected {list(NUMERIC_FIELDS)}")

        def missing(point, voltage_V):
            raise KeyError(f"cycle table has no entry for {dict(point)} at {voltage_V:.3f} V")

        K2, ref_V, dV, min_V = (float(x) for x in arrays["scalars"][:4])
        servo = dict(zip(("a0", "a1", "b0", "b1"), (float(x) for x in arrays["servo"]), strict=True))
        table = cls(solve or missing, K2, servo, ref_V, dV, min_V)

        def averages(values, flags):
            return CycleAverages(K2=K2, feasible=bool(flags[0]), converged=bool(flags[1]),
                                 **{c: float(x) for c, x in zip(NUMERIC_FIELDS, values, strict=True)})

        raws = _raws_from_arrays(arrays)
        for i, key in enumerate(arrays["keys"]):
            exact = np.isfinite(arrays["v_sat"][i])
            table._points[tuple(int(k) for k in key)] = _Point(
                v_sat=float(arrays["v_sat"][i]), ref=averages(arrays["ref"][i], arrays["ref_flags"][i]),
                base=np.array(arrays["base"][i]) if exact else None,
                pacc=np.array(arrays["pacc"][i]) if exact else None,
                anchor=float(arrays["anchor"][i]), n_grid=int(arrays["n_grid"][i]),
                raw=raws[i] if exact else None)
        points = list(table._points.values())
        for i, v, vals, flags in zip(arrays["node_point"], arrays["node_V"], arrays["node_values"],
                                     arrays["node_flags"], strict=True):
            points[int(i)].volts.append(float(v))
            points[int(i)].nodes.append(averages(vals, flags))
        return table


_RAW_FIELDS = ("torque", "servo_torque", "phi", "phi_ddot")


def _raw_arrays(pts: list[_Point]) -> dict[str, np.ndarray]:
    """The points' :class:`_Raw` arrays for ``numpy.savez`` (NaN rows where a point has none)."""
    raws = [p.raw for p in pts]
    n = max((r.phi.size for r in raws if r is not None), default=0)
    if n == 0:
        return {}
    out = {f"raw_{f}": np.array([getattr(r, f) if r is not None and r.phi.size == n
                                 else np.full(n, np.nan) for r in raws]) for f in _RAW_FIELDS}
    out["raw_dt"] = np.array([r.dt if r is not None else np.nan for r in raws])
    out["raw_n_servos"] = np.array([r.n_servos if r is not None else 0 for r in raws],
                                   dtype=np.int64)
    return out


def _raws_from_arrays(arrays: Mapping[str, np.ndarray]) -> list[_Raw | None]:
    """The :class:`_Raw` of every point of a saved table (``None`` where it has none, or for a
    table saved without them)."""
    n = len(arrays["keys"])
    if "raw_dt" not in arrays:
        return [None] * n
    out: list[_Raw | None] = []
    for i in range(n):
        dt = float(arrays["raw_dt"][i])
        out.append(None if not np.isfinite(dt) else _Raw(
            *(np.array(arrays[f"raw_{f}"][i]) for f in _RAW_FIELDS), dt=dt,
            n_servos=int(arrays["raw_n_servos"][i])))
    return out
