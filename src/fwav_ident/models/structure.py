"""Bending and twisting of a flapping wing: spar beam with Kelvin–Voigt damping and tension.

Equation (24) of [Roberts2019], as reconstructed in docs/equations.md section 6, in the flapping
(wing)
frame, with ``w`` the out-of-plane deflection (positive up, same sense as the flap angle) and
``th`` the elastic twist (positive nose-up)::

    m w_tt - m x_th th_tt + (EI (w'' + eta w_t''))'' - (T w')'  = N'(y,t) - m y phi_tt
    -m x_th w_tt + I_th th_tt - (GJ (th' + eta th_t'))'        = M'(y,t) + m x_th y phi_tt

``x_th`` is the section centre of mass *aft* of the elastic axis (so a nose-up twist lowers it,
hence the minus signs), ``N'`` and ``M'`` are the strip normal force and moment about the elastic
axis per span (models/aero.py). Root clamped (``w = w' = th = 0``), free tip (``EI w'' = 0``,
``(EI w'')' - T w' = 0``, ``GJ th' = 0``).

The cycle is periodic, and the structure is linear, so its periodic response is the sum of its
harmonic responses. Two discretisations of the same continuous problem are provided:

- ``"fd"`` (:class:`FiniteElementSolver`): Galerkin finite elements on the aero strips (cubic
  Hermite bending, quadratic twist), one small complex linear solve per harmonic; fast.
- ``"bvp"`` (:class:`BVPSolver`): for each harmonic the spatial boundary-value problem is solved
  with ``scipy.integrate.solve_bvp`` (the collocation solver family [Roberts2019] uses, Shampine et
  al.),
  i.e. the BVP of every time step of the cycle, diagonalised by the discrete Fourier transform.

Aero loads depend on the deformation (``w_t`` enters the strip incidence, ``th`` the pitch), so
the cycle iterates loads and deformation (models/cycle.py). To make that iteration converge
for a light wing in air (aerodynamic damping and added mass exceed the structural ones), each
solver moves a quasi-steady linearisation of the strip loads to the left-hand side and adds the
same linearisation of the previous iterate to the right: the converged answer is unchanged.

References
----------
[Roberts2019, eq. 24] and [Roberts2019, secs. Aeroelastic model, Results, Discussion];
docs/equations.md section 6; scipy.integrate.solve_bvp
(Kierzenka & Shampine, ACM TOMS 27(3), 2001).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_bvp

from fwav_ident.exceptions import FwavError
from fwav_ident.models.wing import Wing

_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(4)
_GAUSS_X = 0.5 * (_GAUSS_X + 1.0)
_GAUSS_W = 0.5 * _GAUSS_W


def euler_bernoulli_tip_deflection(load_per_span, length, EI):
    """Tip deflection of a uniform cantilever under uniform load, ``q L^4 / (8 EI)``.

    Parameters
    ----------
    load_per_span : float
        Uniform load ``q``. [N/m]
    length : float
        Cantilever length ``L``. [m]
    EI : float
        Bending stiffness. [N m^2]

    Returns
    -------
    float
        Tip deflection. [m]
    """
    return load_per_span * length**4 / (8.0 * EI)


def pitch_speed(airspeed, reference_speed):
    """Chordwise flow speed of the pitch terms of the load linearisation. [m/s]

    ``U`` in flight. At ``U = 0`` (bench mode) a section still sees a chordwise flow, its own
    flapping speed (``V_x = -h_dot sin(theta)`` in models/aero.py, ~ the plunge speed once the
    section feathers), which carries the pitch stiffness and the pitch-rate damping (apparent
    mass, ``M_a``) that ``U`` carries in flight; the linearisation then uses
    ``reference_speed`` instead.

    Parameters
    ----------
    airspeed : float
        ``U``. [m/s]
    reference_speed : float
        ``max(U, typical flapping speed, 1 m/s)``. [m/s]

    Returns
    -------
    float
        ``U`` if ``U > 0``, else ``reference_speed``. [m/s]
    """
    return float(airspeed) if airspeed > 0 else float(reference_speed)


def linear_aero_coefficients(chord, elastic_axis, *, airspeed, reference_speed, rho,
                             aspect_ratio):
    """Quasi-steady attached-flow linearisation of the strip loads in ``w`` and ``th``.

    The strip normal force and moment per span are written
    ``N' = sum_d (P_w[d] w^(d) + Q_w[d] th^(d))`` and ``M' = sum_d (P_th[d] w^(d) +
    Q_th[d] th^(d))`` for time-derivative orders ``d = 0, 1, 2`` (circulatory force at the
    3/4-chord incidence, apparent mass, DeLaurier's apparent-mass moment).

    Parameters
    ----------
    chord, elastic_axis : array_like
        Chord and elastic-axis position aft of the leading edge. [m]
    airspeed : float
        Chordwise speed of the pitch terms: ``U`` in flight, :func:`pitch_speed` at ``U = 0``.
        [m/s]
    reference_speed : float
        Speed of the circulatory term (``max(U, typical flapping speed)``). [m/s]
    rho : float
        Air density. [kg/m^3]
    aspect_ratio : float
        Wing aspect ratio. [-]

    Returns
    -------
    P_w, Q_w, P_th, Q_th : numpy.ndarray, shape (3, ...)
        Coefficients (SI, per unit span).

    Notes
    -----
    Only a preconditioner of the load–deformation iteration; it does not change the solution.
    """
    c = np.asarray(chord, dtype=float)
    e1 = np.asarray(elastic_axis, dtype=float) - 0.25 * c
    e2 = np.asarray(elastic_axis, dtype=float) - 0.5 * c
    cc = np.pi * rho * c * reference_speed * aspect_ratio / (2.0 + aspect_ratio)
    am = 0.25 * rho * np.pi * c**2
    z = np.zeros_like(c)
    U = airspeed
    lever = 0.75 * c - np.asarray(elastic_axis, dtype=float)   # pitch axis to 3/4 chord
    P_w = np.stack([z, -cc, -am])
    Q_w = np.stack([U * cc, lever * cc + U * am, -e2 * am])
    P_th = np.stack([z, -e1 * cc, -e2 * am])
    Q_th = np.stack([e1 * U * cc, e1 * lever * cc + e2 * U * am - rho * np.pi * c**3 * U / 16,
                     -e2 * e2 * am - rho * np.pi * c**4 / 128])
    return P_w, Q_w, P_th, Q_th


def _hermite(xi, h):
    """Shape functions of one element at local coordinates ``xi`` for the seven local dofs
    ``[w0, w0', th0, w1, w1', th1, th_b]`` (cubic Hermite bending; quadratic twist with an
    internal bubble dof): w, w', w'', th, th'."""
    xi = np.asarray(xi, dtype=float)
    h = np.asarray(h, dtype=float)
    xi, h = np.broadcast_arrays(xi, h)
    hd = h[..., None]
    z = np.zeros_like(xi)
    nw = np.stack([1 - 3 * xi**2 + 2 * xi**3, h * (xi - 2 * xi**2 + xi**3), z,
                   3 * xi**2 - 2 * xi**3, h * (-(xi**2) + xi**3), z, z], axis=-1)
    dw = np.stack([-6 * xi + 6 * xi**2, h * (1 - 4 * xi + 3 * xi**2), z,
                   6 * xi - 6 * xi**2, h * (-2 * xi + 3 * xi**2), z, z], axis=-1) / hd
    d2w = np.stack([-6 + 12 * xi, h * (-4 + 6 * xi), z, 6 - 12 * xi, h * (-2 + 6 * xi), z, z],
                   axis=-1) / hd**2
    nt = np.stack([z, z, 1 - xi, z, z, xi, 4 * xi * (1 - xi)], axis=-1)
    dt = np.stack([z, z, -np.ones_like(xi), z, z, np.ones_like(xi), 4 - 8 * xi], axis=-1) / hd
    return nw, dw, d2w, nt, dt


class _Discretisation:
    """Common geometry of both solvers: strips, section properties, linearised aero."""

    def __init__(self, wing: Wing, edges, aero_constants, airspeed, amplitude, frequency):
        self.wing = wing
        self.edges = np.asarray(edges, dtype=float)
        self.y_mid = 0.5 * (self.edges[1:] + self.edges[:-1])
        self.n_s = self.y_mid.size
        self.airspeed = float(airspeed)
        flap_speed = 2 * np.pi * frequency * abs(amplitude) * 0.75 * wing.semispan_m
        self.reference_speed = max(self.airspeed, flap_speed, 1.0)
        self.pitch_speed = pitch_speed(self.airspeed, self.reference_speed)
        self.rho = float(aero_constants.get("rho_kg_m3", 1.225))
        self.eta = wing.kelvin_voigt_s
        self.torsion_extra = np.zeros(self.n_s)

    def set_torsion_stiffening(self, extra):
        """Add a torsional aero stiffness ``extra`` [N m/m per rad] per strip to the
        preconditioner (e.g. the pitch break of a separating section, much stiffer than the
        attached-flow value). Changes convergence only, never the converged answer."""
        self.torsion_extra = np.maximum(np.asarray(extra, dtype=float), 0.0)

    def section(self, y):
        """Section properties at ``y``: m, x_th (aft of EA), I_th, EI, GJ, aero coefficients."""
        w = self.wing
        c = w.chord(y)
        m = w.mass_per_span(y)
        coeffs = linear_aero_coefficients(c, w.elastic_axis_frac * c, airspeed=self.pitch_speed,
                                          reference_speed=self.reference_speed, rho=self.rho,
                                          aspect_ratio=w.aspect_ratio)
        if np.any(self.torsion_extra):
            coeffs[3][0] = coeffs[3][0] - np.interp(y, self.y_mid, self.torsion_extra)
        return {"m": m, "x_th": w.cg_offset_frac * c, "I_th": m * (w.gyration_frac * c) ** 2,
                "EI": w.bending_stiffness(y), "GJ": w.torsional_stiffness(y),
                "aero": coeffs}


class FiniteElementSolver(_Discretisation):
    """Galerkin finite elements (cubic Hermite bending + quadratic twist) on the aero strips.

    Selected by ``structure="fd"``. Exact nodal deflections for a uniform cantilever under
    uniform load; see the module docstring for the equations.
    """

    def __init__(self, wing, edges, aero_constants, airspeed, amplitude, frequency):
        super().__init__(wing, edges, aero_constants, airspeed, amplitude, frequency)
        self.ndof = 4 * self.n_s  # w, w', th at nodes 1..n_e plus one twist bubble per element
        self._assemble()

    def set_torsion_stiffening(self, extra):
        super().set_torsion_stiffening(extra)
        self._assemble()

    def _allocate(self):
        n_e = self.n_s
        shape = (self.ndof, self.ndof)
        self.K_el, self.K_geo, self.M = (np.zeros(shape) for _ in range(3))
        self.A = [np.zeros(shape) for _ in range(3)]  # aero linearisation, orders 0..2
        self.Lw = np.zeros((self.ndof, n_e))
        self.Lt = np.zeros((self.ndof, n_e))
        self.b_rigid = np.zeros(self.ndof)
        self.Pw = np.zeros((n_e, self.ndof))
        self.Pt = np.zeros((n_e, self.ndof))
        self.P_nodes = np.zeros((n_e + 1, self.ndof))

    def _dofs(self, e):
        bubble = 3 * self.n_s + e
        idx = np.array([3 * (e - 1), 3 * (e - 1) + 1, 3 * (e - 1) + 2,
                        3 * e, 3 * e + 1, 3 * e + 2, bubble])
        return (idx, slice(0, 7)) if e > 0 else (idx[3:], slice(3, 7))

    def _assemble(self):
        self._allocate()
        T = self.wing.tension_N
        n_e = self.n_s
        h = np.diff(self.edges)                                   # (e,)
        yg = self.edges[:-1, None] + h[:, None] * _GAUSS_X[None]  # (e, g)
        wg = h[:, None] * _GAUSS_W[None]
        nw, dw, d2w, nt, dtt = _hermite(np.broadcast_to(_GAUSS_X, yg.shape), h[:, None])
        s = self.section(yg)

        def gram(coef, a, b):
            return np.einsum("eg,egi,egj->eij", wg * coef, a, b)

        k_el = gram(s["EI"], d2w, d2w) + gram(s["GJ"], dtt, dtt)
        k_geo = gram(T * np.ones_like(yg), dw, dw)
        cross = gram(-s["m"] * s["x_th"], nw, nt)
        m_e = (gram(s["m"], nw, nw) + cross + np.swapaxes(cross, 1, 2)
               + gram(s["I_th"], nt, nt))
        P_w, Q_w, P_th, Q_th = s["aero"]
        a_e = [-(gram(P_w[d], nw, nw) + gram(Q_w[d], nw, nt) + gram(P_th[d], nt, nw)
                 + gram(Q_th[d], nt, nt)) for d in range(3)]
        lw = np.einsum("eg,egi->ei", wg, nw)
        lt = np.einsum("eg,egi->ei", wg, nt)
        rig = np.einsum("eg,egi->ei", wg * (-s["m"] * yg), nw) + np.einsum(
            "eg,egi->ei", wg * (s["m"] * s["x_th"] * yg), nt)
        nw_m, _, _, nt_m, _ = _hermite(np.full(n_e, 0.5), h)
        for e in range(n_e):
            idx, loc = self._dofs(e)
            ix = np.ix_(idx, idx)
            self.K_el[ix] += k_el[e][loc, loc]
            self.K_geo[ix] += k_geo[e][loc, loc]
            self.M[ix] += m_e[e][loc, loc]
            for d in range(3):
                self.A[d][ix] += a_e[d][e][loc, loc]
            self.Lw[idx, e] += lw[e, loc]
            self.Lt[idx, e] += lt[e, loc]
            self.b_rigid[idx] += rig[e, loc]
            self.Pw[e, idx] = nw_m[e, loc]
            self.Pt[e, idx] = nt_m[e, loc]
            if e > 0:
                self.P_nodes[e, 3 * (e - 1)] = 1.0
        self.P_nodes[n_e, 3 * (n_e - 1)] = 1.0
        self.K = self.K_el + self.K_geo
        self._cache: tuple[float, int, np.ndarray] | None = None

    def _inverse(self, omega, n_h, n_t):
        """Inverses of the harmonic system matrices (cached for the last ``omega``): the mask of
        the harmonics the response carries (:func:`_unresolved`) and their inverses, shape
        (kept, ndof, ndof); the others are never inverted."""
        if self._cache is not None and self._cache[:2] == (omega, n_h):
            return self._cache[2]
        keep = ~_unresolved(n_t, n_h)
        Om = omega * np.arange(n_h)[keep]
        K = self.K + self.A[0]
        C = self.eta * self.K_el + self.A[1]
        M = self.M + self.A[2]
        sys = K[None] + 1j * Om[:, None, None] * C[None] - (Om**2)[:, None, None] * M[None]
        inv = (keep, np.linalg.inv(sys))
        self._cache = (omega, n_h, inv)
        return inv

    def static_response(self, load_per_span, moment_per_span=None):
        """Static deflection and twist under strip loads ``N'`` (and ``M'``), shape (n_s,).

        Returns
        -------
        dict
            ``w_nodes`` [m] at the strip edges (root first), ``w`` and ``th`` at the strip
            midpoints [m], [rad].
        """
        f = self.Lw @ np.asarray(load_per_span, dtype=float)
        if moment_per_span is not None:
            f = f + self.Lt @ np.asarray(moment_per_span, dtype=float)
        x = np.linalg.solve(self.K, f)
        return {"w_nodes": self.P_nodes @ x, "w": self.Pw @ x, "th": self.Pt @ x}

    def periodic_response(self, normal, moment, phi_ddot, previous, omega):
        """Periodic deformation for periodic strip loads (one harmonic solve per frequency).

        Parameters
        ----------
        normal, moment : numpy.ndarray, shape (n_t, n_s)
            Strip normal force ``N'`` [N/m] and moment about the elastic axis ``M'`` [N m/m].
        phi_ddot : numpy.ndarray, shape (n_t,)
            Flap acceleration (rigid-body inertial load). [rad/s^2]
        previous : dict
            Previous deformation (keys ``x``, ``x_dot``, ``x_ddot`` for the preconditioner
            correction; missing means zero).
        omega : float
            Flapping angular frequency. [rad/s]

        Returns
        -------
        dict
            Strip-midpoint ``w, w_dot, w_ddot`` [m, m/s, m/s^2], ``th, th_dot, th_ddot``
            [rad, rad/s, rad/s^2], shape (n_t, n_s); ``w_nodes`` (n_t, n_s + 1); ``th_tip``
            (n_t,); ``y_nodes``; and the dof histories ``x, x_dot, x_ddot``.
        """
        n_t = normal.shape[0]
        F = normal @ self.Lw.T + moment @ self.Lt.T + np.outer(phi_ddot, self.b_rigid)
        if "x" in previous:
            F = F + (previous["x"] @ self.A[0].T + previous["x_dot"] @ self.A[1].T
                     + previous["x_ddot"] @ self.A[2].T)
        Fh = np.fft.rfft(F, axis=0)
        Om = omega * np.arange(Fh.shape[0])
        keep, inv = self._inverse(omega, Fh.shape[0], n_t)
        Xh = np.zeros_like(Fh)
        Xh[keep] = np.einsum("hij,hj->hi", inv, Fh[keep])
        d1 = 1j * Om
        x = np.fft.irfft(Xh, n_t, axis=0)
        x_dot = np.fft.irfft(d1[:, None] * Xh, n_t, axis=0)
        x_ddot = np.fft.irfft(-(Om**2)[:, None] * Xh, n_t, axis=0)
        return self._strip_fields(x, x_dot, x_ddot)

    def fields_from_dofs(self, x, omega):
        """Strip fields (as :meth:`periodic_response` returns) of a periodic dof history ``x``
        (n_t, ndof), with spectral time derivatives over the resolved harmonics."""
        n_t = x.shape[0]
        Xh = np.fft.rfft(x, axis=0)
        Xh[_unresolved(n_t, Xh.shape[0])] = 0.0
        Om = omega * np.arange(Xh.shape[0])
        x = np.fft.irfft(Xh, n_t, axis=0)
        x_dot = np.fft.irfft(1j * Om[:, None] * Xh, n_t, axis=0)
        x_ddot = np.fft.irfft(-(Om**2)[:, None] * Xh, n_t, axis=0)
        return self._strip_fields(x, x_dot, x_ddot)

    def _strip_fields(self, x, x_dot, x_ddot):
        w_nodes = x @ self.P_nodes.T
        return {"w": x @ self.Pw.T, "w_dot": x_dot @ self.Pw.T, "w_ddot": x_ddot @ self.Pw.T,
                "th": x @ self.Pt.T, "th_dot": x_dot @ self.Pt.T, "th_ddot": x_ddot @ self.Pt.T,
                "w_nodes": w_nodes, "th_tip": x[:, 3 * self.n_s - 1],
                "y_nodes": self.edges.copy(),
                "x": x, "x_dot": x_dot, "x_ddot": x_ddot}


class BVPSolver(_Discretisation):
    """Per-harmonic spatial boundary-value problems solved with ``scipy.integrate.solve_bvp``.

    Selected by ``structure="bvp"``. The state is ``[W, W', Mb, S~, Th, T~]`` per harmonic
    (complex, split into real and imaginary parts): bending moment ``Mb = EI* W''``, shear
    ``S~ = Mb' - T W' - Qint(y)`` and torque ``T~ = GJ* Th' + Pint(y)``, where ``Qint`` and
    ``Pint`` are the running integrals of the piecewise-constant strip loads (so the ODE
    right-hand side stays continuous at the strip edges). ``EI* = EI (1 + i Omega eta)``.
    """

    def __init__(self, wing, edges, aero_constants, airspeed, amplitude, frequency, tol=1e-6):
        super().__init__(wing, edges, aero_constants, airspeed, amplitude, frequency)
        self.tol = tol
        self._mesh = np.unique(np.concatenate([self.edges, self.y_mid]))
        self._previous_sol: dict[int, object] = {}

    @staticmethod
    def _interp_c(y, xp, fp):
        return np.interp(y, xp, fp.real) + 1j * np.interp(y, xp, fp.imag)

    def solve_harmonic(self, Omega, q_hat, p_hat, rigid_hat, old=None, guess=None,
                       with_aero=True):
        """Solve one harmonic's BVP.

        Parameters
        ----------
        Omega : float
            Angular frequency of the harmonic (0 for the static part). [rad/s]
        q_hat, p_hat : numpy.ndarray, shape (n_s,)
            Complex strip amplitudes of ``N'`` [N/m] and ``M'`` [N m/m].
        rigid_hat : complex
            Amplitude of ``phi_ddot`` (rigid-body inertial load). [rad/s^2]
        old : callable, optional
            ``old(y) -> (W, Th)`` of the previous iterate (preconditioner correction).
        guess : object, optional
            A previous ``solve_bvp`` solution to start from.
        with_aero : bool
            Include the linearised-aero preconditioner (False: the bare structure).

        Returns
        -------
        object
            The ``solve_bvp`` result (``.sol(y)`` gives the 12 real state components).
        """
        edges, R, T = self.edges, self.wing.semispan_m, self.wing.tension_N
        dy = np.diff(edges)
        q_int = np.concatenate([[0.0], np.cumsum(q_hat * dy)])
        p_int = np.concatenate([[0.0], np.cumsum(p_hat * dy)])
        iw = 1j * Omega
        ords = np.array([1.0, iw, iw**2])

        def coeffs(y):
            s = self.section(y)
            P_w, Q_w, P_th, Q_th = (np.tensordot(ords, a, axes=1) * with_aero
                                    for a in s["aero"])
            z_ww = -(Omega**2) * s["m"] - P_w
            z_wt = Omega**2 * s["m"] * s["x_th"] - Q_w
            z_tw = Omega**2 * s["m"] * s["x_th"] - P_th
            z_tt = -(Omega**2) * s["I_th"] - Q_th
            r_w = -s["m"] * y * rigid_hat + 0j
            r_t = s["m"] * s["x_th"] * y * rigid_hat + 0j
            if old is not None:
                w_o, t_o = old(y)
                r_w = r_w - (P_w * w_o + Q_w * t_o)
                r_t = r_t - (P_th * w_o + Q_th * t_o)
            ei = s["EI"] * (1 + iw * self.eta)
            gj = s["GJ"] * (1 + iw * self.eta)
            return z_ww, z_wt, z_tw, z_tt, r_w, r_t, ei, gj

        def fun(y, Y):
            Z = Y[:6] + 1j * Y[6:]
            W, W1, Mb, S, Th, Tq = Z
            z_ww, z_wt, z_tw, z_tt, r_w, r_t, ei, gj = coeffs(y)
            qi = self._interp_c(y, edges, q_int)
            pi_ = self._interp_c(y, edges, p_int)
            dZ = np.stack([W1, Mb / ei, S + qi + T * W1, r_w - z_ww * W - z_wt * Th,
                           (Tq - pi_) / gj, z_tw * W + z_tt * Th - r_t])
            return np.concatenate([dZ.real, dZ.imag])

        def bc(ya, yb):
            Za = ya[:6] + 1j * ya[6:]
            Zb = yb[:6] + 1j * yb[6:]
            res = np.array([Za[0], Za[1], Za[4], Zb[2], Zb[3] + q_int[-1], Zb[5] - p_int[-1]])
            return np.concatenate([res.real, res.imag])

        mesh = self._mesh if guess is None else guess.x
        y0 = np.zeros((12, mesh.size)) if guess is None else guess.sol(mesh)
        sol = solve_bvp(fun, bc, mesh, y0, tol=self.tol, max_nodes=20000)
        if sol.status != 0:
            raise FwavError(f"structure BVP (Omega = {Omega:.3g} rad/s, span {R} m) did not "
                            f"converge: {sol.message}")
        return sol

    def static_response(self, load_per_span, moment_per_span=None):
        """Static deflection and twist under strip loads (harmonic 0), like the FE solver."""
        p = np.zeros(self.n_s) if moment_per_span is None else np.asarray(moment_per_span)
        sol = self.solve_harmonic(0.0, np.asarray(load_per_span) + 0j, p + 0j, 0.0,
                                  with_aero=False)
        return {"w_nodes": sol.sol(self.edges)[0], "w": sol.sol(self.y_mid)[0],
                "th": sol.sol(self.y_mid)[4]}

    def periodic_response(self, normal, moment, phi_ddot, previous, omega):
        """Same contract as :meth:`FiniteElementSolver.periodic_response` (no ``x`` keys;
        the previous iterate is kept as the per-harmonic ``solve_bvp`` solutions)."""
        n_t = normal.shape[0]
        qh = np.fft.rfft(normal, axis=0)
        ph = np.fft.rfft(moment, axis=0)
        rh = np.fft.rfft(phi_ddot)
        pts = np.concatenate([self.edges, self.y_mid])
        vals = np.zeros((qh.shape[0], 2, pts.size), dtype=complex)
        skip = _unresolved(n_t, qh.shape[0])
        for n in range(qh.shape[0]):
            if skip[n]:
                continue  # not carried by the response: left zero, no BVP to solve
            prev = self._previous_sol.get(n)
            old = None
            if prev is not None:
                def old(y, prev=prev):
                    s = prev.sol(y)
                    return s[0] + 1j * s[6], s[4] + 1j * s[10]
            sol = self.solve_harmonic(omega * n, qh[n], ph[n], rh[n], old=old, guess=prev)
            self._previous_sol[n] = sol
            s = sol.sol(pts)
            vals[n, 0] = s[0] + 1j * s[6]
            vals[n, 1] = s[4] + 1j * s[10]
        Om = omega * np.arange(qh.shape[0])
        d1 = 1j * Om
        def series(k, factor=None):
            v = vals[:, k, :] if factor is None else factor[:, None] * vals[:, k, :]
            return np.fft.irfft(v, n_t, axis=0)
        n_e = self.edges.size
        w_all, t_all = series(0), series(1)
        wd, td = series(0, d1), series(1, d1)
        wdd, tdd = series(0, -(Om**2)), series(1, -(Om**2))
        return {"w": w_all[:, n_e:], "w_dot": wd[:, n_e:], "w_ddot": wdd[:, n_e:],
                "th": t_all[:, n_e:], "th_dot": td[:, n_e:], "th_ddot": tdd[:, n_e:],
                "w_nodes": w_all[:, :n_e], "th_tip": t_all[:, n_e - 1],
                "y_nodes": self.edges.copy()}


def _unresolved(n_t, n_h):
    """Harmonics not carried by the response: the Nyquist bin of an even-length cycle (a
    sample-to-sample zigzag, not a resolved motion) and everything above ``n_t/4``."""
    keep = np.arange(n_h) <= n_t // 4
    return ~keep


def make_solver(kind, wing, edges, *, aero_constants, airspeed, amplitude, frequency,
                bvp_tol=1e-6):
    """Structural solver for ``kind`` in {"rigid", "fd", "bvp"} (None for rigid)."""
    if kind == "rigid":
        return None
    if kind == "fd":
        return FiniteElementSolver(wing, edges, aero_constants, airspeed, amplitude, frequency)
    if kind == "bvp":
        return BVPSolver(wing, edges, aero_constants, airspeed, amplitude, frequency,
                         tol=bvp_tol)
    raise ValueError(f"structure {kind!r}: expected 'rigid', 'fd' or 'bvp'")
