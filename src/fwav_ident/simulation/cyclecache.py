"""Cycle averages and the two ways of getting them during a mission (docs/mission.md, "Two time scales").

The battery discharges over minutes while the wing flaps at a few hertz. A mission step needs only
the averages of one converged flapping cycle (lift, thrust, drag, power, current moments, achieved
amplitude, Strouhal number). This module turns a :class:`~fwav_ident.models.cycle.CycleResult`
into those averages (:class:`CycleAverages`) and offers the direct evaluator; both evaluators
share one call signature ``evaluator(key, point, voltage_V) -> CycleAverages``:

* :class:`DirectEvaluator` solves the cycle at the exact voltage on every call (the paper's way:
  a cycle inside every battery step and every trim iteration);
* :class:`~fwav_ident.simulation.bandtable.BandwidthTable` (the fast path) solves one reference
  cycle per trim point, exact wherever its servo is unsaturated, and tabulates the saturated
  cycles on voltage nodes.

Battery moments. The polarisation of the rate-kernel battery is driven by ``<g(i)>``, the cycle
mean of the nonlinear rate term, not ``g(<i>)`` (docs/model-forms.md section 5). Because
``g(i) = K1*sign(i)*|i/Q_Ah|**K2 = K1*Q_Ah**(-K2) * sign(i)*|i|**K2``, the capacity-independent
moment ``<sign(i)*|i|**K2>`` is stored for the fitted ``K2``; :meth:`CycleAverages.rate_term_mean`
scales it by ``K1*Q_Ah**(-K2)``. ``<i>`` and ``<i**2>`` are stored too.
"""

from __future__ import annotations

from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

#: The numeric averages of :class:`CycleAverages` (interpolated between voltage nodes, stored in
#: tables).
NUMERIC_FIELDS = ("lift_N", "thrust_N", "drag_N", "mean_current_A", "mean_current_sq_A2",
                  "rate_moment", "mean_power_W", "strouhal", "achieved_amplitude_rad",
                  "torque_peak_Nm")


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
        Strouhal number on the achieved amplitude (docs/model-forms.md section 5). [-]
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
        Result of :func:`fwav_ident.models.cycle.solve_cycle` (or a test double with the same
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
    vals = {name: (1.0 - w) * getattr(a, name) + w * getattr(b, name) for name in NUMERIC_FIELDS}
    return CycleAverages(K2=a.K2, feasible=a.feasible and b.feasible,
                         converged=a.converged and b.converged, **vals)


Solver = Callable[[Mapping[str, float], float], CycleAverages]


def actuator_margin(achieved_rad, commanded_rad, torque_peak_Nm, stall_torque_Nm,
                    min_ratio: float = 0.5):
    """Smooth actuator-feasibility margin, ``>= 0`` where the cycle is actuator feasible. [-]

    ``min(A_achieved/A_commanded - min_ratio, 1 - max|tau|/tau_s(V))``: the two limits of
    :class:`~fwav_ident.models.cycle.CycleResult` ``feasible`` that vary smoothly with the trim
    (the amplitude ratio and stall); vectorised.
    """
    amp = np.asarray(achieved_rad, dtype=float) / np.asarray(commanded_rad, dtype=float) - min_ratio
    with np.errstate(divide="ignore", invalid="ignore"):
        stall = 1.0 - np.asarray(torque_peak_Nm, dtype=float) / np.asarray(stall_torque_Nm, dtype=float)
    return np.minimum(amp, np.where(np.isfinite(stall), stall, np.inf))


class DirectPoints:
    """Points evaluator of the continuous trim that solves the cycle for every row (direct path).

    Parameters
    ----------
    solve : callable
        ``solve(point, voltage_V) -> CycleResult`` (or a test double with its fields).
    K2 : float
        Rate exponent of the battery fit. [-]
    fixed : dict
        Cycle inputs held fixed by the trim (tail angle, mean angle). [rad]
    min_ratio : float, optional
        Smallest admissible achieved/commanded amplitude ratio (the cycle option
        ``min_amplitude_ratio``). [-]

    Notes
    -----
    Within one voltage a point is solved once (the trim asks again for its accepted point).
    ``n_solves`` counts cycle solves. The columns of ``X`` are
    :data:`fwav_ident.simulation.trim.VARIABLES`.
    """

    def __init__(self, solve, K2: float, fixed: Mapping[str, float], min_ratio: float = 0.5):
        self._solve, self.K2, self.min_ratio = solve, float(K2), float(min_ratio)
        self.fixed = {k: float(v) for k, v in fixed.items()}
        self.n_solves = 0
        self._voltage: float | None = None
        self._memo: dict[tuple, tuple] = {}

    def _one(self, x, v: float) -> tuple:
        key = tuple(float(t) for t in x)
        hit = self._memo.get(key)
        if hit is None:
            self.n_solves += 1
            r = self._solve({"airspeed_m_s": key[0], "body_angle_rad": key[1],
                             "flap_frequency_Hz": key[2], "amplitude_rad": key[3], **self.fixed}, v)
            a = averages_from_result(r, self.K2)
            ts = getattr(r, "info", {}).get("stall_torque_Nm", np.inf)
            m = float(actuator_margin(a.achieved_amplitude_rad, key[3], a.torque_peak_Nm, ts,
                                      self.min_ratio))
            ok = a.feasible and a.converged and np.isfinite(a.lift_N)
            hit = self._memo[key] = (tuple(getattr(a, c) for c in NUMERIC_FIELDS), ok,
                                     m if ok else min(m, -1e-3))
        return hit

    def __call__(self, X, voltage_V: float) -> dict[str, np.ndarray]:
        v = float(voltage_V)
        if v != self._voltage:
            self._voltage, self._memo = v, {}
        rows = [self._one(x, v) for x in np.atleast_2d(np.asarray(X, dtype=float))]
        vals = np.array([r[0] for r in rows], dtype=float).reshape(-1, len(NUMERIC_FIELDS))
        out = {c: vals[:, n] for n, c in enumerate(NUMERIC_FIELDS)}
        out["ok"] = np.array([r[1] for r in rows], dtype=bool)
        out["margin"] = np.array([r[2] for r in rows], dtype=float)
        return out


class DirectEvaluator:
    """Solve the flapping cycle at the exact voltage on every call (the paper's direct path).

    Parameters
    ----------
    solve : callable
        ``solve(point, voltage_V) -> CycleAverages``.

    Notes
    -----
    Within one voltage a point is solved once: the trim's fallback search and the endurance
    blend ask again for candidates the exhaustive search has already solved at that voltage, and
    solving an identical cycle twice would only inflate the direct path's cost.
    """

    def __init__(self, solve: Solver):
        self._solve = solve
        self.n_solves = 0
        self._voltage: float | None = None
        self._memo: dict[Hashable, CycleAverages] = {}

    def __call__(self, key: Hashable, point: Mapping[str, float], voltage_V: float) -> CycleAverages:
        if voltage_V != self._voltage:
            self._voltage, self._memo = voltage_V, {}
        hit = self._memo.get(key)
        if hit is None:
            self.n_solves += 1
            hit = self._memo[key] = self._solve(point, voltage_V)
        return hit
