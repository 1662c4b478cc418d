"""Endurance trim curves of a parameter draw, warm-started along the curve.

A draw moves the parameters by a fraction of a per cent, so its endurance trims lie next to the
neighbouring node's and the neighbouring capacity's. :func:`warm_curve` therefore solves each
node by **one** refinement (the continuous trim's own SLSQP problem,
:func:`fwav_ident.simulation.trim.trim`) from the trim of the node above on the same curve (the
first node: from the first node of the previous capacity's curve), instead of the coarse
multi-start and the two sweeps of :func:`fwav_ident.simulation.trimtable.solve_curve`. A node
whose warm refinement does not meet every constraint, or that changes status or objective
against its start, is trimmed in full (multi-start, the warm start as one more start), and the
up sweep of ``solve_curve`` follows (a node that is not ``ok`` above one that is, re-trimmed from
the lower node's trim). The
``max_lift`` curve, which decides where an endurance node cannot hold the weight, is solved in
full (:func:`~fwav_ident.simulation.trimtable.solve_curve`).

Stated approximation: the warm curve follows the branch of optima it starts on; where another
branch of the trim box becomes better inside the draw's parameter change, the full curve would
jump to it and the warm one does not. Tested against the full curve
(tests/test_uncertainty_warmcurve.py): the same status at every node and the power within the
trim's tolerances.

References
----------
docs/uncertainty.md section 4 ("Cost"); docs/mission.md ("Trim over the voltage").
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from fwav_ident.simulation.trim import (
    TrimBounds,
    TrimConstraints,
    TrimResult,
    _Problem,
    _refine,
    _satisfied,
    active_constraints,
    row_averages,
    trim,
)
from fwav_ident.simulation.trimtable import (
    ADMISSIBLE,
    CurveTrimmer,
    _better,
    flying_status,
    up_sweep,
)


def warm_trim(evaluate, bounds: TrimBounds, constraints: TrimConstraints, voltage_V: float,
              x0, K2: float = 1.0, fd_step: float = 2e-3, maxiter: int = 25
              ) -> TrimResult | None:
    """The trim by one SLSQP refinement from ``x0`` (the start competing unrefined too), or
    ``None`` when neither meets every constraint. Same problem, tolerances and acceptance as
    :func:`~fwav_ident.simulation.trim.trim`; status ``ok`` or ``below_weight``."""
    c, obj = constraints, constraints.objective
    p = _Problem(evaluate, bounds, c, obj, float(voltage_V), fd_step)
    z0 = np.clip(bounds.scale(np.asarray(x0, dtype=float)), 0.0, 1.0)
    C = np.array([bounds.unscale(_refine(p, z0, maxiter)), bounds.unscale(z0)])
    vc = p.values(bounds.scale(C))
    good = [i for i in range(len(C)) if _satisfied(vc, i, c, obj)]
    if not good:
        return None
    score = vc["lift_N"] if obj == "max_lift" else -vc["mean_power_W"]
    i = max(good, key=lambda j: (float(score[j]), -j))
    a = row_averages(vc, i, K2)
    flying = bool(a.lift_N >= c.weight_N - c.lift_tol_N)
    return TrimResult(bounds.point(C[i]), a, flying, obj, "ok" if flying else "below_weight",
                      active_constraints(C[i], vc, i, bounds, c, obj), p.n,
                      float(vc["margin"][i]))


def warm_curve(evaluate, bounds: TrimBounds, constraints: TrimConstraints,
               volts: Sequence[float], lift_curve: Sequence[TrimResult], K2: float = 1.0,
               first: TrimResult | None = None) -> tuple[list[TrimResult], int]:
    """An ``endurance`` curve on the nodes ``volts`` (descending) warm-started along the curve.

    Parameters
    ----------
    evaluate : callable
        Points evaluator (the draw's surrogate).
    bounds, constraints : TrimBounds, TrimConstraints
        ``constraints.objective`` must be ``endurance``.
    volts : sequence of float
        Descending voltage nodes. [V]
    lift_curve : sequence of TrimResult
        The draw's ``max_lift`` curve on the same nodes (where it does not hold the weight, the
        node is that trim, not flying, as in :func:`~fwav_ident.simulation.trimtable.solve_curve`).
    K2 : float, optional
        Rate exponent stored in the averages. [-]
    first : TrimResult, optional
        Start of the first node that trims (e.g. the previous capacity's); without it that node
        is trimmed in full.

    Returns
    -------
    (list of TrimResult, int)
        One trim per node, and how many nodes were trimmed in full.
    """
    if constraints.objective != "endurance" or len(lift_curve) != len(volts):
        raise ValueError("warm_curve: an endurance curve with one max_lift trim per node")
    c = constraints
    out: list[TrimResult] = []
    n_full = 0
    start = first.x if first is not None and first.objective == "endurance" else None
    for k, v in enumerate(float(x) for x in volts):
        best = lift_curve[k]
        if best.status not in ADMISSIBLE or best.averages.lift_N < c.weight_N - c.lift_tol_N:
            out.append(dataclasses.replace(
                best, flying=False, objective="max_lift", n_evals=0,
                status="below_weight" if best.status in ADMISSIBLE else best.status))
            continue
        r = warm_trim(evaluate, bounds, c, v, start, K2=K2) if start is not None else None
        if r is None or r.status != "ok":
            n_full += 1
            r = trim(evaluate, bounds, c, v, K2=K2, starts=[] if start is None else [start])
        out.append(r)
        start = r.x if r.objective == "endurance" and r.status == "ok" else None
    # the up sweep of solve_curve: a node that is not ok while the node below it is gets trimmed
    # again from that node's trim (a warm chain can lose the admissible set at one node)
    def refine(k, x0):
        nonlocal n_full
        n_full += 1
        return trim(evaluate, bounds, c, float(volts[k]), K2=K2, starts=[x0])

    up_sweep(out, "endurance", refine)
    return out, n_full


def warm_lift_curve(evaluate, bounds: TrimBounds, constraints: TrimConstraints,
                    volts: Sequence[float], reference: Sequence[TrimResult], K2: float = 1.0
                    ) -> tuple[list[TrimResult], int]:
    """A ``max_lift`` curve on the nodes ``volts`` (descending) warm-started from a reference
    curve on the same nodes (another draw's, solved in full by
    :func:`~fwav_ident.simulation.trimtable.solve_curve`).

    Each node is refined (:func:`warm_trim`) from the reference's trim at the node and from the
    node above on this curve, the better kept (:func:`~fwav_ident.simulation.trimtable._better`);
    a node where the reference is not admissible in steady flight (``ok`` or ``below_weight``),
    or neither warm start meets every constraint, is trimmed in full (the multi-start, the warm
    starts as further starts). Then the up sweep of ``solve_curve``: a node beaten by the node
    below it (more lift, or admissible where it is not) is refined from the lower node's trim
    and keeps the better.
    The draw moves the parameters by a fraction of a per cent, so the reference's trims lie in
    the basins of the draw's: the warm curve finds the same optima unless another branch of the
    trim box becomes the best inside that change (tests/test_uncertainty_warmcurve.py compares it
    with the full curve).

    Returns
    -------
    (list of TrimResult, int)
        One trim per node, and how many nodes were trimmed in full.
    """
    if constraints.objective != "max_lift" or len(reference) != len(volts):
        raise ValueError("warm_lift_curve: a max_lift curve with one reference trim per node")
    c = constraints
    out: list[TrimResult] = []
    n_full = 0
    for k, v in enumerate(float(x) for x in volts):
        starts = [reference[k].x] + ([out[-1].x] if out and out[-1].status in ADMISSIBLE
                                     else [])
        r = None
        if reference[k].status in ("ok", "below_weight"):
            for x0 in starts:
                w = warm_trim(evaluate, bounds, c, v, x0, K2=K2)
                if w is not None and (r is None or _better(w, r, "max_lift")):
                    r = w
        if r is None:
            n_full += 1
            r = trim(evaluate, bounds, c, v, K2=K2, starts=starts)
        out.append(r)
    def refine(k, x0):
        nonlocal n_full
        r = warm_trim(evaluate, bounds, c, float(volts[k]), x0, K2=K2)
        if r is None:
            n_full += 1
            r = trim(evaluate, bounds, c, float(volts[k]), K2=K2, starts=[x0])
        return r

    up_sweep(out, "max_lift", refine)
    return out, n_full


class FastCurveTrimmer(CurveTrimmer):
    """:class:`~fwav_ident.simulation.trimtable.CurveTrimmer` with the node values held as
    plain lists: the same trims (the same floating-point operations, ``(1-w)*a + w*b`` per
    average and trim variable), built without ``dataclasses.replace`` or numpy calls on scalars.
    It made the propagation's scalar missions cheaper (the lookup was half of a mission's
    cost); the propagation now marches its missions together
    (:mod:`fwav_ident.uncertainty.curvemarch`) and this trimmer serves the scalar reference,
    :func:`~fwav_ident.uncertainty.propagation.run_inner`. Tested equal to the parent's answers
    (tests/test_uncertainty_warmcurve.py)."""

    def __post_init__(self):
        super().__post_init__()
        from fwav_ident.simulation.cyclecache import NUMERIC_FIELDS

        self._fields = NUMERIC_FIELDS
        self._vals = [[float(getattr(r.averages, f)) for f in NUMERIC_FIELDS]
                      for r in self.results]
        self._names = tuple(self.results[0].point)
        self._pts = [[float(r.point[k]) for k in self._names] for r in self.results]
        self._vlist = [float(x) for x in self._v]

    def __call__(self, voltage_V: float) -> TrimResult:
        import bisect

        from fwav_ident.simulation.cyclecache import CycleAverages

        x = -float(voltage_V)
        v = self._vlist
        n = len(v)
        j = min(max(bisect.bisect_right(v, x) - 1, 0), n - 1)
        if j >= n - 1 or x <= v[0]:
            return super().__call__(voltage_V)
        self.n_calls += 1
        a, b = self.results[j], self.results[j + 1]
        w = (x - v[j]) / (v[j + 1] - v[j])
        vals = [(1.0 - w) * p + w * q for p, q in zip(self._vals[j], self._vals[j + 1],
                                                       strict=True)]
        aa, ba = a.averages, b.averages
        avg = CycleAverages(K2=aa.K2, feasible=aa.feasible and ba.feasible,
                            converged=aa.converged and ba.converged,
                            **dict(zip(self._fields, vals, strict=True)))
        near, other = (a, b) if w < 0.5 else (b, a)
        point = {k: (1 - w) * p + w * q
                 for k, p, q in zip(self._names, self._pts[j], self._pts[j + 1], strict=True)}
        flying, status = flying_status(self.constraints, near, other, avg)
        return TrimResult(point, avg, flying, near.objective, status, near.active, 0,
                          near.margin)
