"""Flapping kinematics: commanded stroke, periodic derivatives, servo tracking and Strouhal number.

Sign conventions: the flap angle ``phi`` is positive wing-up (dihedral); a positive servo
torque accelerates the wing upward.

References
----------
[Roberts2019, eq. 25], (28)–(30) [Roberts2019, sec. Aeroelastic model]; docs/equations.md sections
7 and 8.1; docs/model-forms.md section 5.
"""

from __future__ import annotations

import numpy as np


def commanded_angle(t, frequency, amplitude, mean_angle=0.0):
    """Commanded sinusoidal flap angle ``phi_c = phi_mean + Phi sin(2 pi f t)`` (eq. 25).

    Parameters
    ----------
    t : array_like
        Time. [s]
    frequency : float
        Flapping frequency ``f``. [Hz]
    amplitude : float
        Commanded half-amplitude ``Phi``. [rad]
    mean_angle : float
        Mean flap angle ``phi_mean``. [rad]

    Returns
    -------
    numpy.ndarray
        Commanded flap angle. [rad]

    References
    ----------
    [Roberts2019, eq. 25]; docs/equations.md section 7.
    """
    return mean_angle + amplitude * np.sin(2.0 * np.pi * frequency * np.asarray(t, dtype=float))


def periodic_derivative(values, dt, axis=0):
    """Second-order central difference of a periodic sampled signal.

    Parameters
    ----------
    values : array_like
        Samples over exactly one period (the last sample is *not* a repeat of the first).
    dt : float
        Sample spacing. [s]
    axis : int
        Time axis.

    Returns
    -------
    numpy.ndarray
        Time derivative, same shape. [unit of ``values`` per s]
    """
    v = np.asarray(values, dtype=float)
    return (np.roll(v, -1, axis=axis) - np.roll(v, 1, axis=axis)) / (2.0 * dt)


def periodic_second_derivative(values, dt, axis=0):
    """Compact second difference ``(v[k+1] - 2 v[k] + v[k-1]) / dt^2`` of a periodic signal.

    This is the acceleration that the servo march of :func:`servo_track` realises, so the
    torque recomputed from the achieved stroke matches the torque the servo applied.

    Parameters
    ----------
    values : array_like
        Samples over one period.
    dt : float
        Sample spacing. [s]
    axis : int
        Time axis.

    Returns
    -------
    numpy.ndarray
        Second time derivative. [unit of ``values`` per s^2]
    """
    v = np.asarray(values, dtype=float)
    return (np.roll(v, -1, axis=axis) - 2.0 * v + np.roll(v, 1, axis=axis)) / dt**2


def servo_track(commanded, commanded_dot, commanded_ddot, load_torque, *, inertia,
                stall_torque, free_speed, dt, damping=0.0, reference_rate=None,
                stroke_limit=np.inf, start=None, loop_bandwidth=None, n_cycles=3):
    """Torque-limited position servo following a periodic command (eqs. 27–28).

    The wing obeys ``J phi_ddot = tau_m - tau_load`` with the servo torque
    ``tau_m = clip(tau_demand, -tau_avail, +tau_avail)``. The demand is computed-torque
    tracking, ``J (phi_c_ddot + 2 w (phi_c_dot - phi_dot) + w^2 (phi_c - phi)) + tau_load``,
    with discrete reference rates, so an unsaturated servo follows the sampled command exactly
    (the "large K_p" limit); the available
    torque is the bandwidth line ``tau_s (1 - |phi_dot|/omega_0)`` while driving
    (``tau_demand phi_dot >= 0``) and ``tau_s`` while braking. A saturated servo therefore
    moves more slowly than commanded and the amplitude falls, as in eq. (28), but with a finite
    acceleration (no torque spikes at the onset of saturation).

    Parameters
    ----------
    commanded, commanded_dot, commanded_ddot : array_like, shape (n,)
        Commanded angle and its rates over one period. [rad], [rad/s], [rad/s^2]
    load_torque : array_like, shape (n,)
        Torque the servo must supply besides ``J phi_ddot`` (aero hinge moment, elastic
        inertia), from the previous iterate. [N m]
    inertia : float
        Effective inertia ``J`` about the hinge (wing + hub + apparent mass). [kg m^2]
    damping : float
        Linearised aerodynamic damping ``B`` about the hinge: the load is taken as
        ``load_torque + B (phi_dot - reference_rate)``, so a saturated wing cannot run away from
        the previous iterate's load. [N m s]
    reference_rate : array_like, shape (n,), optional
        Rate at which ``load_torque`` was evaluated (default: the command). [rad/s]
    stall_torque, free_speed : float
        ``tau_s(V)`` and ``omega_0(V)`` at the present voltage. [N m], [rad/s]
    dt : float
        Step. [s]
    stroke_limit : float
        Mechanical end stops ``|phi| <= stroke_limit``: the wing stops there (a servo that
        cannot hold the wing against its mean aerodynamic moment ends on a stop). [rad]
    start : tuple of float, optional
        ``(phi, phi_dot)`` at ``t = 0`` to start from (default: the command); warm-starting
        from the previous iterate lets saturated transients die out across iterations.
    loop_bandwidth : float, optional
        Tracking bandwidth ``w``; default ``0.4/dt`` (stable for the semi-implicit Euler step).
        [rad/s]
    n_cycles : int
        Periods marched from the commanded state; the last is returned.

    Returns
    -------
    phi, phi_dot : numpy.ndarray, shape (n,)
        Achieved angle and rate (backward difference, ``(phi[k] - phi[k-1])/dt``) over the last
        period. [rad], [rad/s]
    servo_torque, available : numpy.ndarray, shape (n,)
        Servo torque applied and the torque available at that speed. [N m]

    References
    ----------
    [Roberts2019, eq. 1], (27), (28) [Roberts2019, sec. Aeroelastic model]; docs/equations.md
    section 7.
    """
    cmd_arr = np.asarray(commanded, dtype=float)
    # discrete reference rates: the semi-implicit Euler step reproduces the command exactly
    vd_arr = (cmd_arr - np.roll(cmd_arr, 1)) / dt
    ad_arr = (np.roll(vd_arr, -1) - vd_arr) / dt
    cmd, vd, ad = cmd_arr.tolist(), vd_arr.tolist(), ad_arr.tolist()
    load = np.asarray(load_torque, dtype=float).tolist()
    ref = (np.asarray(commanded_dot if reference_rate is None else reference_rate, dtype=float)
           .tolist())
    B = float(damping)
    n = len(cmd)
    w = 0.4 / dt if loop_bandwidth is None else float(loop_bandwidth)
    J, ts, w0 = float(inertia), float(stall_torque), float(free_speed)
    out = np.empty((4, n))
    p, v = (cmd[0], vd[0]) if start is None else (float(start[0]), float(start[1]))
    for _ in range(n_cycles):
        for k in range(n):
            a_des = ad[k] + 2 * w * (vd[k] - v) + w * w * (cmd[k] - p)
            v_des = v + dt * a_des
            demand = J * a_des + load[k] + B * (v_des - ref[k])
            if demand * v >= 0.0:
                avail = ts * max(0.0, 1.0 - abs(v) / w0) if w0 > 0 else 0.0
            else:
                avail = ts
            avail = max(avail, 0.0)
            tau = min(max(demand, -avail), avail)
            out[0, k], out[1, k], out[2, k], out[3, k] = p, v, tau, avail
            # semi-implicit in the damping term: stable for any B dt / J
            v = (v + dt * (tau - load[k] + B * ref[k]) / J) / (1.0 + dt * B / J)
            p = p + dt * v
            if abs(p) > stroke_limit:
                p, v = float(np.copysign(stroke_limit, p)), 0.0
    return out[0], out[1], out[2], out[3]


def crank_rocker_track(frequency, amplitude, mean_angle, speed_limit_fn, n_steps):
    """Crank-rocker drive: shrink the phase step instead of the amplitude (eq. 29).

    ``d psi_k = min(2 pi f dt, w_max,k dt / |d phi/d psi|_k)`` with ``phi(psi) = phi_mean +
    Phi sin(psi)``. The amplitude is kept; the effective frequency falls.

    Parameters
    ----------
    frequency : float
        Nominal crank frequency. [Hz]
    amplitude, mean_angle : float
        Rocker half-amplitude and mean angle. [rad]
    speed_limit_fn : callable
        ``speed_limit_fn(psi) -> w_max`` [rad/s] at crank phase ``psi`` (interpolated from the
        previous iterate's torque).
    n_steps : int
        Steps of the nominal period.

    Returns
    -------
    psi : numpy.ndarray
        Crank phase at the nominal time steps until one revolution is complete. [rad]
    dt_cycle : float
        Achieved period. [s]

    Notes
    -----
    A crank that cannot turn (zero speed limit) is floored at 1e-3 of the nominal phase step,
    so the period stays finite (the cycle is then reported infeasible by its caller's checks).

    References
    ----------
    [Roberts2019, eq. 29; sec. Aeroelastic model]; docs/equations.md section 7.
    """
    dt = 1.0 / (frequency * n_steps)
    dpsi_nom = 2.0 * np.pi / n_steps
    psi_list = [0.0]
    t = 0.0
    psi = 0.0
    while psi < 2.0 * np.pi - 1e-12:
        slope = abs(amplitude * np.cos(psi)) + 1e-12
        dpsi = min(dpsi_nom, float(speed_limit_fn(psi)) * dt / slope)
        dpsi = max(dpsi, dpsi_nom * 1e-3)
        psi = min(psi + dpsi, 2.0 * np.pi)
        t += dt
        psi_list.append(psi)
    return np.asarray(psi_list[:-1]), t


def strouhal_number(frequency, semispan, amplitude, mean_angle, airspeed):
    """Strouhal number from the flap half-amplitude, ``St = f A / U`` (eq. 30).

    ``A = 2 R cos(phi_mean) sin(Phi)`` is the peak-to-peak vertical tip excursion.

    Parameters
    ----------
    frequency : float
        Flapping frequency. [Hz]
    semispan : float
        ``R``. [m]
    amplitude : float
        Half-amplitude ``Phi`` (use the *achieved* one, docs/model-forms.md section 5). [rad]
    mean_angle : float
        ``phi_mean``. [rad]
    airspeed : float
        ``U``; ``nan`` is returned for ``U <= 0``. [m/s]

    Returns
    -------
    float
        Strouhal number. [-]

    References
    ----------
    [Roberts2019, eq. 30]; docs/equations.md section 8.1; docs/model-forms.md section 5.
    """
    excursion = 2.0 * semispan * np.cos(mean_angle) * np.sin(amplitude)
    if airspeed <= 0:
        return float("nan")
    return float(frequency * excursion / airspeed)
