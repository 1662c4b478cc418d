"""Variance attribution: which sub-model's parameters decide a prediction's spread.

Grouped Sobol' indices (first-order and total, SALib's Saltelli design and estimators) of an
output over the groups servo, geartrain, battery and wing, computed on a **linearised surrogate**
of the fast path: ``y = y0 + g @ (p - mu)``, ``g`` the finite-difference sensitivities of
:func:`~fwav_ident.uncertainty.propagation.linearised` evaluated on the fast path by
:func:`fast_path_evaluator`. The draws of SALib are of independent standard normals ``z`` per
block, mapped to the parameters by the block's covariance square root (``p = mu + L z``), so the
correlations inside a block are kept and the blocks stay independent, as SALib requires of its
groups.

On a linear surrogate the first-order and total index of a group are equal (no interactions) and
equal to the group's share ``g_G^T C_G g_G / g^T C g``; SALib estimates them by sampling, with its
bootstrap confidence intervals. What the surrogate cannot show: the interactions and the jumps of
a case near a feasibility edge (docs/uncertainty.md section 5).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fwav_ident.simulation import tradespace
from fwav_ident.uncertainty.distribution import psd_sqrt
from fwav_ident.uncertainty.propagation import (
    OUTER_BLOCKS,
    build_outer,
    context_with,
    outer_keys,
    run_inners,
)
from fwav_ident.uncertainty.wingtable import wing_values

#: Groups of the attribution: a block key's group (``wing/<w>`` -> ``wing``).
GROUPS = ("servo", "geartrain", "battery", "wing")


def group_of(block_key: str) -> str:
    """``servo``, ``geartrain``, ``battery`` or ``wing`` of a block key."""
    return block_key.split("/")[0]


def fast_path_evaluator(ctx: tradespace.Context, wing: str, cases: Sequence[tuple[int, str]],
                        v_margin_V: float = 0.2, table=None, expansion=None):
    """``evaluate(draw) -> {"<capacity>_<objective>:<output>": value}`` on the fast path.

    A draw that changes the wing takes its cycle table from ``expansion`` (a
    :class:`~fwav_ident.uncertainty.wingtable.WingExpansion`: the step tables of rule
    ``uncertainty_wing_steps``, so a forward difference of one step is that step's table and no
    cycle is solved), or builds its own without one; ``table`` is the table at the context's
    wing values (built when absent and there is no expansion). One that changes the servo or
    geartrain re-derives the table of its wing values without cycle solves
    (:meth:`~fwav_ident.simulation.bandtable.BandwidthTable.rederive`); either solves its own trim
    curves (the ``max_lift`` curve warm-started from the first model's,
    :func:`~fwav_ident.uncertainty.warmcurve.warm_lift_curve`). One that changes only the
    battery runs the missions (marched together,
    :func:`~fwav_ident.uncertainty.propagation.run_inners`) on the last outer model built for
    the same outer values (the nominal one, in a finite-difference sweep). The curves' top node
    sits ``v_margin_V`` above the nominal full-charge voltage.
    ``evaluate(draw, only=[...])`` runs a subset of the cases (capacities of ``max_lift``
    cases outside ``cases`` work too: one curve serves them all). ``evaluate.n_outer`` counts
    the outer models built, ``evaluate.n_tables`` the cycle tables built, ``evaluate.n_expanded``
    the expanded ones.
    """
    caps = sorted({int(q) for q, o in cases if o == "endurance"})
    objs = sorted({o for _, o in cases})
    v_top = tradespace.voltage_range(ctx)[1] + float(v_margin_V)
    cache: dict = {}
    tables: dict = {}
    reference: list = []
    if expansion is not None:
        table = expansion.nominal
    if table is not None:
        tables[tuple(sorted(wing_values(ctx, wing).items()))] = table

    def evaluate(draw: Mapping[str, Mapping[str, float]],
                 only: Sequence[tuple[int, str]] | None = None) -> dict[str, float]:
        keys = [k for k in outer_keys(wing) if k in draw]
        okey = tuple((k, n, float(v)) for k in keys for n, v in sorted(draw[k].items()))
        om = cache.get(okey)
        if om is None:
            octx = context_with(ctx, {k: draw[k] for k in keys}, wing)
            # one cycle table per wing value; a servo or geartrain change re-derives it
            wkey = tuple(sorted(wing_values(octx, wing).items()))
            solver = tradespace.make_result_solver(octx, octx.wing(wing))
            if wkey not in tables:
                if expansion is not None:
                    tables[wkey] = expansion.table(dict(wkey), solver)
                    evaluate.n_expanded += 1
                else:
                    tables[wkey] = tradespace.build_table(octx, wing)
                    evaluate.n_tables += 1
            table = tables[wkey].rederive(octx.servo, octx.geartrain, solver)
            # the first outer model's (the nominal one's) max_lift curve in full, the others
            # warm-started from it
            om = build_outer(octx, wing, caps, objs, v_top=v_top, table=table,
                             lift_reference=reference[0] if reference else None)
            if not reference:
                reference.append(om.curves[("max_lift", None)])
            if len(cache) >= 2:              # the nominal and the current one
                cache.pop(next(k for k in cache if k != next(iter(cache))))
            cache[okey] = om
            evaluate.n_outer += 1
        todo = [(int(q), obj) for q, obj in (cases if only is None else only)]
        out = {}
        for (q, obj), r in zip(todo, run_inners(om, [draw.get("battery") or {}], todo),
                               strict=True):
            out.update({f"{q}_{obj}:{k}": v for k, v in r.items()})
        return out

    evaluate.n_outer = 0
    evaluate.n_tables = 0
    evaluate.n_expanded = 0
    return evaluate


def _block_sqrt(cov: np.ndarray, labels: Sequence[tuple[str, str]]):
    """Per block: the label indices and the square root of its covariance."""
    out = []
    for key in dict.fromkeys(k for k, _ in labels):
        idx = [i for i, (k, _) in enumerate(labels) if k == key]
        out.append((key, idx, psd_sqrt(cov[np.ix_(idx, idx)])))
    return out


def grouped_sobol(gradient: Mapping[tuple[str, str], float], labels: Sequence[tuple[str, str]],
                  cov: np.ndarray, *, n: int = 1024, seed: int = 0) -> list[dict[str, Any]]:
    """Grouped Sobol' indices of the linear surrogate ``y = g @ (p - mu)``.

    Parameters
    ----------
    gradient : mapping
        ``{(block key, parameter): dy/dp}``
        (:func:`~fwav_ident.uncertainty.propagation.linearised`).
    labels, cov :
        Parameters and their covariance
        (:func:`~fwav_ident.uncertainty.propagation.parameter_moments`).
    n : int
        Base sample of the Saltelli design (a power of two; ``n (G + 2)`` evaluations).
    seed : int

    Returns
    -------
    list of dict
        One row per group present: ``group, S1, S1_conf, ST, ST_conf`` (SALib's estimates and
        their 95 % bootstrap half-widths) and ``share`` (the exact variance share of the linear
        surrogate), ``variance`` (its total variance).
    """
    from SALib.analyze import sobol as sobol_analyze
    from SALib.sample import sobol as sobol_sample

    g = np.array([float(gradient.get(lab, 0.0)) for lab in labels])
    blocks = [(k, idx, s) for k, idx, s in _block_sqrt(np.asarray(cov, float), labels)
              if np.any(s)]
    names, groups, cols = [], [], []
    for key, idx, s in blocks:
        for j in range(len(idx)):
            names.append(f"{key}:{j}")
            groups.append(group_of(key))
            cols.append((idx, s[:, j]))
    var = float(g @ cov @ g)
    present = list(dict.fromkeys(groups))
    share = {G: 0.0 for G in present}
    for key, idx, _ in blocks:
        share[group_of(key)] += float(g[idx] @ np.asarray(cov)[np.ix_(idx, idx)] @ g[idx])
    if len(present) < 2 or var <= 0:
        return [{"group": G, "S1": np.nan, "S1_conf": np.nan, "ST": np.nan, "ST_conf": np.nan,
                 "share": share[G] / var if var > 0 else np.nan, "variance": var}
                for G in present]
    problem = {"num_vars": len(names), "names": names, "groups": groups,
               "bounds": [[0.0, 1.0]] * len(names), "dists": ["norm"] * len(names)}
    z = sobol_sample.sample(problem, int(n), calc_second_order=False, seed=int(seed))
    coef = np.array([g[idx] @ col for idx, col in cols])     # y = sum_j coef_j z_j
    y = z @ coef
    res = sobol_analyze.analyze(problem, y, calc_second_order=False, seed=int(seed))
    return [{"group": G, "S1": float(res["S1"][i]), "S1_conf": float(res["S1_conf"][i]),
             "ST": float(res["ST"][i]), "ST_conf": float(res["ST_conf"][i]),
             "share": share[G] / var, "variance": var} for i, G in enumerate(present)]


__all__ = ["GROUPS", "OUTER_BLOCKS", "fast_path_evaluator", "group_of", "grouped_sobol"]
