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

import dataclasses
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
        Ascending node coordinates of :data:`~fwav_ident.simulation.trim.VARIABLES`; with
        ``excursion_m`` the first axis is the commanded Strouhal number instead of the airspeed.
    fixed : dict
        Values of the fixed cycle inputs. [rad]
    excursion_m : float or None
        ``e = 2 R cos(phi_mean)``, the peak-to-peak tip excursion per ``sin(A)`` of the wing
        (:func:`~fwav_ident.models.kinematics.strouhal_number`). [m] When set, the first grid
        coordinate of a trim vector ``(U, body angle, f, A)`` is the *commanded* Strouhal number
        ``St_c = f e sin(A) / U`` and a node's airspeed is ``U = f e sin(A) / St_c``: the grid
        spans only the Strouhal numbers an admissible trim can reach, at every frequency and
        amplitude (docs/mission.md, "Fast path").
    frequency_power : float
        The third grid coordinate is ``f^p`` (``p = 1``: the frequency itself; ``0 < p < 1``: nodes
        uniform in ``f^p`` are closer together at low frequency; ``p = 0``: ``ln f``, geometric
        nodes). ``axes[2]`` holds the nodes' coordinates, a node's frequency is the inverse.
    """

    axes: tuple[tuple[float, ...], ...]
    fixed: Mapping[str, float]
    excursion_m: float | None = None
    frequency_power: float = 1.0

    def f_to_grid(self, f):
        """The third grid coordinate of frequencies ``f`` [Hz] and its derivative in ``f``."""
        p = self.frequency_power
        with np.errstate(divide="ignore", invalid="ignore"):
            if p == 0:
                return np.log(f), 1.0 / f
            return f ** p, p * f ** (p - 1)

    def f_from_grid(self, q):
        """The frequency [Hz] of third grid coordinates ``q``."""
        p = self.frequency_power
        return np.exp(q) if p == 0 else q ** (1.0 / p)

    def __post_init__(self):
        if len(self.axes) != 4 or any(len(a) < 2 or np.any(np.diff(a) <= 0) for a in self.axes):
            raise ValueError(f"surrogate grid: need 4 ascending axes of >= 2 nodes, "
                             f"got {self.axes}")
        if self.excursion_m is not None and not (self.excursion_m > 0 and self.axes[0][0] > 0):
            raise ValueError(f"surrogate grid: Strouhal axis needs excursion_m > 0 and St > 0, "
                             f"got {self.excursion_m}, {self.axes[0]}")

    def __hash__(self):
        return hash((self.axes, tuple(sorted(self.fixed.items())), self.excursion_m,
                     self.frequency_power))

    @classmethod
    def from_config(cls, bounds: TrimBounds, nodes: Mapping[str, int],
                    strouhal: tuple[float, float] | None = None,
                    excursion_m: float | None = None, frequency_power: float = 1.0) -> Grid:
        """Uniform axes over the trim bounds with ``nodes[variable]`` points each.

        With ``strouhal = (lo, hi)`` and ``excursion_m`` the first axis spans the commanded
        Strouhal number ``lo .. hi`` with ``nodes["strouhal"]`` points (``nodes["airspeed_m_s"]``
        if absent) instead of the airspeed bounds. The frequency nodes are uniform in ``f^p``
        (``p = frequency_power``, ``ln f`` for 0) over the same bounds.
        """
        p = float(frequency_power)
        if not 0 <= p <= 1:
            raise ValueError(f"surrogate frequency_power {frequency_power!r}: expected 0 <= p <= 1")
        spans = list(zip(bounds.lo, bounds.hi, strict=True))
        counts = [int(nodes[n]) for n in VARIABLES[1:]]
        if strouhal is None:
            counts.insert(0, int(nodes["airspeed_m_s"]))
        else:
            spans[0] = (float(strouhal[0]), float(strouhal[1]))
            counts.insert(0, int(nodes.get("strouhal", nodes.get("airspeed_m_s", 0))))
        if p != 1:
            spans[2] = tuple(float(np.log(x) if p == 0 else x ** p) for x in spans[2])
        axes = tuple(tuple(float(x) for x in np.linspace(lo, hi, n))
                     for (lo, hi), n in zip(spans, counts, strict=True))
        return cls(axes, dict(bounds.fixed), None if strouhal is None else float(excursion_m), p)

    @property
    def shape(self) -> tuple[int, ...]:
        return tuple(len(a) for a in self.axes)

    @property
    def keys(self) -> tuple[tuple[int, ...], ...]:
        """Node index tuples in C order (the rows of :meth:`BandwidthTable.batch`)."""
        return tuple(itertools.product(*[range(n) for n in self.shape]))

    def point(self, key) -> dict[str, float]:
        q = [self.axes[d][k] for d, k in enumerate(key)]
        if self.frequency_power != 1:
            q[2] = float(self.f_from_grid(q[2]))
        if self.excursion_m is not None:
            q[0] = q[2] * self.excursion_m * float(np.sin(q[3])) / q[0]
        return {**dict(zip(VARIABLES, (float(x) for x in q), strict=True)),
                **{k: float(self.fixed.get(k, 0.0)) for k in FIXED}}

    def to_grid(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Grid coordinates of trim vectors ``X`` (rows ``(U, body angle, f, A)``) and, on a
        Strouhal axis, the derivatives of the first coordinate with respect to ``X`` (``(n,
        4)``; ``None`` on an airspeed axis). The third coordinate is ``f^p``
        (:attr:`frequency_power`; its derivative is applied by the caller)."""
        Q = X.copy()
        if self.frequency_power != 1:
            Q[:, 2] = self.f_to_grid(X[:, 2])[0]
        if self.excursion_m is None:
            return Q, None
        with np.errstate(divide="ignore", invalid="ignore"):
            st = X[:, 2] * self.excursion_m * np.sin(X[:, 3]) / X[:, 0]
            d = np.stack([-st / X[:, 0], np.zeros_like(st), st / X[:, 2],
                          st / np.tan(X[:, 3])], 1)
        Q[:, 0] = st
        return Q, d

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))


#: Normalisation of each interpolated field: the node values are divided by
#: ``U^a f^b sin(A)^c`` (exponents ``(a, b, c)``) before interpolation and the interpolant is
#: multiplied back (``log``: the logarithm of the normalised value is interpolated). The
#: achieved Strouhal number over ``f sin(A) / U`` (the excursion ``e``, exactly, for an
#: unsaturated cycle), the achieved amplitude over ``sin(A)`` (1 for an unsaturated cycle) and the
#: drag (body and tail, quadratic in the airspeed) over ``U^2`` are constant or nearly so, so
#: they interpolate exactly. The current (and the power, and the mean square current by the
#: square) divided by ``f sin(A)`` halved the current's error on the shipped box. Lift and thrust
#: are interpolated as they are: divided by the quasi-steady scale ``(f sin A)^2`` they were worse
#: (the flexible wing's lift grows as about ``f^1.2`` at fixed Strouhal number, body angle and
#: amplitude); ``V_sat`` interpolates to 0.06 V as it is on uniform frequency nodes, 0.12 V on
#: the shipped ``sqrt(f)`` nodes (normalised by ``f sin(A)``, or its logarithm, no better on
#: uniform nodes). Measured by benchmarks/bench_surrogate_norm.py (docs/mission.md,
#: "Stated error").
NORMALISATION: dict[str, tuple[tuple[float, float, float], bool]] = {
    "strouhal": ((-1, 1, 1), False),
    "achieved_amplitude_rad": ((0, 0, 1), False),
    "drag_N": ((2, 0, 0), False),
    "mean_current_A": ((0, 1, 1), False),
    "mean_power_W": ((0, 1, 1), False),
    "mean_current_sq_A2": ((0, 2, 2), False),
}


def _scales(X: np.ndarray, names, norm) -> tuple[np.ndarray, np.ndarray]:
    """Normalising scale ``U^a f^b sin(A)^c`` of every field at rows ``X`` (``(n, fields)``)
    and its logarithmic derivative with respect to ``X`` (``(n, 4, fields)``)."""
    e = np.array([norm[n][0] for n in names], dtype=float)             # (fields, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        logs = np.stack([np.log(X[:, 0]), np.log(X[:, 2]), np.log(np.sin(X[:, 3]))], 1)
        s = np.exp(logs @ e.T)
        dlog = np.zeros((X.shape[0], 4, len(names)))
        dlog[:, 0] = e[None, :, 0] / X[:, 0, None]
        dlog[:, 2] = e[None, :, 1] / X[:, 2, None]
        dlog[:, 3] = e[None, :, 2] / np.tan(X[:, 3])[:, None]
    return s, dlog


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
    normalisation : dict, optional
        ``{field: ((a, b, c), log)}``: interpolate ``y / (U^a f^b sin(A)^c)`` (its logarithm
        with ``log``) and multiply back, exact derivatives included. Default
        :data:`NORMALISATION` on a Strouhal grid (``grid.excursion_m``), none on an airspeed
        grid; fields absent from the mapping are not normalised.

    Notes
    -----
    The node values at the last voltage asked for are cached (a trim asks hundreds of times at
    one voltage). ``n_solves`` is the table's cycle solves (0 for a filled, saved table within its
    voltage range).
    """

    def __init__(self, table: BandwidthTable, grid: Grid, servo: Mapping[str, float],
                 min_ratio: float = 0.5, method: str = "linear", within_bandwidth: bool = False,
                 normalisation: Mapping | None = None):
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
        if normalisation is None:
            normalisation = NORMALISATION if grid.excursion_m is not None else {}
        self._names = NUMERIC_FIELDS + (("v_sat",) if self.within_bandwidth else ())
        self._norm = {n: (tuple(float(x) for x in normalisation.get(n, ((0, 0, 0), False))[0]),
                          bool(normalisation.get(n, ((0, 0, 0), False))[1])) for n in self._names}
        self._log = np.array([self._norm[n][1] for n in self._names], dtype=bool)
        self._scaled = self._log.any() or any(any(self._norm[n][0]) for n in self._names)
        if self._scaled:
            X = np.array([[grid.point(k)[n] for n in VARIABLES] for k in grid.keys])
            self._node_scales = _scales(X, self._names, self._norm)[0]
        self.n_calls = 0

    @property
    def n_solves(self) -> int:
        return self.table.n_solves

    def _at_voltage(self, v: float):
        """Node values (grid shape + fields) and node feasibility at voltage ``v`` (cached)."""
        if v != self._v:
            vals, ok = (self._unsaturated(v) if self.within_bandwidth
                        else self.table.batch(self.grid, v))
            arr = np.stack([vals[c] for c in self._names], -1)
            if self._scaled:
                with np.errstate(divide="ignore", invalid="ignore"):
                    arr = arr / self._node_scales
                    arr[:, self._log] = np.log(arr[:, self._log])
            arr = arr.reshape(*self.grid.shape, -1)
            # infeasible nodes keep finite values (their cells are masked by ``ok``); for the
            # cubic (whose coefficients couple every node of an axis) a smooth extension of the
            # feasible nodes' values, not the values of a diverged or stalled cycle
            arr = np.where(np.isfinite(arr), arr, 0.0)
            okg = ok.reshape(self.grid.shape)
            if self.method == "cubic":
                arr = _smooth_fill(arr, okg)
            # a cell is feasible where all 16 of its corners are
            cell = np.ones(tuple(n - 1 for n in self.grid.shape), dtype=bool)
            for k in _CORNERS:
                cell &= okg[tuple(slice(o, o + n - 1) for o, n in zip(k, self.grid.shape,
                                                                        strict=True))]
            cubic = _spline_coefficients(arr) if self.method == "cubic" else None
            self._interp = (arr, cell, cubic, okg.astype(float))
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

    def coarse(self, bounds: TrimBounds) -> np.ndarray:
        """The trim's coarse scan (:func:`~fwav_ident.simulation.trim.coarse_points`): the starts
        of ``bounds``, and on a Strouhal axis each start's airspeeds those of ``airspeed_scan``
        commanded Strouhal numbers evenly over the grid's domain widened by one node spacing
        each side (ascending airspeeds; an airspeed scan over the box puts only one or two points
        inside the domain at the low frequencies). Points outside the airspeed bounds are not
        roots of the scan; points outside the domain are (``scan_ok``, extrapolated values), as
        starts of the refinement only."""
        e = self.grid.excursion_m
        if e is None:
            return bounds.coarse()
        # three times the airspeed scan's points (surrogate evaluations are cheap): at a low
        # voltage the admissible part of each start's scan is short
        X = dataclasses.replace(bounds, airspeed_scan=3 * bounds.airspeed_scan).coarse()
        st = np.linspace(self._hi[0] + self._h[0], max(self._lo[0] - self._h[0], 0.5 * self._lo[0]),
                         X.shape[1])
        X[:, :, 0] = X[:, :, 2] * e * np.sin(X[:, :, 3]) / st[None, :]
        return X

    def _cells(self, X: np.ndarray):
        """Lower-corner indices, local coordinates and cell widths of the rows of ``X`` (clipped
        to the grid)."""
        if self._uniform:
            u = (X - self._lo) / self._h
            idx = np.minimum(np.maximum(np.floor(u).astype(int), 0), self._nmax)
            loc = np.minimum(np.maximum(u - idx, 0.0), 1.0)
            if self.grid.excursion_m is not None:
                # beyond the Strouhal domain the end cell's polynomial is extrapolated (up to a
                # cell): values and derivatives stay smooth for a trim's iterate outside it
                loc[:, 0] = np.clip(u[:, 0] - idx[:, 0], -1.0, 2.0)
            return idx, loc, np.broadcast_to(self._h, X.shape)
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
        arr, cell, cubic, okf = self._at_voltage(v)
        Q, dq = self.grid.to_grid(X)
        bad = ~np.all(np.isfinite(Q), axis=1)
        if bad.any():
            Q = np.where(bad[:, None], self._lo - 1.0, Q)
        idx, loc, width = self._cells(Q)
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
        if grad and self.grid.frequency_power != 1:
            # chain rule: the third grid coordinate is f^p (ln f)
            dy[:, 2] *= self.grid.f_to_grid(X[:, 2])[1][:, None]
        if grad and dq is not None:
            # chain rule: the first grid coordinate is St_c(U, f, A)
            d0 = dy[:, 0].copy()
            dy[:, 0] = 0.0
            dy += d0[:, None, :] * np.where(bad[:, None], 0.0, dq)[:, :, None]
        if self._scaled:
            sc, dlog = _scales(X, self._names, self._norm)
            lg = self._log
            if grad:
                dy = np.where(lg[None, None, :], dy + dlog, dy * sc[:, None, :]
                              + y[:, None, :] * sc[:, None, :] * dlog)
            y = np.where(lg[None, :], np.exp(np.where(lg[None, :], y, 0.0)), y) * sc
            if grad:
                dy = np.where(lg[None, None, :], dy * y[:, None, :], dy)
            y = np.where(np.isfinite(y), y, 0.0)
        nf = len(NUMERIC_FIELDS)
        out = {name: y[:, n] for n, name in enumerate(NUMERIC_FIELDS)}
        g = {name: dy[:, :, n] for n, name in enumerate(NUMERIC_FIELDS)} if grad else {}
        if self.within_bandwidth:
            # the servo must follow its command at this voltage: V >= V_sat(x)
            out["bandwidth_margin"] = (v - y[:, nf]) / v
            if grad:
                g["bandwidth_margin"] = -dy[:, :, nf] / v
        st_axis = self.grid.excursion_m is not None
        first = 1 if st_axis else 0
        inside = np.all((Q[:, first:] >= self._lo[first:] - 1e-12)
                        & (Q[:, first:] <= self._hi[first:] + 1e-12), axis=1) & ~bad
        cell_ok = cell[idx[:, 0], idx[:, 1], idx[:, 2], idx[:, 3]] & inside
        ts = float(stall_torque(v, self.a0, self.a1))
        m = actuator_margin(out["achieved_amplitude_rad"], X[:, 3], out["torque_peak_Nm"], ts,
                            self.min_ratio)
        if self.within_bandwidth:
            m = np.minimum(m, out["bandwidth_margin"])
        if st_axis:
            # the coarse scan's roots may lie up to a cell outside the domain (extrapolated
            # values; a start for the refinement, whose Strouhal constraint brings it inside)
            out["scan_ok"] = cell_ok & (m >= 0)
            # the Strouhal domain is a smooth term of the margin (a trim's iterate that leaves it
            # is pushed back by its gradient; the values are the end cells' cubics extrapolated)
            span = self._hi[0] - self._lo[0]
            dom = np.minimum(Q[:, 0] - self._lo[0], self._hi[0] - Q[:, 0]) / span
            m = np.minimum(m, dom)
            cell_ok &= dom >= -1.0
            out["ok"] = cell_ok & (dom >= -1e-12)
        else:
            out["ok"] = cell_ok
        # in a cell with an infeasible corner: the margin at most ``ind - 1 - 1e-3`` (``ind`` the
        # multilinear interpolant of the corners' feasibility, 1 at a feasible node), so that a
        # trim's iterate there has a gradient back towards the feasible cells
        masked = ~cell_ok & inside & ~bad
        ind, dind = _indicator(okf, idx, np.clip(loc, 0.0, 1.0), width, grad)
        m_masked = np.minimum(m, ind - 1.0 - 1e-3)
        out["margin"] = np.where(cell_ok, m, np.where(masked, m_masked, np.minimum(m, -1e-3)))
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
            if st_axis:
                terms.append(dom)
                dterms.append(np.where((Q[:, 0] - self._lo[0] <= self._hi[0] - Q[:, 0])[:, None],
                                       dq, -dq) / span)
            k = np.argmin(np.stack(terms), 0)
            dm = np.stack(dterms)[k, np.arange(k.size)]
            if self.grid.frequency_power != 1:
                dind[:, 2] *= self.grid.f_to_grid(X[:, 2])[1]
            if dq is not None:
                d0 = dind[:, 0].copy()
                dind[:, 0] = 0.0
                dind += d0[:, None] * np.where(bad[:, None], 0.0, dq)
            use_ind = masked & (ind - 1.0 - 1e-3 < m)
            dm = np.where(use_ind[:, None], dind, dm)
            g["margin"] = np.where((cell_ok | masked | (m < -1e-3))[:, None], dm, 0.0)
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


def _indicator(okf: np.ndarray, idx: np.ndarray, loc: np.ndarray, width: np.ndarray,
               grad: bool) -> tuple[np.ndarray, np.ndarray | None]:
    """Multilinear interpolant of the nodes' feasibility ``okf`` (1 or 0) at cells ``idx``,
    local coordinates ``loc``, and (``grad``) its derivatives in the grid coordinates."""
    corner = idx[:, None, :] + _CORNERS[None, :, :]
    vals = okf[tuple(corner[..., d] for d in range(4))]                # (n, 16)
    f = np.where(_CORNERS[None, :, :] == 1, loc[:, None, :], 1 - loc[:, None, :])
    ind = np.einsum("nk,nk->n", np.prod(f, -1), vals)
    if not grad:
        return ind, None
    d = np.empty((len(ind), 4))
    for a in range(4):
        fd = f.copy()
        fd[..., a] = np.where(_CORNERS[None, :, a] == 1, 1.0, -1.0)
        d[:, a] = np.einsum("nk,nk->n", np.prod(fd, -1), vals) / width[:, a]
    return ind, d


def _smooth_fill(arr: np.ndarray, ok: np.ndarray) -> np.ndarray:
    """Node values ``arr`` (grid shape + fields) with every node where ``ok`` is false replaced
    by the smoothest extension of the others: the values that minimise the sum of squared second
    differences along every axis (a linear trend along an axis is continued; one linear solve,
    the operator cached per mask)."""
    if ok.all() or not ok.any():
        return arr
    miss = np.flatnonzero(~ok.ravel())
    M = _fill_operator(ok.shape, ok.tobytes())
    flat = arr.reshape(ok.size, -1).copy()
    flat[miss] = M @ flat[ok.ravel()]
    return flat.reshape(arr.shape)


@functools.lru_cache(maxsize=32)
def _fill_operator(shape: tuple[int, ...], mask: bytes) -> np.ndarray:
    """``(missing, known)`` matrix of :func:`_smooth_fill` for an ``ok`` mask of ``shape``."""
    ok = np.frombuffer(mask, dtype=bool).reshape(shape).ravel()
    n = ok.size
    idx = np.arange(n).reshape(shape)
    rows = []
    for ax in range(len(shape)):
        a = np.moveaxis(idx, ax, 0)
        if a.shape[0] >= 3:
            for i, j, k in zip(a[:-2].ravel(), a[1:-1].ravel(), a[2:].ravel(), strict=True):
                r = np.zeros(n)
                r[[i, j, k]] = (1.0, -2.0, 1.0)
                rows.append(r)
        for i, j in zip(a[:-1].ravel(), a[1:].ravel(), strict=True):
            # a faint first-difference term: a unique answer where second differences leave
            # a node free (an axis of 2 nodes)
            r = np.zeros(n)
            r[[i, j]] = (1e-3, -1e-3)
            rows.append(r)
    D = np.array(rows)
    Dm, Dk = D[:, ~ok], D[:, ok]
    return -np.linalg.solve(Dm.T @ Dm, Dm.T @ Dk)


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


class Corrected:
    """A points evaluator shifted by constant differences (zeroth-order model management).

    ``Corrected(base, shift)(X, V)`` is ``base(X, V)`` with ``shift[name]`` added to each field
    named in ``shift``; a negative ``bandwidth_margin`` shift also lowers ``margin`` (the margin is
    the smallest of its terms, so a lower bandwidth term can only lower it; a positive shift is
    not applied, the correction never admits more than the interpolated saturation voltage does).
    The gradients are the base's (a constant shift), the margin's that of the bandwidth term
    where the shifted term is the smallest. Used by the fast path at a verified trim whose direct
    solve differs from the surrogate beyond the stated error (docs/mission.md, "Verification").
    """

    def __init__(self, base, shift: Mapping[str, float]):
        self.base = base
        self.shift = {k: float(v) for k, v in shift.items()
                      if k != "bandwidth_margin" or float(v) < 0.0}

    def _apply(self, out, g=None):
        out = {k: np.array(v, copy=True) for k, v in out.items()}
        for k, dv in self.shift.items():
            if k in out:
                out[k] = out[k] + dv
        if "bandwidth_margin" in self.shift and "margin" in out:
            low = out["bandwidth_margin"] < out["margin"]
            out["margin"] = np.where(low, out["bandwidth_margin"], out["margin"])
            if g is not None and "bandwidth_margin" in g:
                g = dict(g)
                g["margin"] = np.where(low[:, None], g["bandwidth_margin"], g["margin"])
        return out, g

    def __call__(self, X, voltage_V: float) -> dict[str, np.ndarray]:
        return self._apply(self.base(X, voltage_V))[0]

    def jacobian(self, X, voltage_V: float):
        """Values and derivatives (:meth:`Surrogate.jacobian`) of the shifted evaluator."""
        return self._apply(*self.base.jacobian(X, voltage_V))

    def coarse(self, bounds: TrimBounds) -> np.ndarray:
        """The base evaluator's coarse scan (:meth:`Surrogate.coarse`)."""
        return self.base.coarse(bounds)


def correction(base, exact, x, voltage_V: float) -> dict[str, float]:
    """``exact(x) - base(x)`` for every numeric field and the bandwidth margin at one trim vector
    ``x`` and voltage (the shift of :class:`Corrected`). [field units]"""
    x = np.atleast_2d(np.asarray(x, dtype=float))
    b, e = base(x, voltage_V), exact(x, voltage_V)
    names = NUMERIC_FIELDS + (("bandwidth_margin",) if "bandwidth_margin" in b else ())
    return {k: float(e[k][0] - b[k][0]) for k in names if k in e}
