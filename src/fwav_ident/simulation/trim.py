"""Trim of the flapping-wing vehicle at one mission step (docs/equations.md section 8.3, [Roberts2019, secs. Results, Discussion]).

At a battery voltage the trim chooses the cycle inputs ``x = (airspeed, body angle, tail angle,
flapping frequency, commanded amplitude)`` for one of two objectives:

* ``max_lift``: maximise the net lift ``L - W``;
* ``endurance``: lift equal to weight and thrust at least the drag, at minimum electrical power
  (the lattice search keeps ``L >= W``; the result is then blended with its airspeed neighbour to
  ``L = W`` exactly, see :func:`_equalise`);

subject to ``St_min <= St <= St_max`` on the *achieved* amplitude (candidates outside are
rejected, docs/model-forms.md section 5), actuator feasibility and a converged cycle. With
``require_thrust`` (the default) ``max_lift`` also requires ``T >= D`` (steady level flight).

Algorithm (deterministic): ``exhaustive`` (default) scores every lattice point and keeps the best
(the lattice is small: a few hundred points); ``compass`` is the cheaper alternative: every
variable lives on a lattice ``lo + k*h`` with
``h = (hi - lo)/((coarse - 1)*2**refine)``. A cold start evaluates the full coarse grid
(``k`` multiples of ``2**refine``) and then runs a compass (pattern) search from each of the
``n_starts`` best admissible points, halving the step from ``2**refine`` to 1 lattice unit. The
compass moves are the axis moves plus moves of the airspeed together with one other variable,
because the Strouhal band ``f*A/U`` is a narrow diagonal valley that axis moves alone cannot follow
(the lift optimum sits on its edge ``St = St_min``, [Roberts2019, secs. Aeroelastic model, Results]). A warm start (the previous mission
step's trim) runs the compass search from that point with a small step and falls back to the
cold start when no admissible point is found around it. Candidates are compared by score with a
fixed visiting order, ties kept, so a given evaluator always returns the same trim.

References
----------
[Roberts2019] (sec. Aeroelastic model: the Strouhal bounds; secs. Results and Discussion: trim at
each time step, lift equal to weight); docs/equations.md sections 8.1-8.3; docs/model-forms.md section 5.
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Callable, Hashable, Mapping
from dataclasses import dataclass

import numpy as np

from fwav_ident.simulation.cyclecache import CycleAverages, interpolate

#: A 20-point trim lattice (``mission.trim`` form) for quick checks: the fast-vs-direct tests
#: and the full-mission benchmark run the direct path on it.
REDUCED_TRIM = {
    "airspeed_m_s": {"lo": 4.0, "hi": 8.0, "coarse": 5, "refine": 0},
    "body_angle_rad": {"lo": 0.35, "hi": 0.5, "coarse": 2, "refine": 0},
    "tail_angle_rad": {"value": 0.0},
    "flap_frequency_Hz": {"lo": 4.0, "hi": 5.0, "coarse": 2, "refine": 0},
    "amplitude_rad": {"value": 0.436},
    "mean_angle_rad": {"value": 0.0},
}

#: Cycle inputs a trim may vary (the CycleInput fields other than the voltage).
TRIM_FIELDS = ("airspeed_m_s", "body_angle_rad", "tail_angle_rad", "flap_frequency_Hz",
               "amplitude_rad", "mean_angle_rad")
OBJECTIVES = ("max_lift", "endurance")

Evaluator = Callable[[Hashable, Mapping[str, float], float], CycleAverages]


@dataclass(frozen=True)
class TrimVariable:
    """One trim variable on a lattice.

    Attributes
    ----------
    name : str
        CycleInput field name.
    lo, hi : float
        Range (SI units of the field). ``lo == hi`` or ``coarse == 1`` fixes the variable.
    coarse : int
        Points of the coarse grid (>= 1).
    refine : int
        Halvings of the coarse step in the local search (>= 0).
    """

    name: str
    lo: float
    hi: float
    coarse: int = 1
    refine: int = 0

    def __post_init__(self):
        if self.name not in TRIM_FIELDS:
            raise ValueError(f"trim variable {self.name!r}: expected one of {TRIM_FIELDS}")
        if self.hi < self.lo or self.coarse < 1 or self.refine < 0:
            raise ValueError(f"trim variable {self.name}: need lo <= hi, coarse >= 1, refine >= 0; "
                             f"got lo={self.lo}, hi={self.hi}, coarse={self.coarse}, refine={self.refine}")

    @property
    def fixed(self) -> bool:
        return self.coarse == 1 or self.hi == self.lo

    @property
    def n_max(self) -> int:
        """Largest lattice index."""
        return 0 if self.fixed else (self.coarse - 1) * 2 ** self.refine

    @property
    def unit(self) -> int:
        """Lattice units per coarse step."""
        return 2 ** self.refine

    def value(self, k: int) -> float:
        if self.fixed:
            return float(self.lo)
        return float(self.lo + (self.hi - self.lo) * k / self.n_max)

    def index(self, value: float) -> int:
        """Nearest lattice index of a value (clipped to the range)."""
        if self.fixed:
            return 0
        return int(np.clip(round((value - self.lo) / (self.hi - self.lo) * self.n_max), 0, self.n_max))


@dataclass(frozen=True)
class TrimSpace:
    """The lattice of trim candidates: one :class:`TrimVariable` per CycleInput field."""

    variables: tuple[TrimVariable, ...]

    def __post_init__(self):
        names = [v.name for v in self.variables]
        missing = set(TRIM_FIELDS) - set(names)
        if missing or len(names) != len(set(names)):
            raise ValueError(f"TrimSpace: need each of {TRIM_FIELDS} exactly once, got {names}")

    @classmethod
    def from_config(cls, cfg: Mapping[str, Mapping]) -> TrimSpace:
        """Build from ``{field: {lo, hi, coarse, refine}}`` or ``{field: {value: v}}``."""
        out = []
        for name in TRIM_FIELDS:
            c = cfg[name]
            if "value" in c:
                out.append(TrimVariable(name, float(c["value"]), float(c["value"])))
            else:
                out.append(TrimVariable(name, float(c["lo"]), float(c["hi"]), int(c.get("coarse", 3)),
                                        int(c.get("refine", 2))))
        return cls(tuple(out))

    def point(self, key: tuple[int, ...]) -> dict[str, float]:
        return {v.name: v.value(k) for v, k in zip(self.variables, key, strict=True)}

    def key(self, point: Mapping[str, float]) -> tuple[int, ...]:
        return tuple(v.index(point[v.name]) for v in self.variables)

    def coarse_keys(self, airspeed_level: int = 0) -> list[tuple[int, ...]]:
        """Keys of the coarse grid; ``airspeed_level`` halvings of the airspeed step only.

        ``airspeed_level = l > 0`` returns only the keys that the level ``l - 1`` grid lacks.
        """
        axes = []
        for v in self.variables:
            if v.fixed:
                axes.append(range(1))
            elif v.name == "airspeed_m_s" and airspeed_level > 0:
                h = max(v.unit >> airspeed_level, 1)
                axes.append([k for k in range(0, v.n_max + 1, h) if k % (2 * h) != 0 or 2 * h > v.unit])
            else:
                axes.append(range(0, v.n_max + 1, v.unit))
        return list(itertools.product(*axes))

    def all_keys(self) -> list[tuple[int, ...]]:
        """Every key of the lattice, in lexicographic order."""
        return list(self.keys)

    @functools.cached_property
    def keys(self) -> tuple[tuple[int, ...], ...]:
        """Every key of the lattice, in lexicographic order (cached)."""
        return tuple(itertools.product(*[range(v.n_max + 1) for v in self.variables]))

    @property
    def size(self) -> int:
        return int(np.prod([v.n_max + 1 for v in self.variables]))

    def neighbours(self, key: tuple[int, ...], step: int) -> list[tuple[int, ...]]:
        """Axis neighbours ``key +- step*e_d`` inside the lattice."""
        out = []
        for d, v in enumerate(self.variables):
            if v.fixed:
                continue
            for s in (step, -step):
                k = key[d] + s
                if 0 <= k <= v.n_max:
                    out.append(key[:d] + (k,) + key[d + 1:])
        return out

    def diagonal_neighbours(self, key: tuple[int, ...], step: int) -> list[tuple[int, ...]]:
        """Neighbours moving the airspeed together with one other variable (both signs).

        The Strouhal band ``f*A/U`` is a narrow diagonal valley in (airspeed, frequency, amplitude);
        axis moves alone stall at its edge, these moves follow it.
        """
        names = [v.name for v in self.variables]
        a = names.index("airspeed_m_s")
        va = self.variables[a]
        if va.fixed:
            return []
        out = []
        for d, v in enumerate(self.variables):
            if v.fixed or d == a:
                continue
            for sa, sd in ((step, step), (step, -step), (-step, step), (-step, -step)):
                ka, kd = key[a] + sa, key[d] + sd
                if 0 <= ka <= va.n_max and 0 <= kd <= v.n_max:
                    k = list(key)
                    k[a], k[d] = ka, kd
                    out.append(tuple(k))
        return out

    @property
    def airspeed_refine(self) -> int:
        v = self.variables[[x.name for x in self.variables].index("airspeed_m_s")]
        return 0 if v.fixed else v.refine

    @property
    def max_unit(self) -> int:
        return max([v.unit for v in self.variables if not v.fixed], default=1)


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
    require_thrust : bool
        Require mean thrust >= mean drag (steady level flight).
    """

    objective: str
    weight_N: float
    strouhal_min: float = 0.3
    strouhal_max: float = 0.4
    require_thrust: bool = True

    def __post_init__(self):
        if self.objective not in OBJECTIVES:
            raise ValueError(f"trim objective {self.objective!r}: expected one of {OBJECTIVES}")


@dataclass(frozen=True)
class TrimResult:
    """Outcome of one trim.

    Attributes
    ----------
    key : tuple of int
        Lattice key of the chosen point.
    point : dict
        Chosen cycle inputs (without the voltage).
    averages : CycleAverages
        Cycle averages at the chosen point.
    flying : bool
        Whether the trim holds the weight (``L >= W``, plus ``T >= D`` if required).
    objective : str
        Objective actually solved (``max_lift`` when an endurance trim fell back to best effort).
    n_evals : int
        Evaluator calls made.
    """

    key: tuple[int, ...]
    point: dict[str, float]
    averages: CycleAverages
    flying: bool
    objective: str
    n_evals: int


def admissible(a: CycleAverages, c: TrimConstraints) -> bool:
    """Converged, actuator-feasible, Strouhal within bounds and (optionally) thrust >= drag."""
    if not (a.converged and a.feasible and np.isfinite(a.lift_N) and np.isfinite(a.strouhal)):
        return False
    if not (c.strouhal_min <= a.strouhal <= c.strouhal_max):
        return False
    return not (c.require_thrust and a.thrust_N < a.drag_N)


def score(a: CycleAverages, c: TrimConstraints, objective: str) -> float | None:
    """Score to maximise, ``None`` for a rejected candidate."""
    if not admissible(a, c):
        return None
    if objective == "max_lift":
        return a.lift_N - c.weight_N
    if a.lift_N < c.weight_N:
        return None
    return -a.mean_power_W


def _best_of_batch(evaluate, space: TrimSpace, c: TrimConstraints, objective: str,
                   voltage_V: float) -> tuple[int, ...] | None:
    """Vectorised exhaustive search on a table evaluator (same scores as :func:`score`)."""
    a, ok = evaluate.batch(space, voltage_V, constraints=c)
    lift, st = a["lift_N"], a["strouhal"]
    adm = ok & np.isfinite(lift) & np.isfinite(st) & (st >= c.strouhal_min) & (st <= c.strouhal_max)
    if c.require_thrust:
        adm &= a["thrust_N"] >= a["drag_N"]
    if objective == "max_lift":
        s = np.where(adm, lift - c.weight_N, -np.inf)
    else:
        s = np.where(adm & (lift >= c.weight_N), -a["mean_power_W"], -np.inf)
    if not np.isfinite(s).any():
        return None
    return space.keys[int(np.argmax(s))]


def _compass(ev, space: TrimSpace, best: tuple[int, ...], step: int) -> tuple[int, ...]:
    """Compass search (axis and airspeed-diagonal moves, first improvement) halving the step."""
    while step >= 1:
        improved = True
        while improved:
            improved = False
            for k in space.neighbours(best, step) + space.diagonal_neighbours(best, step):
                s = ev(k)[0]
                if s is not None and s > ev(best)[0] + 1e-12:
                    best, improved = k, True
                    break
        step //= 2
    return best


def _search(evaluate: Evaluator, space: TrimSpace, c: TrimConstraints, objective: str,
            voltage_V: float, start: tuple[int, ...] | None, warm_step: int, n_starts: int,
            method: str = "exhaustive"):
    n = 0
    memo: dict[tuple[int, ...], tuple[float | None, CycleAverages]] = {}

    def ev(key):
        nonlocal n
        if key not in memo:
            n += 1
            a = evaluate(key, space.point(key), voltage_V)
            memo[key] = (score(a, c, objective), a)
        return memo[key]

    if method == "exhaustive" and hasattr(evaluate, "batch"):
        best = _best_of_batch(evaluate, space, c, objective, voltage_V)
        if best is not None:
            ev(best)
        return best, space.size, memo
    if method == "exhaustive":
        best = None
        for k in space.all_keys():
            sc = ev(k)[0]
            if sc is not None and (best is None or sc > memo[best][0] + 1e-12):
                best = k
        return best, n, memo
    if method != "compass":
        raise ValueError(f"trim search method {method!r}: expected 'exhaustive' or 'compass'")
    starts: list[tuple[int, ...]] = []
    step = warm_step
    if start is not None:
        s, _ = ev(start)
        if s is not None:
            starts = [start]
        else:
            cands = [(ev(k)[0], k) for k in space.neighbours(start, warm_step)]
            cands = [(s, k) for s, k in cands if s is not None]
            if cands:
                starts = [max(cands, key=lambda sk: sk[0])[1]]
    if not starts:
        # coarse grid; if nothing is admissible, fill in the airspeed axis (the Strouhal band is
        # narrow in airspeed) down to the lattice step before giving up
        level, scored = 0, []
        while not scored and level <= space.airspeed_refine:
            cand = [(ev(k)[0], i, k) for i, k in enumerate(space.coarse_keys(level))]
            scored = sorted((x for x in cand if x[0] is not None), key=lambda x: (-x[0], x[1]))
            level += 1
        starts = [k for _, _, k in scored[:n_starts]]
        step = space.max_unit
    if not starts:
        return None, n, memo
    best = None
    for k0 in starts:
        k = _compass(ev, space, k0, step)
        if best is None or ev(k)[0] > ev(best)[0] + 1e-12:
            best = k
    return best, n, memo


def trim(evaluate: Evaluator, space: TrimSpace, constraints: TrimConstraints, voltage_V: float,
         start: tuple[int, ...] | None = None, warm_step: int = 1,
         n_starts: int = 3, method: str = "exhaustive") -> TrimResult | None:
    """Trim the vehicle at one battery voltage.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(key, point, voltage_V) -> CycleAverages`` (direct or tabulated, see
        :mod:`fwav_ident.simulation.cyclecache`, :mod:`fwav_ident.simulation.bandtable`).
    space : TrimSpace
        Lattice of candidates.
    constraints : TrimConstraints
        Objective, weight, Strouhal bounds.
    voltage_V : float
        Battery terminal voltage for the cycle. [V]
    start : tuple of int, optional
        Lattice key to warm-start from (the previous step's trim).
    warm_step : int, optional
        Initial compass step of a warm start, in lattice units.
    n_starts : int, optional
        Best coarse-grid points a cold start runs the compass search from.
    method : str, optional
        ``exhaustive`` (every lattice point: the global lattice optimum, independent of history
        and of the visiting order) or ``compass`` (coarse grid plus compass search: fewer cycles,
        but it may settle in a local optimum of the multimodal Strouhal-constrained landscape).

    Returns
    -------
    TrimResult or None
        ``None`` when no admissible candidate exists at all (the Strouhal bounds and actuator limits
        cannot be met). An endurance trim with no candidate holding the weight falls back to the
        best-effort ``max_lift`` trim with ``flying = False``.
    """
    objective = constraints.objective
    best, n, memo = _search(evaluate, space, constraints, objective, voltage_V, start, warm_step,
                            n_starts, method)
    if best is None and objective == "endurance":
        objective = "max_lift"
        best, n2, memo = _search(evaluate, space, constraints, objective, voltage_V, start, warm_step,
                            n_starts, method)
        n += n2
    if best is None:
        return None
    a = memo[best][1]
    point = space.point(best)
    if objective == "endurance":
        point, a, n_eq = _equalise(evaluate, space, constraints, voltage_V, best, a)
        n += n_eq
    flying = a.lift_N >= constraints.weight_N * (1 - 1e-9) and admissible(a, constraints)
    return TrimResult(key=best, point=point, averages=a, flying=bool(flying),
                      objective=objective, n_evals=n)


def _equalise(evaluate: Evaluator, space: TrimSpace, c: TrimConstraints, voltage_V: float,
              best: tuple[int, ...], a: CycleAverages):
    """Blend the endurance trim with an airspeed neighbour so that lift equals weight exactly.

    The lattice trim holds ``L >= W`` with some excess. Along the airspeed axis the neighbour with
    ``L < W`` (admissible otherwise) brackets ``L = W``; the averages are interpolated linearly
    between the two points at the blend weight ``w = (L - W)/(L - L_nb)`` and the airspeed likewise
    (the pilot's trim speed, [Roberts2019, sec. Results]). Both points come from the same evaluator, so the direct and
    the tabulated path make the same approximation. Without such a neighbour the lattice point is
    kept.
    """
    names = [v.name for v in space.variables]
    d = names.index("airspeed_m_s")
    var = space.variables[d]
    out = (space.point(best), a, 0)
    if var.fixed or a.lift_N <= c.weight_N:
        return out
    n = 0
    best_power = None
    for s in (-1, 1):
        k = best[d] + s
        if not 0 <= k <= var.n_max:
            continue
        key = best[:d] + (k,) + best[d + 1:]
        nb = evaluate(key, space.point(key), voltage_V)
        n += 1
        if not admissible(nb, c) or nb.lift_N >= c.weight_N:
            continue
        w = (a.lift_N - c.weight_N) / (a.lift_N - nb.lift_N)
        blend = interpolate(a, nb, w)
        if admissible(blend, c) and (best_power is None or blend.mean_power_W < best_power):
            point = space.point(best)
            point["airspeed_m_s"] = (1 - w) * var.value(best[d]) + w * var.value(k)
            best_power = blend.mean_power_W
            out = (point, blend, 0)
    return out[0], out[1], n
