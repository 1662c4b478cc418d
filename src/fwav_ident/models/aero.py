"""Strip-theory aerodynamics of a flapping wing: DeLaurier (1993) with Goman–Khrabrov separation.

Every function is vectorised: strip quantities are arrays of shape ``(n_t, n_s)`` (cycle phase
by span station) or anything that broadcasts. SI units; angles in rad.

Sign conventions (DeLaurier's): ``h_dot`` is the plunge velocity of the strip, **positive
downward** (normal to the wing plane); ``theta`` is the strip pitch relative to the flight
velocity, positive nose-up; the normal force ``N`` is positive "up" (lift side) and the chordwise
force ``F_x`` is positive forward (thrust side). Moments are positive nose-up.

Departures from DeLaurier's attached/separated switch, all documented in docs/vehicle-model.md:

- The lift law is Goman–Khrabrov, ``C_L = 2 pi alpha_e ((1 + sqrt x)/2)^2`` (docs/model-forms.md
  section 5), with
  the separation point ``x`` from the first-order lag of eq. (13).
- ``alpha_e`` is the inflow angle ``atan2(U (alpha' + alpha0 + theta_bar), V_x)`` and the
  dynamic pressure uses ``V_e^2`` (``V_e`` the matching speed). Both equal DeLaurier's linear
  ``alpha' + alpha0 + theta_bar`` and ``U V`` to second order in the angles, but stay bounded at
  the large incidences of flapping and at ``U = 0`` (bench mode).
- Leading-edge suction is scaled by the attached fraction ``x`` (docs/equations.md section 5.4).

References
----------
DeLaurier, J. D. (1993). An aerodynamic model for flapping-wing flight. Aeronautical J. 97(964),
125–130. Goman, M. & Khrabrov, A. (1994). State-space representation of aerodynamic
characteristics of an aircraft at high angles of attack. J. Aircraft 31(5), 1109–1115.
[Roberts2019, eqs. 9–23]; docs/equations.md sections 5.1–5.5; docs/model-forms.md section 5.
"""

from __future__ import annotations

import numpy as np

#: Floor for speeds used as divisors (time constants, Reynolds number). [m/s]
_SPEED_FLOOR = 1e-3


def jones_coefficients(aspect_ratio):
    """DeLaurier's Jones-type finite-span constants ``C1, C2``.

    Parameters
    ----------
    aspect_ratio : float
        Wing aspect ratio. [-]

    Returns
    -------
    C1, C2 : float
        ``C1 = 0.5 AR/(2.32 + AR)``, ``C2 = 0.181 + 0.772/AR``. [-]

    References
    ----------
    DeLaurier (1993); docs/equations.md section 5.2.
    """
    return 0.5 * aspect_ratio / (2.32 + aspect_ratio), 0.181 + 0.772 / aspect_ratio


def lift_deficiency(chord, omega, airspeed, aspect_ratio):
    """Modified Theodorsen terms ``F'(k)`` and ``(c/2U) G'(k)/k`` in a form safe at ``U = 0``.

    Parameters
    ----------
    chord : array_like
        Strip chord. [m]
    omega : float
        Flapping angular frequency. [rad/s]
    airspeed : float
        Flight speed ``U``. [m/s]
    aspect_ratio : float
        Wing aspect ratio. [-]

    Returns
    -------
    F : numpy.ndarray
        ``F'(k) = 1 - C1 k^2/(k^2 + C2^2)``, ``k = c omega/(2U)``. [-]
    G_term : numpy.ndarray
        ``(c/(2U)) G'(k)/k = -2 C1 C2 c U/((c omega)^2 + (2 U C2)^2)``. [s]

    Notes
    -----
    Written without ``1/U`` so that ``U -> 0`` gives the ``k -> inf`` limit (``F' = 1 - C1``,
    ``G_term = 0``) and ``omega -> 0`` the steady limit.
    """
    c1, c2 = jones_coefficients(aspect_ratio)
    cw2 = (np.asarray(chord, dtype=float) * omega) ** 2
    denom = np.maximum(cw2 + (2.0 * airspeed * c2) ** 2, 1e-300)
    F = 1.0 - c1 * cw2 / denom
    G_term = -2.0 * c1 * c2 * np.asarray(chord, dtype=float) * airspeed / denom
    return F, G_term


def gk_quasi_steady(alpha, a1, alpha_star):
    """Quasi-steady separation point ``x0 = (1 - tanh(a1 (|alpha| - alpha*)))/2``.

    Parameters
    ----------
    alpha : array_like
        Effective angle of attack (its sign is ignored: stall is symmetric). [rad]
    a1 : float
        Stall steepness. [1/rad]
    alpha_star : float
        Angle where ``x0 = 1/2``. [rad]

    Returns
    -------
    numpy.ndarray
        Separation point, 1 = attached, 0 = fully separated. [-]

    References
    ----------
    Goman & Khrabrov (1994); docs/equations.md section 5.3 eq. (13).
    """
    return 0.5 * (1.0 - np.tanh(a1 * (np.abs(alpha) - alpha_star)))


def gk_periodic(alpha_e, alpha_e_dot, speed, chord, dt, a1, alpha_star, k1, k2):
    """Periodic steady state of the Goman–Khrabrov separation-point ODE over one cycle.

    Solves ``tau1 dx/dt + x = x0(alpha_e - tau2 alpha_e_dot)`` (eq. 13) with ``tau1 = k1 c/V``,
    ``tau2 = k2 c/V`` exactly for forcing linear within each step, and closes
    the linear recurrence ``x[k+1] = a_k x[k] + b_k`` with ``x[n] = x[0]`` (no transient cycles).

    Parameters
    ----------
    alpha_e, alpha_e_dot : array_like, shape (n_t, n_s)
        Effective angle and its rate over one period. [rad], [rad/s]
    speed : array_like, shape (n_t, n_s)
        Local flow speed ``V`` for the time constants. [m/s]
    chord : array_like, shape (n_s,)
        Strip chord. [m]
    dt : float
        Time step. [s]
    a1, alpha_star : float
        Quasi-steady separation law, see :func:`gk_quasi_steady`. [1/rad], [rad]
    k1, k2 : float
        Relaxation and delay time constants in convective times ``c/V``. [-]

    Returns
    -------
    numpy.ndarray, shape (n_t, n_s)
        Separation point ``x`` in [0, 1]. [-]

    Notes
    -----
    For motions much slower than ``tau1`` the result tends to ``x0(alpha_e)`` (tested).
    """
    v = np.maximum(np.asarray(speed, dtype=float), _SPEED_FLOOR)
    c = np.asarray(chord, dtype=float)
    tau1 = k1 * c / v
    tau2 = k2 * c / v
    forcing = gk_quasi_steady(np.asarray(alpha_e) - tau2 * np.asarray(alpha_e_dot), a1, alpha_star)
    # exact step for forcing linear in time (first-order hold), step-averaged time constant
    tau_step = 0.5 * (tau1 + np.roll(tau1, -1, axis=0))
    a = np.exp(-dt / tau_step)
    f_next = np.roll(forcing, -1, axis=0)
    slope_tau = tau_step * (f_next - forcing) / dt
    b = f_next - a * forcing - (1.0 - a) * slope_tau
    n = a.shape[0]
    # x_n = A x_0 + B; periodicity x_n = x_0
    big_a = np.ones(a.shape[1:])
    big_b = np.zeros(a.shape[1:])
    for k in range(n):
        big_a = a[k] * big_a
        big_b = a[k] * big_b + b[k]
    x = np.empty_like(a)
    xk = big_b / np.maximum(1.0 - big_a, 1e-300)
    for k in range(n):
        x[k] = xk
        xk = a[k] * xk + b[k]
    return np.clip(x, 0.0, 1.0)


def skin_friction_coefficient(reynolds):
    """Turbulent flat-plate friction ``(C_d)_f = 0.89/(log10 Re)^2.58`` (DeLaurier).

    Parameters
    ----------
    reynolds : array_like
        Chord Reynolds number, floored at 1e3. [-]

    Returns
    -------
    numpy.ndarray
        Friction drag coefficient. [-]
    """
    return 0.89 / np.log10(np.maximum(reynolds, 1e3)) ** 2.58


def strip_inflow(*, h_dot, h_ddot, theta, theta_dot, theta_ddot, theta_a, chord, airspeed,
                 omega, aspect_ratio, alpha0, theta_bar, elastic_axis=0.0):
    """Relative flow at each strip from the motion (DeLaurier's kinematic terms).

    Parameters
    ----------
    h_dot, h_ddot : array_like
        Plunge velocity and acceleration of the pitch axis (the elastic axis), positive
        downward. [m/s], [m/s^2]
    theta, theta_dot, theta_ddot : array_like
        Strip pitch relative to U and its rates. [rad], [rad/s], [rad/s^2]
    theta_a : float
        Pitch of the flapping axis relative to U (body angle). [rad]
    chord : array_like
        Strip chord. [m]
    airspeed : float
        ``U``. [m/s]
    omega : float
        Flapping angular frequency (for the lift-deficiency terms). [rad/s]
    aspect_ratio : float
        Wing aspect ratio. [-]
    alpha0 : float
        Zero-lift angle of the section (positive camber gives positive alpha0 here). [rad]
    theta_bar : float
        Mean chord pitch relative to the flapping axis. [rad]
    elastic_axis : array_like, optional
        Position of the pitch axis aft of the leading edge; the pitch rate moves the 3/4-chord
        point with the lever ``0.75 c - elastic_axis`` (DeLaurier's ``0.75 c`` is the leading-edge
        case). [m]

    Returns
    -------
    dict of numpy.ndarray
        ``v_alpha`` (= U alpha, 3/4-chord normal velocity), ``v_alpha_dot``, ``v_prime``
        (= U alpha', with downwash and lift deficiency), ``v_e`` (= U alpha_e), ``V_x``
        (chordwise speed), ``alpha_e`` (inflow angle), ``V_e`` (flow speed). [m/s], [rad]

    References
    ----------
    DeLaurier (1993); docs/equations.md section 5.2.
    """
    c = np.asarray(chord, dtype=float)
    rel = theta - theta_a
    cos_r, sin_r = np.cos(rel), np.sin(rel)
    lever = 0.75 * c - np.asarray(elastic_axis, dtype=float)
    v_alpha = h_dot * cos_r + lever * theta_dot + airspeed * (theta - theta_bar)
    v_alpha_dot = (h_ddot * cos_r - h_dot * sin_r * theta_dot + lever * theta_ddot
                   + airspeed * theta_dot)
    F, G_term = lift_deficiency(c, omega, airspeed, aspect_ratio)
    fin = aspect_ratio / (2.0 + aspect_ratio)
    w0 = 2.0 * airspeed * (alpha0 + theta_bar) / (2.0 + aspect_ratio)
    v_prime = fin * (F * v_alpha + G_term * v_alpha_dot) - w0
    v_e = v_prime + airspeed * (alpha0 + theta_bar)
    V_x = airspeed * np.cos(theta) - h_dot * sin_r
    V_xp = np.maximum(V_x, 0.0)
    alpha_e = np.arctan2(v_e, V_xp)
    V_e = np.hypot(V_xp, v_e)
    return {"v_alpha": v_alpha, "v_alpha_dot": v_alpha_dot, "v_prime": v_prime, "v_e": v_e,
            "V_x": V_x, "alpha_e": alpha_e, "V_e": V_e}


def lift_coefficient(alpha_e, x, lift_slope=2.0 * np.pi):
    """Goman–Khrabrov / Kirchhoff lift law ``C_L = C_La alpha_e ((1 + sqrt x)/2)^2`` (eq. 9).

    Parameters
    ----------
    alpha_e : array_like
        Effective angle of attack. [rad]
    x : array_like
        Separation point in [0, 1]. [-]
    lift_slope : float
        ``C_La``; 2 pi because DeLaurier's alpha' already carries ``AR/(2+AR)``
        (docs/model-forms.md section 5).
        [1/rad]

    Returns
    -------
    numpy.ndarray
        Section lift (normal-force) coefficient. [-]
    """
    return lift_slope * alpha_e * (0.5 * (1.0 + np.sqrt(np.clip(x, 0.0, 1.0)))) ** 2


def strip_forces(flow, x, *, h_dot, theta, theta_a, theta_dot, theta_ddot, chord, airspeed, rho,
                 nu, alpha0, theta_bar, eta_s, cm_ac, elastic_axis, cp_k0=0.25, cp_k1=0.2,
                 cp_k2=0.0, lift_slope=2.0 * np.pi):
    """Sectional forces and moment per unit span from the inflow and the separation state.

    Parameters
    ----------
    flow : dict
        Output of :func:`strip_inflow`.
    x : array_like
        Separation point (from :func:`gk_periodic`). [-]
    h_dot, theta, theta_a, theta_dot, theta_ddot, chord, airspeed, alpha0, theta_bar
        As in :func:`strip_inflow`.
    rho : float
        Air density. [kg/m^3]
    nu : float
        Kinematic viscosity. [m^2/s]
    eta_s : float
        Leading-edge-suction efficiency (scaled here by ``x``). [-]
    cm_ac : float
        Section moment coefficient about the aerodynamic centre, positive nose-up. [-]
    elastic_axis : array_like
        Elastic-axis position aft of the leading edge. [m]
    cp_k0, cp_k1, cp_k2 : float
        Centre-of-pressure travel ``x_cp/c = K0 + K1 (1-x) + K2 sin(pi x^2)``. [-]
    lift_slope : float
        ``C_La``. [1/rad]

    Returns
    -------
    dict of numpy.ndarray
        Per unit span: ``N_c`` circulatory and ``N_a`` apparent-mass normal force, ``N``
        their sum, ``F_x`` chordwise force [N/m]; ``M`` pitching moment about the elastic axis
        [N m/m]; ``lift``, ``thrust`` (resolved with the strip pitch theta, eqs. 19–20) [N/m];
        ``C_L`` [-].

    Notes
    -----
    ``N_a`` acts at mid-chord, ``N_c`` at ``x_cp``; DeLaurier's ``M_ac`` and apparent-mass
    moment ``M_a`` are added as pure moments. Cross-flow drag of DeLaurier's separated branch is
    not added: the GK law carries the post-stall normal force.

    References
    ----------
    DeLaurier (1993); [Roberts2019, eqs. 9–20]; docs/equations.md sections 5.2–5.5.
    """
    c = np.asarray(chord, dtype=float)
    V_e = flow["V_e"]
    q_dyn = 0.5 * rho * V_e**2
    C_L = lift_coefficient(flow["alpha_e"], x, lift_slope)
    N_c = q_dyn * c * C_L
    N_a = 0.25 * rho * np.pi * c**2 * (flow["v_alpha_dot"] - 0.25 * c * theta_ddot)
    v_s = flow["v_prime"] + airspeed * theta_bar - 0.25 * c * theta_dot
    T_s = x * eta_s * lift_slope * 0.5 * rho * c * v_s**2
    D_cam = -2.0 * np.pi * alpha0 * 0.5 * rho * c * V_e * (flow["v_prime"] + airspeed * theta_bar)
    reynolds = np.maximum(V_e, _SPEED_FLOOR) * c / nu
    D_f = skin_friction_coefficient(reynolds) * 0.5 * rho * flow["V_x"] ** 2 * c
    F_x = T_s - D_cam - D_f
    x_cp = c * (cp_k0 + cp_k1 * (1.0 - x) + cp_k2 * np.sin(np.pi * x**2))
    M_ac = cm_ac * q_dyn * c**2
    M_a = -(rho * np.pi * c**3 * theta_dot * airspeed / 16.0
            + rho * np.pi * c**4 * theta_ddot / 128.0)
    M = N_c * (elastic_axis - x_cp) + N_a * (elastic_axis - 0.5 * c) + M_ac + M_a
    N = N_c + N_a
    cos_t, sin_t = np.cos(theta), np.sin(theta)
    return {"N_c": N_c, "N_a": N_a, "N": N, "F_x": F_x, "M": M, "C_L": C_L,
            "lift": N * cos_t + F_x * sin_t, "thrust": F_x * cos_t - N * sin_t}


def tail_forces(*, airspeed, incidence, area, rho, cd_crossflow, cf, model="crossflow"):
    """Lift and drag of the tail as an inclined flat plate (eq. 17).

    Parameters
    ----------
    airspeed : float
        ``U``. [m/s]
    incidence : float
        Tail incidence to the flow, ``alpha_body + delta_tail``. [rad]
    area : float
        Tail planform area ``S_t``. [m^2]
    rho : float
        Air density. [kg/m^3]
    cd_crossflow : float
        Flat-plate cross-flow drag coefficient ``(C_d)_cf``. [-]
    cf : float
        Friction coefficient on the wetted tail. [-]
    model : {"crossflow", "rayleigh"}
        Normal-force law: ``C_N = (C_d)_cf sin a |sin a|`` or Rayleigh's
        ``2 pi sin a/(4 + pi |sin a|)``.

    Returns
    -------
    lift, drag : float
        Tail lift (up) and drag (aft). [N]

    References
    ----------
    [Roberts2019, eq. 17; sec. Aeroelastic model]; docs/equations.md section 5.4.
    """
    s = np.sin(incidence)
    if model == "crossflow":
        c_n = cd_crossflow * s * np.abs(s)
    elif model == "rayleigh":
        c_n = 2.0 * np.pi * s / (4.0 + np.pi * np.abs(s))
    else:
        raise ValueError(f"tail model {model!r}: expected 'crossflow' or 'rayleigh'")
    q_s = 0.5 * rho * airspeed**2 * area
    return q_s * c_n * np.cos(incidence), q_s * (c_n * s + cf)
