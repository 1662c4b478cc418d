"""The fast path's surrogate: cycle averages interpolated over the continuous trim variables.

A :class:`Grid` of nodes spans the trim box in ``(airspeed, body angle, frequency, amplitude)``.
Every node is a point of a :class:`~fwav_ident.simulation.bandtable.BandwidthTable`: exact at
every voltage above its saturation voltage ``V_sat`` (the unsaturated cycle does not depend on
the voltage; the current is recomputed from the stored arrays), voltage nodes below it. At a
mission voltage the :class:`Surrogate` takes the node values at that voltage from the table (one
vectorised batch) and interpolates every average in the four trim variables (multilinear by
default, or a tensor-product ``cubic`` B-spline through the nodes with not-a-knot end conditions,
evaluated on coefficients computed once per voltage).
A trim-space point is feasible only where every node of its interpolation cell (the 16 corners)
is converged and feasible; the smooth actuator margin
(:func:`~fwav_ident.simulation.cyclecache.actuator_margin`) is computed from the interpolated
achieved amplitude and peak torque.

The stated error against direct solves (200 random points inside the bounds) is measured by
``benchmarks/bench_vehicle.py`` and asserted on the reduced box by tests/test_surrogate.py.

References
----------
docs/mission.md ("Fast path"); design.md "Two time scales".
"""

from __future__ import annotations

import functools
import itertools
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from fwav_ident.models.servo import stall_torque
from fwav_ident.simulation.bandtable import BandwidthTable
from fwav_ident.simulation.cyclecache import NUMERIC_FIELDS, actuator_margin
from fwav_ident.simulation.trim import FIXED, VARIABLES, TrimBounds


@dataclass(frozen=True)
class Grid:
    """Nodes of the surrogate: one axis per trim variable, fixed tail and mean angle.

    Attributes
    ----------
    axes : tuple of tuple of float
        Ascending node coordinates of :data:`~fwav_ident.simulation.trim.VARIABLES`.
    fixed : dict
        Values of the fixed cycle inputs. [rad]
    """

    axes: tuple[tuple[float, ...], ...]
    fixed: Mapping[str, float]

    def __post_init__(self):
        if len(self.axes) != 4 or any(len(a) < 2 or np.any(np.diff(a) <= 0) for a in self.axes):
            raise ValueError(f"surrogate grid: need 4 ascending axes of >= 2 nodes, "
                             f"got {self.axes}")

    def __hash__(self):
        return hash((self.axes, tuple(sorted(self.fixed.items()))))

    @classmethod
    def from_config(cls, bounds: TrimBounds, nodes: Mapping[str, int]) -> Grid:
        """Uniform axes over the trim bounds with ``nodes[variable]`` points each."""
        axes = tuple(tuple(float(x) for x in np.linspace(lo, hi, int(nodes[n])))
                     for n, lo, hi in zip(VARIABLES, bounds.lo, bounds.hi, strict=True))
        return cls(axes, dict(bounds.fixed))

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a) for a in self.axes)

    @property
    def keys(self) -> tuple[tuple[int, ...], ...]:
        """Node index tuples in C order (the rows of :meth:`BandwidthTable.batch`)."""
        return tuple(itertools.product(*[range(n) for n in self.shape]))

    def point(self, key) -> dict[str, float]:
        return {**{n: self.axes[d][k] for d, (n, k) in enumerate(zip(VARIABLES, key, strict=True))},
                **{k: float(self.fixed.get(k, 0.0)) for k in FIXED}}

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))


class Surrogate:
    """Points evaluator of the continuous trim on a filled :class:`BandwidthTable`.

    Parameters
    ----------
    table : BandwidthTable
        Table whose points are the grid's nodes (keys :attr:`Grid.keys`).
    grid : Grid
    servo : dict
        Bandwidth coefficients (``a0, a1`` give the stall torque of the margin).
    min_ratio : float, optional
        Smallest admissible achieved/commanded amplitude ratio. [-]
    method : str, optional
        ``linear`` or ``cubic`` interpolation in the trim variables.
    within_bandwidth : bool, optional
        Admit only commands the servo follows at the voltage (``V >= V_sat(x)``, the margin
        ``(V - V_sat)/V`` interpolated from the nodes' exact saturation voltages): the table then
        needs only its reference cycles (solved at a supply voltage above every admissible one,
        :func:`fwav_ident.simulation.tradespace.new_table`), every value is the exact unsaturated
        cycle with the current at ``V``, and the admissible set shrinks as the voltage falls.

    Notes
    -----
    The node values at the last voltage asked for are cached (a trim asks hundreds of times at
    one voltage). ``n_solves`` is the table's cycle solves (0 for a filled, saved table within its
    voltage range).
    """

    def __init__(self, table: BandwidthTable, grid: Grid, servo: Mapping[str, float],
                 min_ratio: float = 0.5, method: str = "linear", within_bandwidth: bool = False):
        if method not in ("linear", "cubic"):
            raise ValueError(f"surrogate method {method!r}: expected 'linear' or 'cubic'")
        self.table, self.grid, self.method = table, grid, method
        self.within_bandwidth = bool(within_bandwidth)
        self.a0, self.a1 = float(servo["a0"]), float(servo["a1"])
        self.min_ratio = float(min_ratio)
        self._v: float | None = None
        self._interp = None
        self._axes = [np.asarray(a, dtype=float) for a in grid.axes]
        self._lo = np.array([a[0] for a in grid.axes])
        self._hi = np.array([a[-1] for a in grid.axes])
        self._nmax = np.array([len(a) - 2 for a in grid.axes])
        self._h = (self._hi - self._lo) / (self._nmax + 1)
        self._uniform = all(np.allclose(np.diff(a), h, rtol=1e-9, atol=0)
                            for a, h in zip(self._axes, self._h, strict=True))
        if method == "cubic" and not self._uniform:
            raise ValueError("surrogate method 'cubic': needs uniformly spaced grid axes")
        self.n_calls = 0

    @property
    def n_solves(self) -> int:
        return self.table.n_solves

    def _at_voltage(self, v: float):
        """Node values (grid shape + fields) and node feasibility at voltage ``v`` (cached)."""
        if v != self._v:
            vals, ok = (self._unsaturated(v) if self.within_bandwidth
                        else self.table.batch(self.grid, v))
            names = NUMERIC_FIELDS + (("v_sat",) if self.within_bandwidth else ())
            arr = np.stack([vals[c] for c in names], -1).reshape(*self.grid.shape, -1)
            # infeasible nodes keep finite values (their cells are masked by ``ok``)
            arr = np.where(np.isfinite(arr), arr, 0.0)
            okg = ok.reshape(self.grid.shape)
            # a cell is feasible where all 16 of its corners are
            cell = np.ones(tuple(n - 1 for n in self.grid.shape), dtype=bool)
            for k in _CORNERS:
                cell &= okg[tuple(slice(o, o + n - 1) for o, n in zip(k, self.grid.shape,
                                                                        strict=True))]
            cubic = _spline_coefficients(arr) if self.method == "cubic" else None
            self._interp = (arr, cell, cubic)
            self._v = v
        return self._interp

    def _unsaturated(self, v: float):
        """Every node's unsaturated cycle with its current at ``v`` and its ``V_sat`` (exact)."""
        pts, v_sat, base, pacc, ref = self.table._stack(self.grid)
        col = {c: n for n, c in enumerate(NUMERIC_FIELDS)}
        vals = ref.copy()
        i = base + pacc / v
        mean_i = i.mean(axis=1)
        vals[:, col["mean_current_A"]] = mean_i
        vals[:, col["mean_current_sq_A2"]] = (i * i).mean(axis=1)
        vals[:, col["rate_moment"]] = (np.sign(i) * np.abs(i) ** self.table.K2).mean(axis=1)
        vals[:, col["mean_power_W"]] = v * mean_i
        finite = np.isfinite(v_sat)
        ok = np.array([p.ref.feasible and p.ref.converged for p in pts], dtype=bool) & finite
        out = {c: vals[:, n] for n, c in enumerate(NUMERIC_FIELDS)}
        # a node saturated even at the reference voltage is masked; its neighbours' interpolation
        # sees the largest finite saturation voltage there
        fill = float(np.max(v_sat[finite])) if finite.any() else self.table.reference_V
        out["v_sat"] = np.where(finite, v_sat, fill)
        return out, ok

    def _cells(self, X: np.ndarray):
        """Lower-corner indices, local coordinates and cell widths of the rows of ``X`` (clipped
        to the grid)."""
        if self._uniform:
            u = (X - self._lo) / self._h
            idx = np.minimum(np.maximum(np.floor(u).astype(int), 0), self._nmax)
            return idx, np.minimum(np.maximum(u - idx, 0.0), 1.0), np.broadcast_to(self._h, X.shape)
        idx, loc, width = [], [], []
        for d, ax in enumerate(self._axes):
            i = np.clip(np.searchsorted(ax, X[:, d], side="right") - 1, 0, ax.size - 2)
            idx.append(i)
            width.append(ax[i + 1] - ax[i])
            loc.append(np.clip((X[:, d] - ax[i]) / width[-1], 0.0, 1.0))
        return np.stack(idx, 1), np.stack(loc, 1), np.stack(width, 1)

    def __call__(self, X, voltage_V: float) -> dict[str, np.ndarray]:
        self.n_calls += 1
        return self._evaluate(X, float(voltage_V), False)[0]

    def jacobian(self, X, voltage_V: float):
        """Values (as calling the surrogate) and their exact derivatives in the trim variables.

        Returns
        -------
        tuple of dict
            ``(values, gradients)``; ``gradients[name]`` is ``(n, 4)``, the derivative of
            ``values[name]`` with respect to each column of ``X`` (unscaled units), for every
            numeric field, ``margin`` and (within the bandwidth) ``bandwidth_margin``: the
            interpolant's own derivative (the margin's of its smallest term), so that a
            gradient-based trim needs one evaluation per iterate instead of a finite-difference
            stencil (docs/mission.md, "Trim over the voltage").
        """
        self.n_calls += 1
        return self._evaluate(X, float(voltage_V), True)

    def _evaluate(self, X, v: float, grad: bool):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        arr, cell, cubic = self._at_voltage(v)
        idx, loc, width = self._cells(X)
        if cubic is None:
            corner = idx[:, None, :] + _CORNERS[None, :, :]        # (n, 16, 4)
            c = tuple(corner[..., d] for d in range(4))
            f = np.where(_CORNERS[None, :, :] == 1, loc[:, None, :], 1 - loc[:, None, :])
            w = np.prod(f, -1)
            vals = arr[c]
            y = np.einsum("nk,nkf->nf", w, vals)
            if grad:
                dy = np.empty(y.shape[:1] + (4,) + y.shape[1:])
                for d in range(4):
                    fd = f.copy()
                    fd[..., d] = np.where(_CORNERS[None, :, d] == 1, 1.0, -1.0)
                    dy[:, d] = np.einsum("nk,nkf->nf", np.prod(fd, -1), vals) / width[:, d, None]
        elif grad:
            y, dy = _spline_values(cubic, idx, loc, width)
        else:
            y = _spline_values(cubic, idx, loc)
        nf = len(NUMERIC_FIELDS)
        out = {name: y[:, n] for n, name in enumerate(NUMERIC_FIELDS)}
        g = {name: dy[:, :, n] for n, name in enumerate(NUMERIC_FIELDS)} if grad else {}
        if self.within_bandwidth:
            # the servo must follow its command at this voltage: V >= V_sat(x)
            out["bandwidth_margin"] = (v - y[:, nf]) / v
            if grad:
                g["bandwidth_margin"] = -dy[:, :, nf] / v
        inside = np.all((X >= self._lo - 1e-12) & (X <= self._hi + 1e-12), axis=1)
        out["ok"] = cell[idx[:, 0], idx[:, 1], idx[:, 2], idx[:, 3]] & inside
        ts = float(stall_torque(v, self.a0, self.a1))
        m = actuator_margin(out["achieved_amplitude_rad"], X[:, 3], out["torque_peak_Nm"], ts,
                            self.min_ratio)
        if self.within_bandwidth:
            m = np.minimum(m, out["bandwidth_margin"])
        out["margin"] = np.where(out["ok"], m, np.minimum(m, -1e-3))
        if grad:
            # the margin's derivative is its smallest term's (actuator_margin's two terms, then
            # the bandwidth margin)
            a_amp = out["achieved_amplitude_rad"]
            amp = a_amp / X[:, 3] - self.min_ratio
            d_amp = g["achieved_amplitude_rad"] / X[:, 3, None]
            d_amp[:, 3] -= a_amp / X[:, 3] ** 2
            stall = 1.0 - out["torque_peak_Nm"] / ts
            terms = [amp, stall] + ([out["bandwidth_margin"]] if self.within_bandwidth else [])
            dterms = [d_amp, -g["torque_peak_Nm"] / ts] + (
                [g["bandwidth_margin"]] if self.within_bandwidth else [])
            k = np.argmin(np.stack(terms), 0)
            dm = np.stack(dterms)[k, np.arange(k.size)]
            g["margin"] = np.where((out["ok"] | (m < -1e-3))[:, None], dm, 0.0)
        return out, g


class DirectWithinBandwidth:
    """Direct points evaluator of the within-bandwidth trim: the cycle of every row solved (once)
    at the table's reference voltage, its exact values and ``V_sat`` taken at the asked voltage.

    The same model as :class:`Surrogate` with ``within_bandwidth=True``, without interpolation
    (tests, benchmarks). ``n_solves`` counts cycle solves.
    """

    def __init__(self, table: BandwidthTable, servo: Mapping[str, float],
                 fixed: Mapping[str, float],
                 min_ratio: float = 0.5):
        self.table, self.fixed = table, {k: float(v) for k, v in fixed.items()}
        self.a0, self.a1 = float(servo["a0"]), float(servo["a1"])
        self.min_ratio = float(min_ratio)

    @property
    def n_solves(self) -> int:
        return self.table.n_solves

    def __call__(self, X, voltage_V: float) -> dict[str, np.ndarray]:
        from fwav_ident.simulation.bandtable import _exact

        v = float(voltage_V)
        X = np.atleast_2d(np.asarray(X, dtype=float))
        rows, ok, vs = [], [], []
        for x in X:
            key = ("direct", *(float(t) for t in x))
            p = self.table.entry(key, {**dict(zip(VARIABLES, (float(t) for t in x), strict=True)),
                                       **self.fixed})
            good = bool(np.isfinite(p.v_sat) and p.ref.feasible and p.ref.converged)
            a = _exact(p, v, self.table.K2) if good else p.ref
            rows.append([getattr(a, c) for c in NUMERIC_FIELDS])
            ok.append(good)
            vs.append(p.v_sat if good else np.inf)
        vals = np.array(rows, dtype=float).reshape(-1, len(NUMERIC_FIELDS))
        out = {c: vals[:, n] for n, c in enumerate(NUMERIC_FIELDS)}
        out["ok"] = np.array(ok, dtype=bool)
        out["bandwidth_margin"] = (v - np.array(vs)) / v
        ts = float(stall_torque(v, self.a0, self.a1))
        m = np.minimum(actuator_margin(out["achieved_amplitude_rad"], X[:, 3],
                                       out["torque_peak_Nm"], ts, self.min_ratio),
                       out["bandwidth_margin"])
        out["margin"] = np.where(out["ok"], m, np.minimum(m, -1e-3))
        return out


def _axis_matrix(n: int) -> np.ndarray:
    """Node values -> uniform cubic B-spline coefficients ``c_{-1} .. c_n`` of one axis.

    Returns an ``(n + 2, n)`` matrix. Rows: the spline passes through the ``n`` nodes
    (``(c_{k-1} + 4 c_k + c_{k+1})/6 = y_k``) and is *not-a-knot* at both ends: its third
    derivative is continuous at the second and at the last-but-one node (one cubic across the
    two end cells), the end condition of :func:`scipy.interpolate.make_interp_spline`. On 4 nodes
    that is the one cubic through them. The natural end condition (no curvature at the ends) this
    replaces put the worst of the tests' 200 points at 0.54 % in lift, at the low-airspeed end
    (docs/mission.md, "Fast path").
    """
    a = np.zeros((n + 2, n + 2))
    r = np.zeros((n + 2, n))
    for k in range(n):
        a[k, k:k + 3] = (1 / 6, 4 / 6, 1 / 6)
        r[k, k] = 1.0
    if n >= 4:
        a[n, 0:5] = (-1, 4, -6, 4, -1)
        a[n + 1, n - 3:n + 2] = (-1, 4, -6, 4, -1)
    else:   # too few nodes for not-a-knot: natural ends (y'' = 0)
        a[n, 0:3] = (1, -2, 1)
        a[n + 1, n - 1:n + 2] = (1, -2, 1)
    return np.linalg.solve(a, r)


def _spline_coefficients(arr: np.ndarray) -> np.ndarray:
    """Cubic B-spline coefficients of node values ``arr`` (4 grid axes + a field axis).

    Tensor product of :func:`_axis_matrix` along every grid axis (the interpolant passes through
    every node, not-a-knot at every end): shape ``(n_0 + 2, ..., n_3 + 2, fields)``, coefficient
    ``c_{-1}`` of each axis at index 0.
    """
    c = arr
    for ax in range(4):
        c = np.moveaxis(np.tensordot(_axis_matrix(arr.shape[ax]), c, axes=([1], [ax])), 0, ax)
    return np.ascontiguousarray(c)


def _spline_values(coef: np.ndarray, idx: np.ndarray, loc: np.ndarray, width=None):
    """The cubic B-spline of coefficients ``coef`` (:func:`_spline_coefficients`) at points in
    cells ``idx`` (lower node, ``(n, 4)``) with local coordinates ``loc`` in [0, 1].

    Each point takes the 4 x 4 x 4 x 4 coefficients ``c_{i-1} .. c_{i+2}`` around its cell with
    the uniform cubic B-spline weights, every field in one gather (what
    :func:`scipy.ndimage.map_coordinates` with ``order=3, prefilter=False`` computes field by
    field; one call here instead of one per field). With ``width`` (the cells' widths, ``(n,
    4)``) also the derivatives in the four variables, shape ``(n, 4, fields)``, from the same
    gather (the weights' derivatives along one axis at a time).
    """
    strides, off = _gather_layout(coef.shape[:4])
    t = loc
    t2 = t * t
    t3 = t2 * t
    w = np.empty(t.shape + (4,))
    w[..., 0] = (1 - t) ** 3
    w[..., 1] = 3 * t3 - 6 * t2 + 4
    w[..., 2] = -3 * t3 + 3 * t2 + 3 * t + 1
    w[..., 3] = t3
    w /= 6.0                                                        # (n, 4 axes, 4)
    flat = coef.reshape(-1, coef.shape[-1])
    rows = flat[(idx @ strides)[:, None] + off[None, :]]            # c_{i-1} at index i
    if width is None:
        W = _tensor_weights([w[:, d] for d in range(4)])[:, None, :]
        return np.matmul(W, rows)[:, 0, :]
    dw = np.empty_like(w)
    dw[..., 0] = -3 * (1 - t) ** 2
    dw[..., 1] = 9 * t2 - 12 * t
    dw[..., 2] = -9 * t2 + 6 * t + 3
    dw[..., 3] = 3 * t2
    dw /= 6.0 * np.asarray(width)[..., None]
    # pairs of axes first: (w0 w1), (dw0 w1), (w0 dw1) and the same for axes 2, 3
    n = len(t)
    a = np.stack([w[:, 0, :, None] * w[:, 1, None, :], dw[:, 0, :, None] * w[:, 1, None, :],
                  w[:, 0, :, None] * dw[:, 1, None, :]], 1).reshape(n, 3, 16)
    b = np.stack([w[:, 2, :, None] * w[:, 3, None, :], dw[:, 2, :, None] * w[:, 3, None, :],
                  w[:, 2, :, None] * dw[:, 3, None, :]], 1).reshape(n, 3, 16)
    pick_a, pick_b = (0, 1, 2, 0, 0), (0, 0, 0, 1, 2)        # value, d/dx0 .. d/dx3
    W = (a[:, pick_a, :, None] * b[:, pick_b, None, :]).reshape(n, 5, 256)
    y = np.matmul(W, rows)
    return y[:, 0, :], y[:, 1:, :]


def _tensor_weights(w) -> np.ndarray:
    """Tensor product of four ``(n, 4)`` axis weights, ``(n, 256)`` in C order."""
    return (w[0][:, :, None, None, None] * w[1][:, None, :, None, None]
            * w[2][:, None, None, :, None] * w[3][:, None, None, None, :]).reshape(len(w[0]), -1)


@functools.lru_cache(maxsize=16)
def _gather_layout(shape: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Flat strides of a coefficient array of grid shape ``shape`` and its 256 cell offsets."""
    strides = np.array([int(np.prod(shape[d + 1:])) for d in range(4)])
    return strides, _OFFSETS @ strides


#: The 16 corners of a cell of the 4-D grid (offsets 0/1 per axis).
_CORNERS = np.array(list(itertools.product((0, 1), repeat=4)), dtype=int)
#: The 256 coefficient offsets of a cell's cubic B-spline (0..3 per axis, C order).
_OFFSETS = np.array(list(itertools.product(range(4), repeat=4)), dtype=int)
