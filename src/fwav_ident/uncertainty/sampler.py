"""Seeded quasi-random draws of the joint parameter distribution, and the propagation hook.

:class:`JointSampler` lays the drawn parameters of every block side by side as the dimensions
of one unit cube, fills it with a scrambled Sobol' sequence or a Latin hypercube
(``scipy.stats.qmc``, seed from config ``uncertainty.seed``) and maps each block's columns
through :meth:`~fwav_ident.uncertainty.distribution.Block.transform`. A draw is a
``{block key: {parameter: value}}`` dict holding every parameter of every block (held and fixed
ones at their values), so a downstream model reads it as it reads the parameter files.

:func:`propagate` runs any ``evaluate(params) -> {output: value}`` over the draws: the hook the
system-level propagation plugs into (docs/uncertainty.md, "Propagation").
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from fwav_ident.uncertainty.distribution import Block, UncertaintyError

METHODS = ("sobol", "lhs")
DEFAULT_SEED = 20190101


def unit_cube(n: int, dims: int, *, seed: int, method: str = "sobol") -> np.ndarray:
    """``n`` points in ``[0, 1)^dims``: scrambled Sobol' (first ``n`` of the next power of two,
    so no balance warning) or a Latin hypercube, both seeded.

    Raises
    ------
    UncertaintyError
        For an unknown method or ``n < 1``.
    """
    from scipy.stats import qmc

    if n < 1:
        raise UncertaintyError(f"number of draws must be >= 1, got {n}")
    if method not in METHODS:
        raise UncertaintyError(f"uncertainty.method {method!r}: expected one of {list(METHODS)}")
    if dims == 0:
        return np.zeros((n, 0))
    if method == "sobol":
        eng = qmc.Sobol(d=dims, scramble=True, seed=np.random.default_rng(seed))
        return eng.random_base2(max(int(math.ceil(math.log2(n))), 0))[:n]
    return qmc.LatinHypercube(d=dims, seed=np.random.default_rng(seed)).random(n)


class JointSampler:
    """Draws of independent blocks from one seeded unit cube.

    Parameters
    ----------
    blocks : iterable of Block
        The sub-models' distributions (keys must be unique).
    seed : int
        Seed of the scrambling / the hypercube.
    method : str
        ``sobol`` (default) or ``lhs``.
    """

    def __init__(self, blocks: Iterable[Block], *, seed: int = DEFAULT_SEED, method: str = "sobol"):
        self.blocks = list(blocks)
        keys = [b.key for b in self.blocks]
        if len(set(keys)) != len(keys):
            raise UncertaintyError(f"block keys must be unique, got {keys}")
        self.seed = int(seed)
        self.method = method

    @property
    def dimensions(self) -> list[tuple[str, str]]:
        """``(block key, parameter)`` of every unit-cube column."""
        return [(b.key, n) for b in self.blocks for n in b.drawn]

    def matrix(self, n: int, *, only: Iterable[str] | None = None,
               ) -> tuple[list[tuple], np.ndarray]:
        """Drawn values as a matrix ``(n, dims)`` with its column labels.

        ``only`` restricts the draw to some blocks (the others keep their values): the building
        block of a nested design (M draws of the wing and servo blocks times K of the battery).
        The unit cube always spans every block, so a block's columns do not depend on ``only``.
        """
        u = unit_cube(n, len(self.dimensions), seed=self.seed, method=self.method)
        cols, out, start = [], [], 0
        wanted = None if only is None else set(only)
        for b in self.blocks:
            k = len(b.drawn)
            if wanted is None or b.key in wanted:
                out.append(b.transform(u[:, start:start + k]) if k else np.zeros((n, 0)))
                cols += [(b.key, name) for name in b.drawn]
            start += k
        return cols, (np.hstack(out) if out else np.zeros((n, 0)))

    def draws(self, n: int, *, only: Iterable[str] | None = None,
              ) -> list[dict[str, dict[str, float]]]:
        """``n`` parameter sets ``{block key: {parameter: value}}`` (every parameter present)."""
        cols, x = self.matrix(n, only=only)
        base = {b.key: dict(b.values) for b in self.blocks}
        out = []
        for row in x:
            d = {k: dict(v) for k, v in base.items()}
            for (key, name), val in zip(cols, row, strict=True):
                d[key][name] = float(val)
            out.append(d)
        return out


def with_values(paramfile: dict[str, Any], values: dict[str, float]) -> dict[str, Any]:
    """A copy of a parameter file with some parameter values replaced (for models that read
    parameter files); derived parameters are left for the model to recompute."""
    out = dict(paramfile)
    out["parameters"] = {n: dict(p) for n, p in paramfile["parameters"].items()}
    for n, v in values.items():
        if n in out["parameters"]:
            out["parameters"][n]["value"] = float(v)
    return out


def propagate(sampler: JointSampler, evaluate: Callable[[dict], dict[str, float]], n: int,
              ) -> tuple[list[dict], list[dict[str, float]]]:
    """Evaluate ``evaluate(params)`` on ``n`` draws; returns the draws and the outputs.

    ``evaluate`` receives one draw (``{block key: {parameter: value}}``) and returns a flat dict
    of outputs (e.g. ``{"endurance_s": ..., "max_net_lift_N": ...}``). Serial; a workflow splits
    the draws into jobs by slicing :meth:`JointSampler.draws`.
    """
    draws = sampler.draws(n)
    return draws, [dict(evaluate(d)) for d in draws]
