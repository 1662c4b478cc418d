"""Flapping kinematics: commanded stroke, periodic derivatives, servo tracking and Strouhal number.

Sign conventions: the flap angle ``phi`` is positive wing-up (dihedral); a positive servo
torque accelerates the wing upward.

References
----------
Seed 000, eqs. (25), (28)–(30) (S0:L77–84); equations.md sections 7 and 8.1; models.md section 5.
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
    Seed 000, eq. (25); equations.md section 7.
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


def servo_track(commanded, speed_limit, dt, n_cycles=3):
    """Velocity-saturated position servo over a periodic command (eq. 28 with K_p -> infinity).

    In each step the servo moves to the next commanded position if it can reach it at its
    present speed limit, else it moves at the limit: ``phi[k+1] = phi[k] + clip(phi_c[k+1] -
    phi[k], -w_max[k] dt, +w_max[k] dt)``. This is the discrete-time limit ``K_p dt = 1`` of
    ``phi_dot = sat(K_p (phi_c - phi), +-w_max)``.

    Parameters
    ----------
    commanded : array_like, shape (n,)
        Commanded angle over one period. [rad]
    speed_limit : array_like, shape (n,)
        Speed limit ``w_max[k] >= 0`` during step ``k -> k+1``. [rad/s]
    dt : float
        Step. [s]
    n_cycles : int
        Periods marched from ``phi = phi_c[0]``; the last one is returned (the tracker forgets
        its start within one period whenever it catches the command once per cycle).

    Returns
    -------
    phi : numpy.ndarray, shape (n,)
        Achieved angle over the last period. [rad]
    step_speed : numpy.ndarray, shape (n,)
        ``(phi[k+1] - phi[k]) / dt`` (periodic wrap for the last step). [rad/s]

    References
    ----------
    Seed 000, eq. (28) (S0:L79–80); equations.md section 7.
    """
    cmd = np.asarray(commanded, dtype=float)
    lim = np.asarray(speed_limit, dtype=float) * dt
    n = cmd.size
    nxt = np.roll(cmd, -1).tolist()
    lim_l = lim.tolist()
    phi = np.empty(n)
    p = float(cmd[0])
    for _ in range(n_cycles):
        for k in range(n):
            phi[k] = p
            step = nxt[k] - p
            lk = lim_l[k]
            if step > lk:
                step = lk
            elif step < -lk:
                step = -lk
            p += step
    step_speed = (np.roll(phi, -1) - phi) / dt
    step_speed[-1] = (p - phi[-1]) / dt
    return phi, step_speed


def crank_rocker_track(frequency, amplitude, mean_angle, speed_limit_fn, n_steps, n_cycles=3):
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
    n_cycles : int
        Unused (kept for symmetry with :func:`servo_track`); the crank phase is not stateful.

    Returns
    -------
    psi : numpy.ndarray
        Crank phase at the nominal time steps until one revolution is complete. [rad]
    dt_cycle : float
        Achieved period. [s]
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
        Half-amplitude ``Phi`` (use the *achieved* one, models.md section 5). [rad]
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
    Seed 000, eq. (30); equations.md 8.1; models.md section 5.
    """
    excursion = 2.0 * semispan * np.cos(mean_angle) * np.sin(amplitude)
    if airspeed <= 0:
        return float("nan")
    return float(frequency * excursion / airspeed)
