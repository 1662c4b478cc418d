"""Continuous trim of the flapping-wing vehicle at one mission step [Roberts2019, eq. 30].

At a battery voltage the trim chooses the continuous cycle inputs
``x = (airspeed U, body angle, flapping frequency f, commanded amplitude A)`` inside a box of
bounds (tail angle and mean flap angle are fixed) for one of two objectives:

* ``max_lift``: maximise the net lift ``L - W`` subject to steady level flight ``T = D``
  (``|T - D| <= thrust_tol_N``, 1e-3 N);
* ``endurance``: minimise the electrical power subject to ``L = W`` and ``T = D``;

and, for both, ``St_min <= St <= St_max`` on the *achieved* amplitude (docs/model-forms.md
section 5), actuator feasibility (a smooth margin: stall torque and the achieved/commanded
amplitude ratio) and a converged cycle.

Algorithm (deterministic and history independent; the same for the direct path and the
surrogate):

1. **coarse multi-start**: a fixed grid of ``(body angle, f, A)`` starts, each scanned in airspeed
   over the airspeed bounds; every sign change of ``T - D`` from positive to negative between two
   converged, feasible scan points is a steady-flight root (linear interpolation);
2. **refinement**: from the ``n_starts`` best roots (by the penalised objective), SLSQP in the
   bound-scaled variables ``z in [0, 1]^4`` with ``T - D = 0`` (and ``L = W`` for endurance) as
   equality constraints and the Strouhal band and the actuator margin as inequalities; the
   evaluator's exact derivatives where it has them (``evaluate.jacobian``: the surrogate's
   interpolant), else forward differences with a fixed scaled step (the direct path);
3. **acceptance**: the refined points are evaluated once more and the best that satisfies every
   constraint within its tolerance is kept; if none does, the coarse roots with their airspeed
   polished by a bracketed root find (Brent) are tried instead.

A state where no converged point reaches ``T >= D`` is ``no_steady_flight``: the vehicle does not
fly there (it keeps flapping at the point of largest ``T - D`` so that the discharge goes on).

Each result lists its **active constraints** (:func:`active_constraints`): ``steady_flight``,
``lift_equals_weight``, ``strouhal_min``/``strouhal_max``, ``servo_bandwidth`` (the servo
saturates: achieved amplitude below the command), ``actuator_margin`` and any bound
``<variable>_lo``/``_hi`` the point sits on.

Evaluators have the signature ``evaluate(X, voltage_V) -> dict`` of arrays (one row of ``X`` per
point, columns in :data:`VARIABLES` order): the :data:`~fwav_ident.simulation.cyclecache.
NUMERIC_FIELDS`, ``ok`` (converged and feasible) and ``margin`` (actuator margin, >= 0 feasible).
:class:`~fwav_ident.simulation.cyclecache.DirectPoints` solves the cycle for each row;
:class:`~fwav_ident.simulation.surrogate.Surrogate` interpolates.

References
----------
[Roberts2019, eq. 30] (Strouhal number); docs/equations.md section 8.3; docs/model-forms.md
section 5; docs/mission.md ("Trim").
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq, minimize

from fwav_ident.simulation.cyclecache import NUMERIC_FIELDS, CycleAverages

#: Continuous trim variables, in the column order of every evaluator's ``X``.
VARIABLES = ("airspeed_m_s", "body_angle_rad", "flap_frequency_Hz", "amplitude_rad")
#: Cycle inputs held fixed during a trim.
FIXED = ("tail_angle_rad", "mean_angle_rad")
OBJECTIVES = ("max_lift", "endurance")

PointsEvaluator = Callable[[np.ndarray, float], Mapping[str, np.ndarray]]

#: A reduced trim box and surrogate grid (``mission.trim`` / ``mission.surrogate`` form) for
#: quick checks: the tests and the fast-vs-direct benchmark run the direct path on it.
REDUCED_TRIM = {
    "airspeed_m_s": {"lo": 4.0, "hi": 10.0},
    "body_angle_rad": {"lo": 0.2, "hi": 0.5},
    "flap_frequency_Hz": {"lo": 4.0, "hi": 6.0},
    "amplitude_rad": {"lo": 0.3, "hi": 0.436},
    "tail_angle_rad": {"value": 0.0},
    "mean_angle_rad": {"value": 0.0},
    "search": {"starts": {"body_angle_rad": 2, "flap_frequency_Hz": 2, "amplitude_rad": 2},
               "airspeed_scan": 7, "n_starts": 2},
}
#: The tests' cheap stand-in grid (84 nodes, one table in about 7 s of CPU): it does NOT meet the
#: surrogate's stated error. With two body-angle nodes its steady-flight balance is 0.14 N off at
#: the direct max-lift trim of wing C (the lift 8.7 % low at the trim), so the tests that compare
#: the fast trim with the direct one use the shipped grid or :data:`REDUCED_SURROGATE_STATED`.
#: The smallest cubic grid of the reduced box that meets the stated error found so far is
#: 7 x 4 x 4 x 4 (448 nodes, about 38 s of CPU per table); 4 x 4 x 4 x 4 misses it (thrust/lift
#: 0.82 %), so the invariant tests keep the stand-in (docs/mission.md, "Stated error").
REDUCED_SURROGATE = {"nodes": {"airspeed_m_s": 7, "body_angle_rad": 2, "flap_frequency_Hz": 3,
                               "amplitude_rad": 2}, "method": "linear",
                     "airspeed_axis": "airspeed", "frequency_power": 1.0, "correct": False}
#: Cubic grid of the reduced box on the commanded-Strouhal axis (tests/test_surrogate.py, the
#: stated error at 200 random points of the box inside the Strouhal domain; docs/mission.md).
#: Both reduced grids keep uniform frequency nodes (``frequency_power`` 1, the grids their
#: measured numbers were taken on; the shipped ``f^0.5`` nodes are tested on their own) and the
#: model-management corrector off (``correct``): the stand-in grid misses the stated error by far,
#: so the corrector would re-trim at most verifications, and its corrections of more than 1 % in
#: lift break invariant (c) in tests/test_tradespace.py (measured with it on: it fails).
REDUCED_SURROGATE_STATED = {"nodes": {"strouhal": 4, "body_angle_rad": 4,
                                      "flap_frequency_Hz": 4, "amplitude_rad": 4},
                            "method": "cubic", "airspeed_axis": "strouhal",
                            "strouhal_domain": [0.28, 0.42], "frequency_power": 1.0,
                            "correct": False}


@dataclass(frozen=True)
class TrimBounds:
    """The box of the continuous trim and the coarse multi-start grid.

    Attributes
    ----------
    lo, hi : tuple of float
        Bounds of :data:`VARIABLES` (SI units of each field).
    fixed : dict
        Values of :data:`FIXED`. [rad]
    starts : tuple of int
        Coarse starts per variable in ``(body angle, frequency, amplitude)`` (>= 1; 1 puts the
        start at the middle of the range).
    airspeed_scan : int
        Airspeed points of each start's scan (>= 2).
    n_starts : int
        Coarse roots refined by SLSQP.
    """

    lo: tuple[float, ...]
    hi: tuple[float, ...]
    fixed: Mapping[str, float] = field(default_factory=lambda: {k: 0.0 for k in FIXED})
    starts: tuple[int, int, int] = (3, 4, 3)
    airspeed_scan: int = 12
    n_starts: int = 3

    def __post_init__(self):
        if len(self.lo) != 4 or len(self.hi) != 4:
            raise ValueError(f"TrimBounds: need 4 lower and upper bounds for {VARIABLES}")
        for n, a, b in zip(VARIABLES, self.lo, self.hi, strict=True):
            if not (np.isfinite(a) and np.isfinite(b) and a < b):
                raise ValueError(f"trim bound {n}: need finite lo < hi, got lo={a}, hi={b}")
        if self.lo[0] <= 0 or self.lo[2] <= 0 or self.lo[3] <= 0:
            raise ValueError(f"trim bounds: airspeed, frequency and amplitude must be > 0, "
                             f"got lo={self.lo}")
        if min(self.starts) < 1 or self.airspeed_scan < 2 or self.n_starts < 1:
            raise ValueError(f"trim starts {self.starts}, airspeed_scan {self.airspeed_scan}, "
                             f"n_starts {self.n_starts}: need >= 1, >= 2, >= 1")

    @classmethod
    def from_config(cls, cfg: Mapping[str, Mapping]) -> TrimBounds:
        """From ``mission.trim``: ``{variable: {lo, hi}}``, ``{fixed: {value}}``, ``search: {...}``."""
        lo = tuple(float(cfg[n]["lo"]) for n in VARIABLES)
        hi = tuple(float(cfg[n]["hi"]) for n in VARIABLES)
        fixed = {n: float(cfg.get(n, {"value": 0.0})["value"]) for n in FIXED}
        s = cfg.get("search", {})
        starts = tuple(int(s.get("starts", {}).get(n, d)) for n, d in
                       zip(VARIABLES[1:], (3, 4, 3), strict=True))
        return cls(lo, hi, fixed, starts, int(s.get("airspeed_scan", 12)),
                   int(s.get("n_starts", 3)))

    def scale(self, x) -> np.ndarray:
        lo, hi = np.asarray(self.lo), np.asarray(self.hi)
        return (np.asarray(x, dtype=float) - lo) / (hi - lo)

    def unscale(self, z) -> np.ndarray:
        lo, hi = np.asarray(self.lo), np.asarray(self.hi)
        return lo + np.asarray(z, dtype=float) * (hi - lo)

    def point(self, x) -> dict[str, float]:
        """Cycle inputs (without the voltage) of a trim vector."""
        return {**{n: float(v) for n, v in zip(VARIABLES, x, strict=True)},
                **{k: float(v) for k, v in self.fixed.items()}}

    def coarse(self) -> np.ndarray:
        """The coarse scan, shape ``(n_starts_grid, airspeed_scan, 4)``."""
        axes = [np.linspace(a, b, n) if n > 1 else np.array([0.5 * (a + b)])
                for a, b, n in zip(self.lo[1:], self.hi[1:], self.starts, strict=True)]
        u = np.linspace(self.lo[0], self.hi[0], self.airspeed_scan)
        g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
        out = np.empty((g.shape[0], u.size, 4))
        out[:, :, 0] = u[None, :]
        out[:, :, 1:] = g[:, None, :]
        return out


@dataclass(frozen=True)
class TrimConstraints:
    """What a trim must satisfy.

    Attributes
    ----------
    objective : str
        ``max_lift`` or ``endurance``.
    weight_N : float
        Vehicle weight including the battery. [N]
    strouhal_min, strouhal_max : float
        Admissible Strouhal range on the achieved amplitude. [-]
    thrust_tol_N : float
        Tolerance of steady flight ``|T - D|``. [N]
    lift_tol_N : float
        Tolerance of ``L = W`` (endurance). [N]
    """

    objective: str
    weight_N: float
    strouhal_min: float = 0.3
    strouhal_max: float = 0.4
    thrust_tol_N: float = 1e-3
    lift_tol_N: float = 1e-3

    def __post_init__(self):
        if self.objective not in OBJECTIVES:
            raise ValueError(f"trim objective {self.objective!r}: expected one of {OBJECTIVES}")
        if not self.strouhal_min <= self.strouhal_max:
            raise ValueError(f"Strouhal bounds {self.strouhal_min}, {self.strouhal_max}: "
                             "need min <= max (equal: a Strouhal target)")


@dataclass(frozen=True)
class TrimResult:
    """Outcome of one trim.

    Attributes
    ----------
    point : dict
        Chosen cycle inputs (without the voltage).
    averages : CycleAverages
        Cycle averages at the chosen point (from the evaluator that trimmed).
    flying : bool
        The trim satisfies every constraint and holds the weight.
    objective : str
        Objective actually solved (``max_lift`` when an endurance trim fell back to best effort).
    status : str
        ``ok``, ``below_weight`` (admissible but ``L < W``), ``lift_above_weight`` (endurance:
        every admissible steady-flight point of the box lifts more than the weight; the one of
        least power is kept and flies), ``strouhal_infeasible`` (steady flight exists but not
        inside the Strouhal band) or ``no_steady_flight``.
    active : tuple of str
        Active constraints (:func:`active_constraints`).
    n_evals : int
        Points evaluated.
    margin : float
        Actuator margin at the point. [-]
    """

    point: dict[str, float]
    averages: CycleAverages
    flying: bool
    objective: str
    status: str
    active: tuple[str, ...]
    n_evals: int
    margin: float

    @property
    def x(self) -> np.ndarray:
        return np.array([self.point[n] for n in VARIABLES])


def row_averages(vals: Mapping[str, np.ndarray], i: int, K2: float) -> CycleAverages:
    """Row ``i`` of an evaluator's output as :class:`CycleAverages`."""
    ok = bool(vals["ok"][i])
    return CycleAverages(K2=float(K2), feasible=ok, converged=ok,
                         **{c: float(vals[c][i]) for c in NUMERIC_FIELDS})


def active_constraints(x, vals: Mapping[str, np.ndarray], i: int, bounds: TrimBounds,
                       c: TrimConstraints, objective: str, tol: float = 2e-3) -> tuple[str, ...]:
    """Constraints active at row ``i`` (``x`` its trim vector), in a fixed order.

    ``strouhal_*`` within ``tol`` of the bound, ``servo_bandwidth`` when the achieved amplitude is
    more than 0.2 % below the command (the velocity-saturated servo cuts the stroke) or, for an
    evaluator that admits only commands within the bandwidth, its ``bandwidth_margin`` is below
    ``tol``; bounds within ``tol`` of the scaled box.
    """
    out = ["steady_flight"]
    if objective == "endurance":
        out.append("lift_equals_weight")
    st = float(vals["strouhal"][i])
    if st <= c.strouhal_min + tol:
        out.append("strouhal_min")
    if st >= c.strouhal_max - tol:
        out.append("strouhal_max")
    if float(vals["achieved_amplitude_rad"][i]) < x[3] * (1 - 2e-3) or (
            "bandwidth_margin" in vals and float(vals["bandwidth_margin"][i]) < tol):
        out.append("servo_bandwidth")
    if float(vals["margin"][i]) < tol:
        out.append("actuator_margin")
    z = bounds.scale(x)
    for n, zi in zip(VARIABLES, z, strict=True):
        if zi <= tol:
            out.append(f"{n}_lo")
        if zi >= 1 - tol:
            out.append(f"{n}_hi")
    return tuple(out)


class _Problem:
    """One trim problem on an evaluator: cached single-point and gradient evaluations."""

    def __init__(self, evaluate, bounds: TrimBounds, c: TrimConstraints, objective: str, V: float,
                 h: float):
        self.ev, self.b, self.c, self.obj, self.V, self.h = evaluate, bounds, c, objective, V, h
        self.n = 0
        self._cache: dict[bytes, tuple[np.ndarray, dict]] = {}

    def values(self, Z: np.ndarray) -> dict[str, np.ndarray]:
        Z = np.atleast_2d(np.asarray(Z, dtype=float))
        self.n += Z.shape[0]
        return self.ev(self.b.unscale(Z), self.V)

    def _f(self, v):
        """Objective (to minimise) and constraint vectors ``(eq, ineq)`` from values ``v``."""
        c = self.c
        tscale = max(c.weight_N, 0.1)
        eq = [(v["thrust_N"] - v["drag_N"]) / tscale]
        if self.obj == "endurance":
            eq.append((v["lift_N"] - c.weight_N) / tscale)
            f = v["mean_power_W"]
        else:
            f = -(v["lift_N"] - c.weight_N) / tscale
        ineq = [(v["strouhal"] - c.strouhal_min) * 10, (c.strouhal_max - v["strouhal"]) * 10,
                v["margin"]]
        return f, np.stack(eq), np.stack(ineq)

    def _df(self, g):
        """Derivatives of :meth:`_f` in the scaled variables from the evaluator's derivatives
        ``g`` (``(1, 4)`` per average, unscaled): ``_f`` is linear in the averages."""
        c = self.c
        tscale = max(c.weight_N, 0.1)
        span = np.asarray(self.b.hi) - np.asarray(self.b.lo)
        dthr = (g["thrust_N"][0] - g["drag_N"][0]) * span / tscale
        dlift = g["lift_N"][0] * span / tscale
        if self.obj == "endurance":
            deq = np.stack([dthr, dlift])
            df = g["mean_power_W"][0] * span
        else:
            deq = dthr[None, :]
            df = -dlift
        dst = g["strouhal"][0] * span * 10
        dineq = np.stack([dst, -dst, g["margin"][0] * span])
        return df, deq, dineq

    def at(self, z, derivatives: bool = True):
        """Objective, eq, ineq at ``z`` and, with ``derivatives``, their Jacobians: the
        evaluator's exact derivatives when it has them (``evaluate.jacobian``, the surrogate),
        else forward differences.

        The forward differences (4 more points) are evaluated only when a Jacobian is asked
        for: SLSQP's line search asks for the values alone at most of its trial points (136 of
        165 points of a direct-path trim of wing C). The evaluators are row by row, so the
        numbers are the same as from one batch of 5 points.
        """
        z = np.clip(np.asarray(z, dtype=float), 0.0, 1.0)
        key = z.tobytes()
        hit = self._cache.get(key)
        if hit is None:
            jac = getattr(self.ev, "jacobian", None)
            if jac is not None:
                self.n += 1
                v, g = jac(self.b.unscale(z[None]), self.V)
                f, eq, ineq = self._f(v)
                df, deq, dineq = self._df(g)
                hit = {"f": float(f[0]), "eq": eq[:, 0], "ineq": ineq[:, 0],
                       "df": df, "deq": deq, "dineq": dineq}
            else:
                f, eq, ineq = self._f(self.values(z[None]))
                hit = {"f": float(f[0]), "eq": eq[:, 0], "ineq": ineq[:, 0]}
            self._cache = {key: hit}
        if derivatives and "df" not in hit:
            steps = np.where(z + self.h <= 1.0, self.h, -self.h)
            f, eq, ineq = self._f(self.values(z + np.diag(steps)))
            d = steps[None, :]
            hit.update(df=(f - hit["f"]) / steps, deq=(eq - hit["eq"][:, None]) / d,
                       dineq=(ineq - hit["ineq"][:, None]) / d)
        return hit


def _roots(X: np.ndarray, v: Mapping[str, np.ndarray], bounds: TrimBounds):
    """Steady-flight roots of every start's airspeed scan inside the box: rows ``(x, weight,
    k)`` per root (where the evaluator's ``scan_ok`` says so if it has one, else where it is
    ``ok`` with a margin >= 0)."""
    n_s, n_u = X.shape[:2]
    g = (v["thrust_N"] - v["drag_N"]).reshape(n_s, n_u)
    z = bounds.scale(X.reshape(-1, 4))
    inside = np.all((z >= -1e-12) & (z <= 1 + 1e-12), axis=1)
    ok = (np.asarray(v["scan_ok"], dtype=bool) if "scan_ok" in v
          else np.asarray(v["ok"], dtype=bool) & (v["margin"] >= 0))
    ok = (ok & inside).reshape(n_s, n_u)
    out = []
    for s in range(n_s):
        for k in range(n_u - 1):
            if ok[s, k] and ok[s, k + 1] and g[s, k] >= 0 > g[s, k + 1]:
                w = g[s, k] / (g[s, k] - g[s, k + 1])
                out.append(((1 - w) * X[s, k] + w * X[s, k + 1], w, s * n_u + k))
    return out


def _interp_row(v, flat_k: int, w: float) -> dict[str, float]:
    return {n: (1 - w) * float(np.ravel(v[n])[flat_k]) + w * float(np.ravel(v[n])[flat_k + 1])
            for n in (*NUMERIC_FIELDS, "margin")}


def _penalised(r, c: TrimConstraints, objective: str) -> float:
    """Score (to maximise) of a coarse root, with the Strouhal and lift violations penalised."""
    viol = max(c.strouhal_min - r["strouhal"], 0) + max(r["strouhal"] - c.strouhal_max, 0)
    if objective == "max_lift":
        return r["lift_N"] - c.weight_N - 50 * viol
    return -r["mean_power_W"] - 50 * (viol + 0.2 * abs(r["lift_N"] - c.weight_N))


def _satisfied(v, i: int, c: TrimConstraints, objective: str, slack: float = 1.0) -> bool:
    # the margin is met to 1e-9 (SLSQP ends on an active margin with round-off of ~1e-11)
    if not (bool(v["ok"][i]) and float(v["margin"][i]) >= -1e-9
            and np.isfinite(float(v["lift_N"][i]))):
        return False
    st = float(v["strouhal"][i])
    if not (c.strouhal_min - 1e-6 <= st <= c.strouhal_max + 1e-6):
        return False
    if abs(float(v["thrust_N"][i] - v["drag_N"][i])) > c.thrust_tol_N * slack:
        return False
    return not (objective == "endurance"
                and abs(float(v["lift_N"][i]) - c.weight_N) > c.lift_tol_N * slack)


def _polish_airspeed(p: _Problem, x: np.ndarray, bracket: tuple[float, float]) -> np.ndarray:
    """Airspeed of ``T = D`` at fixed (body angle, f, A) in a bracket, by Brent's method."""
    def g(u):
        v = p.values(p.b.scale([u, *x[1:]]))
        return float(v["thrust_N"][0] - v["drag_N"][0])

    a, b = bracket
    ga, gb = g(a), g(b)
    if not (np.isfinite(ga) and np.isfinite(gb)) or ga * gb > 0:
        return x
    u = brentq(g, a, b, xtol=1e-6, rtol=1e-9, maxiter=50) if ga * gb < 0 else (a if ga == 0 else b)
    return np.array([u, *x[1:]])


def _refine(p: _Problem, z0: np.ndarray, maxiter: int) -> np.ndarray:
    def value(name):
        return lambda z: p.at(z, derivatives=False)[name]

    def derivative(name):
        return lambda z: p.at(z)[name]

    cons = [{"type": "eq", "fun": value("eq"), "jac": derivative("deq")},
            {"type": "ineq", "fun": value("ineq"), "jac": derivative("dineq")}]
    res = minimize(value("f"), z0, jac=derivative("df"), method="SLSQP",
                   bounds=[(0.0, 1.0)] * 4, constraints=cons,
                   options={"maxiter": maxiter, "ftol": 1e-9})
    return np.clip(res.x, 0.0, 1.0)


def coarse_points(evaluate: PointsEvaluator, bounds: TrimBounds) -> np.ndarray:
    """The coarse scan of a trim on ``evaluate``, shape ``(starts, airspeed_scan, 4)``: the
    evaluator's own (``evaluate.coarse(bounds)``, e.g. a surrogate on a Strouhal axis scans the
    airspeeds of its Strouhal domain) or :meth:`TrimBounds.coarse`; airspeeds ascending."""
    own = getattr(evaluate, "coarse", None)
    return own(bounds) if own is not None else bounds.coarse()


def coarse_scan(evaluate: PointsEvaluator, bounds: TrimBounds, voltage_V: float
                ) -> dict[str, np.ndarray]:
    """The evaluator's values on the coarse scan (:func:`coarse_points`) at ``voltage_V`` (the
    ``scan`` argument of :func:`trim`)."""
    # through scale/unscale, bit for bit the points trim() evaluates itself
    X = coarse_points(evaluate, bounds).reshape(-1, 4)
    return evaluate(bounds.unscale(bounds.scale(X)), float(voltage_V))


def trim(evaluate: PointsEvaluator, bounds: TrimBounds, constraints: TrimConstraints,
         voltage_V: float, K2: float = 1.0, fd_step: float = 2e-3,
         maxiter: int = 25, starts=(), lift_trim: TrimResult | None = None,
         scan: Mapping[str, np.ndarray] | None = None, memo: dict | None = None) -> TrimResult:
    """Trim the vehicle at one battery voltage (module docstring: algorithm and statuses).

    Parameters
    ----------
    evaluate : callable
        ``evaluate(X, voltage_V) -> dict`` of arrays (module docstring).
    bounds : TrimBounds
        Box and coarse grid.
    constraints : TrimConstraints
        Objective, weight, Strouhal band, tolerances.
    voltage_V : float
        Battery terminal voltage. [V]
    K2 : float, optional
        Rate exponent stored in the returned averages. [-]
    fd_step : float, optional
        Forward-difference step in the scaled variables. [-]
    maxiter : int, optional
        SLSQP iterations per start.
    starts : sequence of array_like, optional
        Further trim vectors refined by SLSQP besides the coarse roots (e.g. the trims at the
        neighbouring voltage nodes of :mod:`fwav_ident.simulation.trimtable`); clipped to the box.
    lift_trim : TrimResult, optional
        Endurance only: the ``max_lift`` trim at this voltage and weight, already solved (a node
        of a ``max_lift`` curve); used where no coarse root holds the weight instead of solving
        that trim again.
    scan : dict of arrays, optional
        The evaluator's values on the coarse scan (:meth:`TrimBounds.coarse`) at this voltage,
        already computed (:func:`coarse_scan`; it depends on neither the objective nor the
        weight, so the curves of one wing share it).
    memo : dict, optional
        ``{start: refined point}`` of earlier trims with the same evaluator, constraints and
        voltage (a curve's node trimmed again in its upward sweep): a start refined before is
        not refined again (SLSQP is deterministic, so the result is the same).

    Returns
    -------
    TrimResult
        Always a result; ``flying`` says whether it holds the weight in steady flight.
    """
    c, V = constraints, float(voltage_V)
    objective = c.objective
    X = coarse_points(evaluate, bounds)
    p = _Problem(evaluate, bounds, c, objective, V, fd_step)
    flatX = X.reshape(-1, 4)
    v = p.values(bounds.scale(flatX)) if scan is None else scan
    roots = _roots(X, v, bounds)
    if not roots:
        g = np.where(np.asarray(v["ok"], dtype=bool), v["thrust_N"] - v["drag_N"], -np.inf)
        i = int(np.argmax(g)) if np.isfinite(g).any() else 0
        return TrimResult(bounds.point(flatX[i]), row_averages(v, i, K2), False, objective,
                          "no_steady_flight", (), p.n, float(v["margin"][i]))
    starts = list(starts)
    if objective == "endurance" and not any(
            _interp_row(v, k, w)["lift_N"] >= c.weight_N for _, w, k in roots):
        # no coarse steady-flight root holds the weight: the maximum-lift trim decides; if it
        # holds the weight it is one more start of the endurance refinement, else it is the
        # best effort (does not fly)
        res = lift_trim if lift_trim is not None else trim(
            evaluate, bounds, TrimConstraints("max_lift", c.weight_N, c.strouhal_min,
                                              c.strouhal_max, c.thrust_tol_N, c.lift_tol_N),
            V, K2, fd_step, maxiter, starts, scan=scan)
        if lift_trim is not None:
            # a max_lift trim solved with another weight: its flying and status follow this one
            flying = res.status in ("ok", "below_weight") and \
                res.averages.lift_N >= c.weight_N - c.lift_tol_N
            res = dataclasses.replace(res, flying=bool(flying), n_evals=0, status=(
                ("ok" if flying else "below_weight") if res.status in ("ok", "below_weight")
                else res.status))
        if not res.flying:
            return TrimResult(res.point, res.averages, False, "max_lift",
                              res.status if res.status != "ok" else "below_weight", res.active,
                              res.n_evals + p.n, res.margin)
        p.n += res.n_evals
        starts.append(res.x)
    scored = sorted(((-_penalised(_interp_row(v, k, w), c, objective), i, x, k)
                     for i, (x, w, k) in enumerate(roots)), key=lambda t: (t[0], t[1]))
    extra = [np.clip(bounds.scale(x0), 0.0, 1.0) for x0 in starts]
    memo = {} if memo is None else memo

    def refine(z0):
        key = np.asarray(z0, dtype=float).tobytes()
        if key not in memo:
            memo[key] = _refine(p, z0, maxiter)
        return memo[key]

    cands = [bounds.unscale(refine(z0))
             for z0 in [bounds.scale(x0) for _, _, x0, _ in scored[:bounds.n_starts]] + extra]
    # the extra starts compete unrefined too: a start that already meets every constraint is
    # never lost to a refinement that leaves the admissible set
    C = np.array(cands + [bounds.unscale(z) for z in extra])
    vc = p.values(bounds.scale(C))
    good = [i for i in range(len(C)) if _satisfied(vc, i, c, objective)]
    if not good:
        # no refinement met every constraint: the coarse roots, airspeed polished to T = D
        C = np.array([_polish_airspeed(p, x0, (flatX[k][0], flatX[k + 1][0]))
                      for _, _, x0, k in scored[:bounds.n_starts]])
        vc = p.values(bounds.scale(C))
        good = [i for i in range(len(C)) if _satisfied(vc, i, c, objective)]
    sign = 1.0 if objective == "max_lift" else -1.0
    score = sign * np.where(objective == "max_lift", vc["lift_N"], vc["mean_power_W"])
    lift_ok = [] if good or objective != "endurance" else [
        i for i in range(len(C)) if _satisfied(vc, i, c, "max_lift")
        and vc["lift_N"][i] >= c.weight_N]
    if good:
        i = max(good, key=lambda j: (score[j], -j))
        status = "ok"
    elif lift_ok:
        # endurance: every steady-flight point of the box lifts more than the weight (a bound
        # of the box prevents L = W): the least power among them, flagged
        i = max(lift_ok, key=lambda j: (score[j], -j))
        status = "lift_above_weight"
    else:
        # steady flight exists but no candidate meets the band: closest to it
        dist = np.abs(np.clip(vc["strouhal"], c.strouhal_min, c.strouhal_max) - vc["strouhal"])
        dist = np.where(np.asarray(vc["ok"], dtype=bool), dist, np.inf)
        i = int(np.argmin(dist))
        status = "strouhal_infeasible"
    a = row_averages(vc, i, K2)
    flying = status in ("ok", "lift_above_weight") and a.lift_N >= c.weight_N - c.lift_tol_N
    if status == "ok" and not flying:
        status = "below_weight"
    if status == "strouhal_infeasible":
        active = ()
    elif status == "lift_above_weight":
        active = active_constraints(C[i], vc, i, bounds, c, "max_lift") + ("lift_above_weight",)
    else:
        active = active_constraints(C[i], vc, i, bounds, c, objective)
    return TrimResult(bounds.point(C[i]), a, bool(flying), objective, status, active, p.n,
                      float(vc["margin"][i]))
