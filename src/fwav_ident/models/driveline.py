"""Drive line of a resonant flapping-wing nano air vehicle, form ``quadratic-damping``.

A current-driven DC motor turns the wing (or an inertia beam) through a gear of ratio ``N``
against a torsion spring ``K_s``. The stroke angle ``phi`` at the load obeys ([ISMA2018, eqs. 1–2],
docs/model-forms.md section 4, air density restored in the aerodynamic damping, docs/equations.md section 4.2)::

    J_s*phi_ddot + B_l*phi_dot + B_aero*|phi_dot|*phi_dot + K_s*phi = N*K_t*i
    V_m = R*i + K_t*N*phi_dot

Every function here is pure and vectorised (numpy broadcasting), in SI units, with keyword
parameters named as in docs/model-forms.md. Frequencies named ``omega`` are angular [rad/s]; functions
that return a frequency in hertz say so in their name or docstring.

References
----------
[ISMA2018] (ISMA2018/USD2018 drive-line paper), eqs. (1)–(2), sections 2.2 and 3.2;
``docs/equations.md`` sections 4.1–4.5; docs/model-forms.md section 4.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from scipy.integrate import solve_ivp

#: First-harmonic gain of ``|x|x`` for ``x = X cos``: ``8/(3 pi)`` (describing function).
HB_QUADRATIC_GAIN = 8.0 / (3.0 * np.pi)
#: Cycle mean of ``|cos|**3``: ``4/(3 pi)``.
MEAN_ABS_COS_CUBED = 4.0 / (3.0 * np.pi)


def aero_damping(rho, R_w, c_mean, r3_hat, C_D, n_wings=1):
    """Quadratic aerodynamic damping coefficient of the flapping wings.

    Parameters
    ----------
    rho : array_like
        Air density. [kg/m^3]
    R_w : array_like
        Wing length (leading-edge length, root to tip). [m]
    c_mean : array_like
        Mean chord. [m]
    r3_hat : array_like
        Non-dimensional radius of the third moment of wing area. [-]
    C_D : array_like
        Mean drag coefficient at the mean inclination. [-]
    n_wings : array_like, optional
        Wings carried by the drive line. [-]

    Returns
    -------
    numpy.ndarray
        ``B_aero`` such that the aerodynamic torque is ``B_aero*|phi_dot|*phi_dot``. [kg m^2]

    Notes
    -----
    Blade-element, quasi-steady drag ``dD = 0.5*rho*C_D*(r*phi_dot)**2*c(r)*dr`` integrated as a
    torque: ``B_aero = n_wings*0.5*rho*R_w**4*c_mean*r3_hat**3*C_D``. [ISMA2018] prints the formula
    without ``rho``, which is dimensionally wrong (m^5 instead of kg m^2); docs/equations.md section 4.2 restores
    it. Valid while the stroke dominates (pitch dynamics negligible) and the flow is quasi-steady.

    References
    ----------
    [ISMA2018, sec. 2.2.1]; docs/equations.md section 4.2; docs/model-forms.md section 4.
    """
    return (np.asarray(n_wings, dtype=float) * 0.5 * np.asarray(rho, dtype=float)
            * np.asarray(R_w, dtype=float) ** 4 * np.asarray(c_mean, dtype=float)
            * np.asarray(r3_hat, dtype=float) ** 3 * np.asarray(C_D, dtype=float))


def natural_frequency(K_s, J_s):
    """Undamped natural frequency of the drive line, in hertz.

    Parameters
    ----------
    K_s : array_like
        Spring stiffness at the load. [N m/rad]
    J_s : array_like
        Total inertia seen at the load. [kg m^2]

    Returns
    -------
    numpy.ndarray
        ``f0 = sqrt(K_s/J_s)/(2 pi)``. [Hz]

    Notes
    -----
    [ISMA2018, sec. 3.2.1] words it as "the ratio of total inertia over spring stiffness"; the
    formula above is the meaning (docs/equations.md section 4.3).
    """
    return np.sqrt(np.asarray(K_s, dtype=float) / np.asarray(J_s, dtype=float)) / (2.0 * np.pi)


def equivalent_damping(omega, amplitude, B_l, B_aero):
    """Equivalent viscous damping of the first harmonic (describing function).

    Parameters
    ----------
    omega : array_like
        Drive angular frequency. [rad/s]
    amplitude : array_like
        Stroke amplitude ``Phi``. [rad]
    B_l : array_like
        Linear damping. [N m s/rad]
    B_aero : array_like
        Quadratic aerodynamic damping. [kg m^2]

    Returns
    -------
    numpy.ndarray
        ``B_eq = B_l + 8/(3 pi)*B_aero*omega*Phi``. [N m s/rad]
    """
    return np.asarray(B_l, dtype=float) + HB_QUADRATIC_GAIN * np.asarray(B_aero, dtype=float) * (
        np.asarray(omega, dtype=float) * np.asarray(amplitude, dtype=float))


def damping_ratio(B_eq, K_s, J_s):
    """Damping ratio ``zeta = B_eq/(2 sqrt(K_s J_s))``.

    Parameters
    ----------
    B_eq : array_like
        (Equivalent) viscous damping. [N m s/rad]
    K_s : array_like
        Spring stiffness. [N m/rad]
    J_s : array_like
        Total inertia at the load. [kg m^2]

    Returns
    -------
    numpy.ndarray
        Damping ratio. [-]
    """
    return np.asarray(B_eq, dtype=float) / (2.0 * np.sqrt(np.asarray(K_s, dtype=float)
                                                          * np.asarray(J_s, dtype=float)))


def peak_frequency_linear(K_s, J_s, B_eq):
    """Displacement-peak frequency of a linear oscillator under constant-amplitude forcing, in Hz.

    Parameters
    ----------
    K_s : array_like
        Spring stiffness. [N m/rad]
    J_s : array_like
        Total inertia. [kg m^2]
    B_eq : array_like
        Viscous damping (use the equivalent damping at the peak for a wing). [N m s/rad]

    Returns
    -------
    numpy.ndarray
        ``f_peak = f0*sqrt(1 - 2 zeta**2)``; NaN when ``zeta >= 1/sqrt(2)`` (no peak). [Hz]

    Notes
    -----
    The peak lies **below** f0 for any damping (docs/equations.md section 4.3), which is what [ISMA2018] section
    3.2.1 states; its sections 3.1.2–3.1.3 say "above", which eq. (1) cannot produce.
    """
    zeta = damping_ratio(B_eq, K_s, J_s)
    arg = 1.0 - 2.0 * zeta**2
    with np.errstate(invalid="ignore"):
        return np.where(arg > 0, natural_frequency(K_s, J_s) * np.sqrt(np.where(arg > 0, arg, 1.0)),
                        np.nan)


def harmonic_response(omega, current_amplitude, J_s, B_l, B_aero, K_s, N, K_t):
    """Steady stroke amplitude and phase lag under a sinusoidal current, by harmonic balance.

    Parameters
    ----------
    omega : array_like
        Drive angular frequency. [rad/s]
    current_amplitude : array_like
        Amplitude ``I`` of the motor current ``i = I sin(omega t)``. [A]
    J_s : array_like
        Total inertia at the load. [kg m^2]
    B_l : array_like
        Linear damping. [N m s/rad]
    B_aero : array_like
        Quadratic aerodynamic damping (0 for an inertia beam). [kg m^2]
    K_s : array_like
        Spring stiffness. [N m/rad]
    N : array_like
        Gear ratio, motor : load speed. [-]
    K_t : array_like
        Motor torque constant. [N m/A]

    Returns
    -------
    amplitude_rad : numpy.ndarray
        ``Phi`` of ``phi = Phi sin(omega t - psi)``. [rad]
    phase_rad : numpy.ndarray
        Phase lag ``psi`` of the stroke behind the current, in ``[0, pi]``. [rad]

    Notes
    -----
    The first harmonic of ``|phi_dot| phi_dot`` gives ``B_eq = B_l + 8/(3 pi) B_aero omega Phi``,
    and ``Phi**2 [(K_s - J_s omega**2)**2 + (omega B_eq)**2] = (N K_t I)**2`` is a quartic in
    ``Phi`` whose coefficients are all non-negative; it has exactly one positive root. It is
    solved here for all points at once by Newton's method started from an upper bound of the
    root: the polynomial is increasing and convex on ``Phi > 0``, so the iterates decrease
    monotonically to the root (no bracketing or per-point root finder needed). Exact for
    ``B_aero = 0``; for a wing the neglected higher harmonics change the amplitude by well under
    1 % in the 16–26 Hz range (tests/test_models_driveline.py compares with ``solve_ivp``).
    An undamped system driven exactly at resonance returns ``inf``.

    References
    ----------
    docs/equations.md section 4.3 (describing-function solution); [ISMA2018, sec. 2.2.1] (sinusoidal stroke).
    """
    w, I_a, J, Bl, Ba, K, n, kt = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (
        omega, current_amplitude, J_s, B_l, B_aero, K_s, N, K_t)))
    F2 = (n * kt * I_a) ** 2
    D = K - J * w**2
    a4 = (HB_QUADRATIC_GAIN * Ba * w**2) ** 2
    a3 = 2.0 * Bl * HB_QUADRATIC_GAIN * Ba * w**3
    a2 = D**2 + (w * Bl) ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        bounds = np.stack([np.sqrt(F2 / a2), (F2 / a3) ** (1.0 / 3.0), (F2 / a4) ** 0.25])
    bounds = np.where(np.isfinite(bounds) & (bounds >= 0), bounds, np.inf)
    x = np.min(bounds, axis=0)
    finite = np.isfinite(x) & (x > 0)
    xf = np.where(finite, x, 1.0)
    for _ in range(200):
        g = ((a4 * xf + a3) * xf + a2) * xf**2 - F2
        dg = ((4.0 * a4 * xf + 3.0 * a3) * xf + 2.0 * a2) * xf
        with np.errstate(divide="ignore", invalid="ignore"):
            step = np.where(finite & (dg > 0), g / dg, 0.0)
        xf = xf - step
        if np.all(np.abs(step) <= 1e-14 * np.abs(xf)):
            break
    amplitude = np.where(finite, xf, np.where(F2 == 0, 0.0, np.inf))
    b_eq = np.where(np.isfinite(amplitude),
                    equivalent_damping(w, np.where(np.isfinite(amplitude), amplitude, 0.0), Bl, Ba),
                    Bl)
    phase = np.arctan2(w * b_eq, D)
    return amplitude, phase


def current_for_amplitude(omega, amplitude, J_s, B_l, B_aero, K_s, N, K_t):
    """Current amplitude that holds a given stroke amplitude (inverse harmonic balance).

    Parameters
    ----------
    omega : array_like
        Drive angular frequency. [rad/s]
    amplitude : array_like
        Stroke amplitude ``Phi``. [rad]
    J_s, B_l, B_aero, K_s, N, K_t : array_like
        Drive-line parameters as in :func:`harmonic_response`. [SI]

    Returns
    -------
    numpy.ndarray
        ``I = Phi sqrt((K_s - J_s omega**2)**2 + (omega B_eq)**2)/(N K_t)``. [A]

    Notes
    -----
    Closed form: the amplitude equation of harmonic balance is explicit in ``I``. Used for curves
    of constant wing-velocity amplitude ([ISMA2018, Figs. 10–11, 13–14]).
    """
    w = np.asarray(omega, dtype=float)
    phi = np.asarray(amplitude, dtype=float)
    D = np.asarray(K_s, dtype=float) - np.asarray(J_s, dtype=float) * w**2
    b_eq = equivalent_damping(w, phi, B_l, B_aero)
    return phi * np.hypot(D, w * b_eq) / (np.asarray(N, dtype=float) * np.asarray(K_t, dtype=float))


def cycle_powers(omega, amplitude, current_amplitude, B_l, B_aero, R):
    """Cycle-averaged powers of the steady sinusoidal motion (harmonic balance).

    Parameters
    ----------
    omega : array_like
        Drive angular frequency. [rad/s]
    amplitude : array_like
        Stroke amplitude. [rad]
    current_amplitude : array_like
        Motor current amplitude. [A]
    B_l : array_like
        Linear damping. [N m s/rad]
    B_aero : array_like
        Quadratic aerodynamic damping. [kg m^2]
    R : array_like
        Motor terminal resistance. [ohm]

    Returns
    -------
    dict of numpy.ndarray
        ``P_aero`` (aerodynamic), ``P_friction`` (linear damping), ``P_mech`` (their sum),
        ``P_copper`` (``R <i**2>``), ``P_el`` (``<V_m i>``) [W] and ``efficiency``
        (``P_aero/P_el``) [-].

    Notes
    -----
    With ``K_e = K_t`` (SI) the back-EMF power equals the mechanical input power, and spring and
    inertia store energy without dissipating it, so ``<V_m i> = R I**2/2 + P_mech``
    (docs/equations.md section 4.3). ``P_aero = 4/(3 pi) B_aero omega**3 Phi**3`` uses ``<|cos|**3> = 4/(3 pi)``.
    Efficiency follows [ISMA2018, sec. 3.2.2] (useful power = aerodynamic torque times wing speed).
    """
    w = np.asarray(omega, dtype=float)
    v = w * np.asarray(amplitude, dtype=float)
    p_aero = MEAN_ABS_COS_CUBED * np.asarray(B_aero, dtype=float) * v**3
    p_fric = 0.5 * np.asarray(B_l, dtype=float) * v**2
    p_cu = 0.5 * np.asarray(R, dtype=float) * np.asarray(current_amplitude, dtype=float) ** 2
    p_el = p_cu + p_fric + p_aero
    with np.errstate(divide="ignore", invalid="ignore"):
        eff = np.where(p_el > 0, p_aero / np.where(p_el > 0, p_el, 1.0), 0.0)
    return {"P_aero": p_aero, "P_friction": p_fric, "P_mech": p_fric + p_aero,
            "P_copper": p_cu, "P_el": p_el, "efficiency": eff}


def _current_function(current) -> Callable[[float], float]:
    if callable(current):
        return current
    t_i, i_i = (np.asarray(a, dtype=float) for a in current)
    return lambda t: np.interp(t, t_i, i_i)


def simulate(t_eval, current, J_s, B_l, B_aero, K_s, N, K_t, R=None, *, phi0=0.0, phi_dot0=0.0,
             rtol=1e-9, atol=1e-12, method="DOP853", max_step=np.inf):
    """Integrate the drive-line equation of motion in time (``scipy.integrate.solve_ivp``).

    Parameters
    ----------
    t_eval : array_like
        Increasing output times; the integration runs from ``t_eval[0]`` to ``t_eval[-1]``. [s]
    current : callable or (array_like, array_like)
        Motor current ``i(t)`` [A], as a function of time or as samples ``(t, i)`` (linearly
        interpolated).
    J_s, B_l, B_aero, K_s, N, K_t : float
        Drive-line parameters (docs/model-forms.md section 4). [SI]
    R : float, optional
        Terminal resistance; when given, the terminal voltage is returned too. [ohm]
    phi0, phi_dot0 : float, optional
        Initial angle [rad] and angular speed [rad/s].
    rtol, atol, method, max_step :
        Passed to ``solve_ivp``.

    Returns
    -------
    dict of numpy.ndarray
        ``time_s``, ``angle_rad``, ``speed_rad_s``, ``acceleration_rad_s2``, ``current_A`` and,
        with ``R``, ``voltage_V`` (``R i + K_t N phi_dot``).

    Notes
    -----
    The equation is current-driven ([ISMA2018, eq. 1]): the back-EMF does not act on the motion.
    The quadratic damping has a continuous first derivative, so an explicit high-order method
    with tight tolerances is accurate. Discontinuous currents (a stepped sweep) are best
    integrated one dwell at a time, carrying the state over (as :mod:`fwav_ident.synth.driveline`
    does).

    Raises
    ------
    RuntimeError
        If the integrator fails.
    """
    t_eval = np.asarray(t_eval, dtype=float)
    i_of_t = _current_function(current)
    gain = float(N) * float(K_t)

    def rhs(t, y):
        phi, dphi = y
        return [dphi, (gain * i_of_t(t) - B_l * dphi - B_aero * abs(dphi) * dphi - K_s * phi) / J_s]

    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), [phi0, phi_dot0], t_eval=t_eval, method=method,
                    rtol=rtol, atol=atol, max_step=max_step)
    if not sol.success:
        raise RuntimeError(f"drive-line integration failed at t = {sol.t[-1]:.6g} s: {sol.message}")
    phi, dphi = sol.y
    i = np.asarray(i_of_t(t_eval), dtype=float) * np.ones_like(t_eval)
    out = {"time_s": t_eval, "angle_rad": phi, "speed_rad_s": dphi,
           "acceleration_rad_s2": (gain * i - B_l * dphi - B_aero * np.abs(dphi) * dphi - K_s * phi) / J_s,
           "current_A": i}
    if R is not None:
        out["voltage_V"] = R * i + K_t * N * dphi
    return out


def steady_cycle(omega, current_amplitude, J_s, B_l, B_aero, K_s, N, K_t, *, n_settle=None,
                 n_points=256, rtol=1e-9, atol=1e-12):
    """One steady cycle of the time-integrated motion for many drive frequencies at once.

    Parameters
    ----------
    omega : array_like
        Drive angular frequencies, shape ``(K,)``. [rad/s]
    current_amplitude : array_like
        Current amplitudes ``I`` of ``i = I sin(omega t)``, broadcast to ``(K,)``. [A]
    J_s, B_l, B_aero, K_s, N, K_t : array_like
        Drive-line parameters, broadcast to ``(K,)``. [SI]
    n_settle : int, optional
        Cycles integrated before the recorded one. Default: enough for the start error to decay
        by 1e-4 at the smallest equivalent damping ratio, clipped to 5–80 cycles. [-]
    n_points : int, optional
        Samples of the recorded cycle (uniform in phase, end point excluded). [-]

    Returns
    -------
    dict of numpy.ndarray
        Shape ``(K, n_points)``: ``time_s`` (from the start of the recorded cycle),
        ``angle_rad``, ``speed_rad_s``, ``acceleration_rad_s2``, ``current_A``.

    Notes
    -----
    All frequencies are integrated together in the phase variable ``tau = omega t`` (every
    system has period ``2 pi`` in ``tau``), in one vectorised ``solve_ivp`` call. The start is
    the harmonic-balance solution, so only its small error has to decay during the settling
    cycles (rate ``exp(-2 pi zeta)`` per cycle).
    """
    w, I_a, J, Bl, Ba, K, n, kt = (np.atleast_1d(a).astype(float) for a in np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (omega, current_amplitude, J_s, B_l, B_aero, K_s, N, K_t))))
    amp, psi = harmonic_response(w, I_a, J, Bl, Ba, K, n, kt)
    amp = np.where(np.isfinite(amp), amp, 0.0)
    F = n * kt * I_a
    inv_m = 1.0 / (J * w**2)
    if n_settle is None:
        zeta = np.min(damping_ratio(equivalent_damping(w, amp, Bl, Ba), K, J))
        n_settle = int(np.clip(np.ceil(np.log(1e4) / (2 * np.pi * max(zeta, 1e-6))), 5, 80))

    def rhs(tau, y):
        phi, dphi = y[: w.size], y[w.size:]
        ddphi = (F * np.sin(tau) - K * phi - Bl * w * dphi - Ba * w**2 * np.abs(dphi) * dphi) * inv_m
        return np.concatenate([dphi, ddphi])

    y0 = np.concatenate([-amp * np.sin(psi), amp * np.cos(psi)])
    tau0 = 2.0 * np.pi * n_settle
    tau_out = tau0 + 2.0 * np.pi * np.arange(n_points) / n_points
    sol = solve_ivp(rhs, (0.0, tau0 + 2.0 * np.pi), y0, t_eval=tau_out, method="DOP853",
                    rtol=rtol, atol=atol)
    if not sol.success:
        raise RuntimeError(f"steady-cycle integration failed: {sol.message}")
    phi, dphi_tau = sol.y[: w.size], sol.y[w.size:]
    tau = tau_out[None, :] - tau0
    speed = w[:, None] * dphi_tau
    i = I_a[:, None] * np.sin(tau_out)[None, :]
    acc = (n[:, None] * kt[:, None] * i - Bl[:, None] * speed - Ba[:, None] * np.abs(speed) * speed
           - K[:, None] * phi) / J[:, None]
    return {"time_s": tau / w[:, None], "angle_rad": phi, "speed_rad_s": speed,
            "acceleration_rad_s2": acc, "current_A": i}


def first_harmonic(cycle, phase_reference=None):
    """Amplitude and phase lag of the first harmonic of uniformly sampled periodic signals.

    Parameters
    ----------
    cycle : array_like
        Shape ``(..., M)``: one period sampled at ``M`` uniform phases ``2 pi k/M``.
    phase_reference : array_like, optional
        Phases of the samples [rad]; default ``2 pi k/M``.

    Returns
    -------
    amplitude : numpy.ndarray
        ``X`` of ``X sin(tau - psi)``. [unit of the signal]
    phase_rad : numpy.ndarray
        Lag ``psi`` behind ``sin(tau)``, in ``(-pi, pi]``. [rad]
    """
    x = np.asarray(cycle, dtype=float)
    m = x.shape[-1]
    tau = 2.0 * np.pi * np.arange(m) / m if phase_reference is None else np.asarray(phase_reference)
    a = 2.0 / m * np.sum(x * np.sin(tau), axis=-1)
    b = 2.0 / m * np.sum(x * np.cos(tau), axis=-1)
    return np.hypot(a, b), np.arctan2(-b, a)


def steady_response_integrated(omega, current_amplitude, J_s, B_l, B_aero, K_s, N, K_t, *,
                               n_settle=None, n_points=128, rtol=1e-8, atol=1e-12):
    """Steady first-harmonic amplitude and phase lag by time integration (cf. harmonic balance).

    Parameters
    ----------
    omega, current_amplitude, J_s, B_l, B_aero, K_s, N, K_t : array_like
        As in :func:`harmonic_response`. [SI]
    n_settle, n_points, rtol, atol :
        As in :func:`steady_cycle`.

    Returns
    -------
    amplitude_rad, phase_rad : numpy.ndarray
        First harmonic of the integrated steady stroke. [rad]

    Notes
    -----
    The slow reference for :func:`harmonic_response`: the time-integration fit option and the
    agreement test use it.
    """
    cyc = steady_cycle(omega, current_amplitude, J_s, B_l, B_aero, K_s, N, K_t, n_settle=n_settle,
                       n_points=n_points, rtol=rtol, atol=atol)
    return first_harmonic(cyc["angle_rad"])


def peak_frequency(current_amplitude, J_s, B_l, B_aero, K_s, N, K_t, *, n_grid=4001,
                   span=(0.3, 1.2)):
    """Frequency of the largest harmonic-balance amplitude under constant current, in hertz.

    Parameters
    ----------
    current_amplitude : float
        Current amplitude. [A]
    J_s, B_l, B_aero, K_s, N, K_t : float
        Drive-line parameters. [SI]
    n_grid : int, optional
        Grid points of the search. [-]
    span : (float, float), optional
        Search range as fractions of the natural frequency. [-]

    Returns
    -------
    float
        Peak frequency (parabolic refinement of the grid maximum). [Hz]; NaN if the maximum
        sits at an end of the range (no resonance peak).
    """
    f0 = float(natural_frequency(K_s, J_s))
    f = np.linspace(span[0] * f0, span[1] * f0, n_grid)
    amp, _ = harmonic_response(2 * np.pi * f, current_amplitude, J_s, B_l, B_aero, K_s, N, K_t)
    k = int(np.argmax(amp))
    if k == 0 or k == n_grid - 1 or not np.isfinite(amp[k]):
        return float("nan")
    y0, y1, y2 = amp[k - 1], amp[k], amp[k + 1]
    den = y0 - 2 * y1 + y2
    shift = 0.5 * (y0 - y2) / den if den != 0 else 0.0
    return float(f[k] + shift * (f[1] - f[0]))
