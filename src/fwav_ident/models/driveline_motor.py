"""Drive line with motor-side losses, form ``quadratic-damping-motor``.

The losses of the form ``quadratic-damping`` (:mod:`fwav_ident.models.driveline`) all sit on the
load side. This form splits them by the side of the gear they act on (docs/model-forms.md
section 7)::

    J_s*phi_ddot + (B_load + N**2*B_m)*phi_dot + N*T_c*tanh(phi_dot/w_eps)
        + B_aero*|phi_dot|*phi_dot + K_s*phi = N*K_t*i
    J_s = J_load + N**2*J_m
    V_m = R*i + K_t*N*phi_dot

``B_load`` is the viscous loss on the load side (bearings, hinge), ``B_m`` the viscous loss of the
motor at motor speed (reflected by ``N**2``), ``T_c`` the Coulomb friction torque of the motor
(brushes, reflected by ``N``) with the sign smoothed over the fixed speed ``w_eps``. With the
motor terms at zero and ``J_s`` given directly the form is the default one.

Every function is pure and vectorised (numpy broadcasting), SI units, keyword names as in
docs/model-forms.md section 7. ``omega`` is an angular frequency [rad/s].

References
----------
[ISMA2018, eq. 1] and [ISMA2018, eq. 2] (drive-line equation and motor equation), extended with
the motor-side losses of docs/model-forms.md section 7; describing functions as in
docs/equations.md section 4.3.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from fwav_ident.models.driveline import HB_QUADRATIC_GAIN, MEAN_ABS_COS_CUBED, first_harmonic

#: Ratio ``w_eps / (smallest dwell's stroke-speed amplitude)`` (docs/model-forms.md section 7).
W_EPS_FRACTION = 0.02
#: Largest ratio of Coulomb to drive torque ``T_c/(K_t I)`` at which the first-harmonic balance
#: is within 1 % in amplitude and 2 deg in phase of time integration over a 16-26 Hz wing sweep
#: (measured: 0.2 %/0.34 deg at 0.1, 1.2 %/0.63 deg at 0.3, 6.5 %/2.7 deg at 0.5;
#: benchmarks/bench_driveline_motor.py). Above it the fit switches to
#: :func:`harmonic_response_multi` (eight odd harmonics: 0.6 %/0.3 deg at 0.5).
HB_COULOMB_VALIDITY = 0.25

# Gauss-Legendre nodes of the describing-function quadrature (two panels, see coulomb_harmonic).
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_GL_X, _GL_W = 0.5 * (_GL_X + 1.0), 0.5 * _GL_W


def total_inertia(N, J_load, J_m):
    """Inertia seen at the load, ``J_s = J_load + N**2*J_m``.

    Parameters
    ----------
    N : array_like
        Gear ratio, motor : load speed. [-]
    J_load : array_like
        Inertia on the load side of the gear (load and gear). [kg m^2]
    J_m : array_like
        Rotor inertia at motor speed. [kg m^2]

    Returns
    -------
    numpy.ndarray
        ``J_s``. [kg m^2]
    """
    return np.asarray(J_load, dtype=float) + np.asarray(N, dtype=float) ** 2 * np.asarray(
        J_m, dtype=float
    )


def viscous_damping(N, B_load, B_m):
    """Viscous damping seen at the load, ``B_load + N**2*B_m``.

    Parameters
    ----------
    N : array_like
        Gear ratio. [-]
    B_load : array_like
        Load-side viscous loss. [N m s/rad]
    B_m : array_like
        Motor viscous loss at motor speed. [N m s/rad]

    Returns
    -------
    numpy.ndarray
        Viscous damping at the load. [N m s/rad]
    """
    return np.asarray(B_load, dtype=float) + np.asarray(N, dtype=float) ** 2 * np.asarray(
        B_m, dtype=float
    )


def coulomb_harmonic(speed_amplitude, w_eps, *, derivative=False):
    """First-harmonic amplitude of ``tanh(v/w_eps)`` for ``v = V cos(tau)`` (describing function).

    Parameters
    ----------
    speed_amplitude : array_like
        Stroke-speed amplitude ``V = omega*Phi`` (>= 0). [rad/s]
    w_eps : array_like
        Smoothing speed of the sign (> 0). [rad/s]
    derivative : bool, optional
        Also return ``d(result)/dV``. [s/rad]

    Returns
    -------
    numpy.ndarray
        ``c1(V) = (1/pi) * integral_0^{2 pi} tanh(V cos(tau)/w_eps) cos(tau) dtau`` [-]: 0 at
        ``V = 0``, ``4/pi`` (the square wave of a sharp sign) for ``V >> w_eps``; with
        ``derivative``, the pair ``(c1, dc1/dV)``.

    Notes
    -----
    By symmetry ``c1 = (4/pi) * integral_0^{pi/2} tanh(a sin s) sin s ds`` with ``a = V/w_eps``.
    The integrand turns over within ``s ~ 1/a`` of 0, so the integral is taken in two
    Gauss-Legendre panels, ``[0, s1]`` and ``[s1, pi/2]`` with ``s1 = min(pi/2, 8/a)``; that
    resolves the corner at any ``a`` (relative error below 1e-12 against an adaptive quadrature
    for ``a`` from 1e-3 to 1e4). The cycle-mean power of the smoothed Coulomb term under
    sinusoidal motion is exactly ``N*T_c*V*c1/2``.
    """
    V = np.asarray(speed_amplitude, dtype=float)
    eps = np.asarray(w_eps, dtype=float)
    a = np.abs(V) / eps
    s1 = np.minimum(np.pi / 2, 8.0 / np.maximum(a, 1e-300))
    lo = s1[..., None] * _GL_X
    hi = s1[..., None] + (np.pi / 2 - s1[..., None]) * _GL_X
    w_lo = s1[..., None] * _GL_W
    w_hi = (np.pi / 2 - s1[..., None]) * _GL_W
    s = np.concatenate([lo, hi], axis=-1)
    w = np.concatenate([w_lo, w_hi], axis=-1)
    x = a[..., None] * np.sin(s)
    c1 = 4.0 / np.pi * np.sum(w * np.tanh(x) * np.sin(s), axis=-1)
    if not derivative:
        return c1
    dc1 = (
        4.0 / np.pi * np.sum(w * np.sin(s) ** 2 / np.cosh(np.minimum(x, 350.0)) ** 2, axis=-1) / eps
    )
    return c1, dc1


def damping_force_amplitude(omega, amplitude, N, B_load, B_m, T_c, w_eps, B_aero):
    """First-harmonic amplitude of all damping torques under ``phi = Phi sin(omega t - psi)``.

    Parameters
    ----------
    omega : array_like
        Drive angular frequency. [rad/s]
    amplitude : array_like
        Stroke amplitude ``Phi``. [rad]
    N, B_load, B_m, T_c, w_eps, B_aero : array_like
        Gear ratio [-], viscous losses [N m s/rad], Coulomb torque [N m], smoothing speed
        [rad/s], quadratic aerodynamic damping [kg m^2].

    Returns
    -------
    numpy.ndarray
        ``Q = (B_load + N**2 B_m) V + N T_c c1(V) + 8/(3 pi) B_aero V**2`` with ``V = omega*Phi``;
        it is in phase with the stroke speed. [N m]
    """
    V = np.asarray(omega, dtype=float) * np.asarray(amplitude, dtype=float)
    return (
        viscous_damping(N, B_load, B_m) * V
        + np.asarray(N, dtype=float) * np.asarray(T_c, dtype=float) * coulomb_harmonic(V, w_eps)
        + HB_QUADRATIC_GAIN * np.asarray(B_aero, dtype=float) * V**2
    )


def equivalent_damping(omega, amplitude, N, B_load, B_m, T_c, w_eps, B_aero):
    """Equivalent viscous damping of the first harmonic, ``Q/(omega*Phi)``. [N m s/rad]

    Parameters
    ----------
    omega, amplitude, N, B_load, B_m, T_c, w_eps, B_aero : array_like
        As in :func:`damping_force_amplitude`.

    Returns
    -------
    numpy.ndarray
        ``B_eq``; at ``Phi = 0`` the limit ``B_load + N**2 B_m + N T_c/w_eps``. [N m s/rad]
    """
    V = np.asarray(omega, dtype=float) * np.asarray(amplitude, dtype=float)
    Vs = np.where(V > 0, V, 1.0)
    c_over_v = np.where(
        V > 0, coulomb_harmonic(Vs, w_eps) / Vs, 1.0 / np.asarray(w_eps, dtype=float)
    )
    return (
        viscous_damping(N, B_load, B_m)
        + np.asarray(N, dtype=float) * np.asarray(T_c, dtype=float) * c_over_v
        + HB_QUADRATIC_GAIN * np.asarray(B_aero, dtype=float) * V
    )


def harmonic_response(
    omega, current_amplitude, J_s, B_load, B_m, T_c, w_eps, B_aero, K_s, N, K_t, *, max_iter=100
):
    """Steady stroke amplitude and phase lag under ``i = I sin(omega t)``, by harmonic balance.

    Parameters
    ----------
    omega : array_like
        Drive angular frequency. [rad/s]
    current_amplitude : array_like
        Current amplitude ``I``. [A]
    J_s : array_like
        Inertia at the load (``total_inertia``). [kg m^2]
    B_load, B_m : array_like
        Load-side and motor viscous losses. [N m s/rad]
    T_c : array_like
        Motor Coulomb friction torque. [N m]
    w_eps : array_like
        Smoothing speed of the Coulomb sign. [rad/s]
    B_aero : array_like
        Quadratic aerodynamic damping (0 for an inertia beam). [kg m^2]
    K_s : array_like
        Spring stiffness. [N m/rad]
    N : array_like
        Gear ratio. [-]
    K_t : array_like
        Torque constant. [N m/A]

    Returns
    -------
    amplitude_rad, phase_rad : numpy.ndarray
        ``Phi`` of ``phi = Phi sin(omega t - psi)`` [rad] and the lag ``psi`` in ``[0, pi]`` [rad].

    Notes
    -----
    The amplitude solves ``h(Phi) = (Phi D)**2 + Q(Phi)**2 - (N K_t I)**2 = 0`` with
    ``D = K_s - J_s omega**2`` and the damping amplitude ``Q`` of :func:`damping_force_amplitude`.
    ``Q`` increases with ``Phi`` (each term does), so ``h`` has exactly one positive root. It is
    found for all points at once by Newton's method on ``log S = 2 log(N K_t I)``,
    ``S = (Phi D)**2 + Q**2``, in ``log Phi`` (nearly linear: a sum of powers 2 to 4), kept inside
    a bracket below ``Phi_hi`` (the amplitude at which any single term alone balances the drive)
    with a bisection step whenever Newton would leave it. The phase is
    ``psi = atan2(Q, Phi D)``. Valid while the first harmonic dominates the motion: the test
    compares with time integration where the Coulomb torque ``N T_c`` is below half the drive
    torque ``N K_t I``; the first harmonic meets 1 % in amplitude and 2 deg in phase up to
    a ratio of about 0.28 (:data:`HB_COULOMB_VALIDITY`); up to 0.5 the balance of several
    harmonics, :func:`harmonic_response_multi`, does.
    """
    w, I_a, J, Bl, Bm, Tc, eps, Ba, K, n, kt = np.broadcast_arrays(
        *(
            np.asarray(x, dtype=float)
            for x in (omega, current_amplitude, J_s, B_load, B_m, T_c, w_eps, B_aero, K_s, N, K_t)
        )
    )
    F = np.abs(n * kt * I_a)
    D = K - J * w**2
    Bv = Bl + n**2 * Bm
    with np.errstate(divide="ignore", invalid="ignore"):
        cands = np.stack(
            [F / np.abs(D), F / (w * Bv), np.sqrt(F / (HB_QUADRATIC_GAIN * Ba * w**2))]
        )
    cands = np.where(np.isfinite(cands) & (cands >= 0), cands, np.inf)
    hi = np.min(cands, axis=0)
    finite = np.isfinite(hi) & (F > 0)
    hi = np.where(finite, hi, 1.0)
    # Newton in log(Phi) on log S(Phi) = 2 log F, S = (Phi D)**2 + Q**2: log S is close to linear
    # in log Phi (a sum of powers 2..4), so a few steps suffice from any start.
    Ff = np.where(finite, F, 1.0)
    target = 2.0 * np.log(Ff)
    u_hi = np.log(hi)
    u_lo = u_hi - 60.0
    u = u_hi - 0.5
    for _ in range(max_iter):
        x = np.exp(u)
        V = w * x
        c1, dc1 = coulomb_harmonic(V, eps, derivative=True)
        Q = Bv * V + n * Tc * c1 + HB_QUADRATIC_GAIN * Ba * V**2
        dQ = w * (Bv + n * Tc * dc1 + 2.0 * HB_QUADRATIC_GAIN * Ba * V)
        S = (x * D) ** 2 + Q**2
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.log(S) - target
            slope = x * (2.0 * x * D**2 + 2.0 * Q * dQ) / S
            un = u - r / slope
        u_lo = np.where(r < 0, u, u_lo)
        u_hi = np.where(r > 0, u, u_hi)
        bad = ~np.isfinite(un) | (un <= u_lo) | (un >= u_hi)
        un = np.where(bad, 0.5 * (u_lo + u_hi), un)
        done = np.abs(un - u) <= 1e-13
        u = un
        if np.all(done | ~finite):
            break
    x = np.exp(u)
    amplitude = np.where(finite, x, np.where(F == 0, 0.0, np.inf))
    af = np.where(np.isfinite(amplitude), amplitude, 0.0)
    Q = damping_force_amplitude(w, af, n, Bl, Bm, Tc, eps, Ba)
    phase = np.where(np.isfinite(amplitude) & (af > 0), np.arctan2(Q, af * D), np.pi / 2)
    return amplitude, phase


def current_for_amplitude(omega, amplitude, J_s, B_load, B_m, T_c, w_eps, B_aero, K_s, N, K_t):
    """Current amplitude that holds a stroke amplitude (inverse harmonic balance, closed form).

    Parameters
    ----------
    omega, amplitude : array_like
        Drive angular frequency [rad/s] and stroke amplitude [rad].
    J_s, B_load, B_m, T_c, w_eps, B_aero, K_s, N, K_t : array_like
        As in :func:`harmonic_response`. [SI]

    Returns
    -------
    numpy.ndarray
        ``I = hypot(Phi D, Q)/(N K_t)``. [A]
    """
    w = np.asarray(omega, dtype=float)
    phi = np.asarray(amplitude, dtype=float)
    D = np.asarray(K_s, dtype=float) - np.asarray(J_s, dtype=float) * w**2
    Q = damping_force_amplitude(w, phi, N, B_load, B_m, T_c, w_eps, B_aero)
    return np.hypot(phi * D, Q) / (np.asarray(N, dtype=float) * np.asarray(K_t, dtype=float))


def cycle_powers(omega, amplitude, current_amplitude, N, B_load, B_m, T_c, w_eps, B_aero, R):
    """Cycle-averaged powers of the steady sinusoidal motion, by loss component.

    Parameters
    ----------
    omega, amplitude : array_like
        Drive angular frequency [rad/s] and stroke amplitude [rad].
    current_amplitude : array_like
        Motor current amplitude. [A]
    N, B_load, B_m, T_c, w_eps, B_aero : array_like
        As in :func:`damping_force_amplitude`.
    R : array_like
        Terminal resistance. [ohm]

    Returns
    -------
    dict of numpy.ndarray
        Powers [W]: ``P_aero``, ``P_load`` (``B_load``), ``P_motor_viscous`` (``N**2 B_m``),
        ``P_motor_coulomb``, ``P_motor_mech`` (their sum), ``P_friction`` (load + motor
        mechanical), ``P_mech`` (all mechanical dissipation), ``P_copper`` (``R <i**2>``),
        ``P_el`` (``<V_m i>``); ``efficiency = P_aero/P_el`` [-].

    Notes
    -----
    Spring and inertia store energy without dissipating it, and with ``K_e = K_t`` (SI) the
    back-EMF power ``<K_t N phi_dot i>`` is the mechanical input, so ``<V_m i> = R I**2/2 +
    P_load + P_motor_mech + P_aero``. For ``v = V cos``: ``<v**2> = V**2/2``,
    ``<|v|**3> = 4/(3 pi) V**3``, ``<tanh(v/w_eps) v> = V c1(V)/2``.
    """
    V = np.asarray(omega, dtype=float) * np.asarray(amplitude, dtype=float)
    n = np.asarray(N, dtype=float)
    p_aero = MEAN_ABS_COS_CUBED * np.asarray(B_aero, dtype=float) * np.abs(V) ** 3
    p_load = 0.5 * np.asarray(B_load, dtype=float) * V**2
    p_mv = 0.5 * n**2 * np.asarray(B_m, dtype=float) * V**2
    p_mc = 0.5 * n * np.asarray(T_c, dtype=float) * V * coulomb_harmonic(V, w_eps)
    p_cu = 0.5 * np.asarray(R, dtype=float) * np.asarray(current_amplitude, dtype=float) ** 2
    p_el = p_cu + p_load + p_mv + p_mc + p_aero
    with np.errstate(divide="ignore", invalid="ignore"):
        eff = np.where(p_el > 0, p_aero / np.where(p_el > 0, p_el, 1.0), 0.0)
    return {
        "P_aero": p_aero,
        "P_load": p_load,
        "P_motor_viscous": p_mv,
        "P_motor_coulomb": p_mc,
        "P_motor_mech": p_mv + p_mc,
        "P_friction": p_load + p_mv + p_mc,
        "P_mech": p_load + p_mv + p_mc + p_aero,
        "P_copper": p_cu,
        "P_el": p_el,
        "efficiency": eff,
    }


def damping_torque(speed, N, B_load, B_m, T_c, w_eps, B_aero):
    """Instantaneous damping torque at the load. [N m]

    Parameters
    ----------
    speed : array_like
        Stroke speed ``phi_dot``. [rad/s]
    N, B_load, B_m, T_c, w_eps, B_aero : array_like
        As in :func:`damping_force_amplitude`.

    Returns
    -------
    numpy.ndarray
        ``(B_load + N**2 B_m) phi_dot + N T_c tanh(phi_dot/w_eps) + B_aero |phi_dot| phi_dot``.
    """
    v = np.asarray(speed, dtype=float)
    return (
        viscous_damping(N, B_load, B_m) * v
        + np.asarray(N, dtype=float)
        * np.asarray(T_c, dtype=float)
        * np.tanh(v / np.asarray(w_eps, dtype=float))
        + np.asarray(B_aero, dtype=float) * np.abs(v) * v
    )


def steady_cycle(
    omega,
    current_amplitude,
    J_s,
    B_load,
    B_m,
    T_c,
    w_eps,
    B_aero,
    K_s,
    N,
    K_t,
    *,
    n_settle=None,
    n_points=256,
    rtol=1e-9,
    atol=1e-12,
):
    """One steady, time-integrated cycle for many drive frequencies at once.

    Parameters
    ----------
    omega : array_like
        Drive angular frequencies, shape ``(K,)``. [rad/s]
    current_amplitude, J_s, B_load, B_m, T_c, w_eps, B_aero, K_s, N, K_t : array_like
        As in :func:`harmonic_response`, broadcast to ``(K,)``. [SI]
    n_settle : int, optional
        Cycles integrated before the recorded one; default from the smallest equivalent damping
        ratio (start error decays by 1e-4), clipped to 5-80. [-]
    n_points : int, optional
        Samples of the recorded cycle (uniform in phase). [-]
    rtol, atol : float, optional
        Tolerances of ``solve_ivp`` (DOP853).

    Returns
    -------
    dict of numpy.ndarray
        Shape ``(K, n_points)``: ``time_s`` (from the start of the recorded cycle), ``angle_rad``,
        ``speed_rad_s``, ``acceleration_rad_s2``, ``current_A``.

    Notes
    -----
    Integrated in the phase ``tau = omega t`` (period ``2 pi`` for every system), started from
    the harmonic-balance solution. The smoothed sign makes the equation smooth, so an explicit
    high-order method is accurate; it takes small steps where the speed crosses zero.
    """
    w, I_a, J, Bl, Bm, Tc, eps, Ba, K, n, kt = (
        np.atleast_1d(a).astype(float)
        for a in np.broadcast_arrays(
            *(
                np.asarray(x, dtype=float)
                for x in (
                    omega,
                    current_amplitude,
                    J_s,
                    B_load,
                    B_m,
                    T_c,
                    w_eps,
                    B_aero,
                    K_s,
                    N,
                    K_t,
                )
            )
        )
    )
    amp, psi = harmonic_response(w, I_a, J, Bl, Bm, Tc, eps, Ba, K, n, kt)
    amp = np.where(np.isfinite(amp), amp, 0.0)
    F = n * kt * I_a
    if n_settle is None:
        b_eq = equivalent_damping(w, amp, n, Bl, Bm, Tc, eps, Ba)
        zeta = np.min(b_eq / (2 * np.sqrt(K * J)))
        n_settle = int(np.clip(np.ceil(np.log(1e4) / (2 * np.pi * max(zeta, 1e-6))), 5, 80))
    m = w.size

    def rhs(tau, y):
        phi, dphi = y[:m], y[m:]
        tq = damping_torque(w * dphi, n, Bl, Bm, Tc, eps, Ba)
        return np.concatenate([dphi, (F * np.sin(tau) - K * phi - tq) / (J * w**2)])

    y0 = np.concatenate([-amp * np.sin(psi), amp * np.cos(psi)])
    tau0 = 2.0 * np.pi * n_settle
    tau_out = tau0 + 2.0 * np.pi * np.arange(n_points) / n_points
    sol = solve_ivp(
        rhs, (0.0, tau0 + 2.0 * np.pi), y0, t_eval=tau_out, method="DOP853", rtol=rtol, atol=atol
    )
    if not sol.success:
        raise RuntimeError(f"steady-cycle integration failed: {sol.message}")
    phi, speed = sol.y[:m], w[:, None] * sol.y[m:]
    i = I_a[:, None] * np.sin(tau_out)[None, :]
    acc = (
        n[:, None] * kt[:, None] * i
        - K[:, None] * phi
        - damping_torque(
            speed, n[:, None], Bl[:, None], Bm[:, None], Tc[:, None], eps[:, None], Ba[:, None]
        )
    ) / J[:, None]
    return {
        "time_s": (tau_out[None, :] - tau0) / w[:, None],
        "angle_rad": phi,
        "speed_rad_s": speed,
        "acceleration_rad_s2": acc,
        "current_A": i,
    }


def steady_response_integrated(
    omega, current_amplitude, J_s, B_load, B_m, T_c, w_eps, B_aero, K_s, N, K_t, **kw
):
    """First-harmonic amplitude and phase lag of the time-integrated steady cycle.

    Parameters
    ----------
    omega, current_amplitude, J_s, B_load, B_m, T_c, w_eps, B_aero, K_s, N, K_t : array_like
        As in :func:`harmonic_response`. [SI]
    **kw
        ``n_settle, n_points, rtol, atol`` of :func:`steady_cycle`.

    Returns
    -------
    amplitude_rad, phase_rad : numpy.ndarray
        The reference of :func:`harmonic_response` (the agreement test, the benchmark). [rad]
    """
    cyc = steady_cycle(
        omega,
        current_amplitude,
        J_s,
        B_load,
        B_m,
        T_c,
        w_eps,
        B_aero,
        K_s,
        N,
        K_t,
        **{"n_points": 128, "rtol": 1e-8, **kw},
    )
    return first_harmonic(cyc["angle_rad"])


def integrated_cycle_powers(
    omega,
    current_amplitude,
    J_s,
    B_load,
    B_m,
    T_c,
    w_eps,
    B_aero,
    K_s,
    N,
    K_t,
    R,
    *,
    n_points=1024,
    **kw,
):
    """Cycle means of a steady time-integrated cycle, by loss component (the energy balance).

    Parameters
    ----------
    omega, current_amplitude, J_s, B_load, B_m, T_c, w_eps, B_aero, K_s, N, K_t : array_like
        As in :func:`harmonic_response`. [SI]
    R : float
        Terminal resistance. [ohm]
    n_points : int, optional
        Samples of the cycle. [-]

    Returns
    -------
    dict of numpy.ndarray
        ``P_el`` (``<V_m i>``, ``V_m = R i + K_t N phi_dot``), ``P_copper``, ``P_load``,
        ``P_motor_viscous``, ``P_motor_coulomb``, ``P_aero`` [W], each from the simulated signals,
        and ``amplitude_rad`` (first harmonic).
    """
    cyc = steady_cycle(
        omega,
        current_amplitude,
        J_s,
        B_load,
        B_m,
        T_c,
        w_eps,
        B_aero,
        K_s,
        N,
        K_t,
        n_points=n_points,
        **kw,
    )
    i, v = cyc["current_A"], cyc["speed_rad_s"]
    n = np.atleast_1d(np.broadcast_to(np.asarray(N, dtype=float), np.shape(omega)))[:, None]
    volt = R * i + np.asarray(K_t, dtype=float) * n * v
    return {
        "P_el": np.mean(volt * i, axis=-1),
        "P_copper": R * np.mean(i**2, axis=-1),
        "P_load": np.mean(B_load * v**2, axis=-1),
        "P_motor_viscous": np.mean(n**2 * B_m * v**2, axis=-1),
        "P_motor_coulomb": np.mean(n * T_c * np.tanh(v / w_eps) * v, axis=-1),
        "P_aero": np.mean(B_aero * np.abs(v) ** 3, axis=-1),
        "amplitude_rad": first_harmonic(cyc["angle_rad"])[0],
    }


def voltage_amplitude(omega, amplitude, phase, current_amplitude, N, K_t, R):
    """First-harmonic amplitude of the terminal voltage ``V_m = R i + K_t N phi_dot``. [V]

    Parameters
    ----------
    omega, amplitude : array_like
        Drive angular frequency [rad/s] and stroke amplitude [rad].
    phase : array_like
        Lag of the stroke behind the current. [rad]
    current_amplitude : array_like
        Current amplitude. [A]
    N, K_t, R : array_like
        Gear ratio [-], torque constant [N m/A], resistance [ohm].

    Returns
    -------
    numpy.ndarray
        ``|R I + K_t N omega Phi exp(j(pi/2 - psi))|``: the speed leads the stroke by 90 deg. [V]
    """
    emf = (
        np.asarray(K_t, dtype=float)
        * np.asarray(N, dtype=float)
        * np.asarray(omega, dtype=float)
        * np.asarray(amplitude, dtype=float)
    )
    return np.abs(
        np.asarray(R, dtype=float) * np.asarray(current_amplitude, dtype=float)
        + emf * np.exp(1j * (np.pi / 2 - np.asarray(phase, dtype=float)))
    )


def harmonic_response_multi(
    omega,
    current_amplitude,
    J_s,
    B_load,
    B_m,
    T_c,
    w_eps,
    B_aero,
    K_s,
    N,
    K_t,
    *,
    harmonics=(1, 3, 5, 7, 9, 11, 13, 15),
    n_samples=512,
    max_iter=30,
    tol=1e-10,
):
    """Steady first-harmonic amplitude and lag by a balance of several odd harmonics.

    Parameters
    ----------
    omega, current_amplitude, J_s, B_load, B_m, T_c, w_eps, B_aero, K_s, N, K_t : array_like
        As in :func:`harmonic_response`. [SI]
    harmonics : tuple of int, optional
        Odd harmonics kept in the stroke (the damping torques are odd in the speed). [-]
    n_samples : int, optional
        Time samples per cycle of the alternating frequency-time evaluation of the damping
        torque (they resolve the turn-over of the smoothed sign, width ``w_eps/V`` in phase). [-]
    max_iter : int, optional
        Newton iterations. [-]
    tol : float, optional
        Relative size of the last Newton step at which a point is converged. [-]

    Returns
    -------
    amplitude_rad, phase_rad : numpy.ndarray
        First harmonic of the stroke ``Phi sin(omega t - psi)``. [rad]

    Notes
    -----
    The stroke is ``sum_h a_h sin(h tau) + b_h cos(h tau)`` (``tau = omega t``); the damping torque
    of that motion is sampled in ``tau`` and projected back on the same harmonics, and the balance
    ``(K_s - J_s (h omega)**2) [a_h, b_h] + [s_h, c_h] = [F delta_h1, 0]`` is solved for all points
    at once by Newton's method with a forward-difference Jacobian, started from the
    first-harmonic solution of :func:`harmonic_response`. With the default eight harmonics it
    stays within 0.6 % in amplitude and 0.3 deg in phase of time integration over a 16-26 Hz wing
    sweep at a Coulomb torque of half the drive torque (first harmonic alone: 6.5 %, 2.7 deg),
    about 50 times faster than the integration and about 50 times slower than the first-harmonic
    balance (benchmarks/bench_driveline_motor.py; tests/test_models_driveline_motor.py).
    """
    w, I_a, J, Bl, Bm, Tc, eps, Ba, K, n, kt = (
        np.atleast_1d(a).astype(float)
        for a in np.broadcast_arrays(
            *(
                np.asarray(x, dtype=float)
                for x in (
                    omega,
                    current_amplitude,
                    J_s,
                    B_load,
                    B_m,
                    T_c,
                    w_eps,
                    B_aero,
                    K_s,
                    N,
                    K_t,
                )
            )
        )
    )
    amp1, lag1 = harmonic_response(w, I_a, J, Bl, Bm, Tc, eps, Ba, K, n, kt)
    finite = np.isfinite(amp1) & (amp1 > 0)
    amp1 = np.where(finite, amp1, 0.0)
    h = np.asarray(harmonics, dtype=float)
    H = h.size
    tau = 2 * np.pi * np.arange(n_samples) / n_samples
    S, C = np.sin(np.outer(h, tau)), np.cos(np.outer(h, tau))  # (H, M)
    F = n * kt * I_a
    stiff = K[:, None] - J[:, None] * (h[None, :] * w[:, None]) ** 2  # (P, H)
    scale = np.maximum(amp1, 1e-12)

    hC, hS = h[:, None] * C, h[:, None] * S
    Bv = (Bl + n**2 * Bm)[:, None]

    def residual_and_jacobian(z):  # z: (P, 2H) = [a_1..a_H, b_1..b_H]
        a, b = z[:, :H], z[:, H:]
        v = w[:, None] * (a @ hC - b @ hS)  # speed samples (P, M)
        x = v / eps[:, None]
        tq = Bv * v + (n * Tc)[:, None] * np.tanh(x) + Ba[:, None] * np.abs(v) * v
        g = (
            Bv
            + (n * Tc / eps)[:, None] / np.cosh(np.minimum(np.abs(x), 350.0)) ** 2
            + 2.0 * Ba[:, None] * np.abs(v)
        ) * w[:, None]  # d tq / d(v/omega)
        s_h, c_h = 2.0 / n_samples * tq @ S.T, 2.0 / n_samples * tq @ C.T
        r_a = stiff * a + s_h
        r_a[:, 0] -= F
        r = np.concatenate([r_a, stiff * b + c_h], axis=1)
        proj = np.concatenate([S, C])  # (2H, M)
        dv = np.concatenate([hC, -hS])  # (2H, M): dv/dz / omega
        jac = 2.0 / n_samples * np.einsum("pm,im,km->pik", g, proj, dv)
        jac[:, np.arange(2 * H), np.arange(2 * H)] += np.concatenate([stiff, stiff], axis=1)
        return r, jac

    z = np.zeros((w.size, 2 * H))
    z[:, 0], z[:, H] = amp1 * np.cos(lag1), -amp1 * np.sin(lag1)
    for _ in range(max_iter):
        r, jac = residual_and_jacobian(z)
        step = np.linalg.solve(jac, -r[:, :, None])[:, :, 0]
        z = z + np.where(finite[:, None], step, 0.0)
        if np.all(np.max(np.abs(step), axis=1) <= tol * scale):
            break
    a1, b1 = z[:, 0], z[:, H]
    return np.where(finite, np.hypot(a1, b1), amp1), np.where(finite, np.arctan2(-b1, a1), lag1)
