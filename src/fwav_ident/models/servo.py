"""Servo actuator bandwidth, supply current, power and efficiency (form ``linear-bandwidth``).

The Futaba S9352HV-class servo of Roberts et al. is described by a torque–speed *bandwidth*: at
supply voltage ``V`` the servo delivers at most ``tau_s(V)`` at stall and turns at most
``omega_0(V)`` at free run, with a straight line between (docs/model-forms.md section 1, docs/equations.md sections 1.1–1.2)::

    tau_s(V)   = a0 + a1*V                                   [N m]
    omega_0(V) = b0 + b1*V                                   [rad/s]
    tau_avail  = tau_s(V) * (1 - |omega|/omega_0(V))         for |omega| <= omega_0(V), else 0
    I(tau)     = i0 + |tau|/k_tau                            [A]
    P_out = tau*omega,  P_in = V*I,  eta = P_out/P_in

The alternative form ``linear-bandwidth-i0v`` lets the no-load current depend on voltage,
``i0(V) = i0 + i0_v*(V - v_ref)`` (docs/equations.md section 1.2 shows that a constant ``i0`` cannot reproduce
both optimum-speed drifts of the paper); see :func:`no_load_current`.

All functions are pure and vectorised (numpy broadcasting); inputs and outputs are SI.

References
----------
.. [1] L. Roberts, H. A. Bruck, S. K. Gupta et al., "Modeling of flapping wing aerial vehicle
   performance: system-level simulation of Robo Raven II", Int. J. Micro Air Vehicles (2019),
   doi:10.1177/1756829318822325; [Roberts2019, eqs. 1–4], Figs. 2-3.
"""

from __future__ import annotations

import numpy as np

#: Form names of this model (the default first).
FORMS: tuple[str, ...] = ("linear-bandwidth", "linear-bandwidth-i0v")

#: Parameter name -> unit, per form (docs/model-forms.md section 1).
PARAMETER_UNITS: dict[str, dict[str, str]] = {
    "linear-bandwidth": {
        "a0": "N m", "a1": "N m/V", "b0": "rad/s", "b1": "rad/s/V", "i0": "A", "k_tau": "N m/A",
    },
    "linear-bandwidth-i0v": {
        "a0": "N m", "a1": "N m/V", "b0": "rad/s", "b1": "rad/s/V", "i0": "A", "i0_v": "A/V",
        "k_tau": "N m/A",
    },
}

#: Reference voltage of the ``linear-bandwidth-i0v`` form (nominal 2S LiPo voltage). [V]
V_REF_DEFAULT = 7.4


def stall_torque(voltage, a0, a1):
    """Stall torque at a supply voltage, ``tau_s = a0 + a1*V``.

    Parameters
    ----------
    voltage : array_like
        Servo supply voltage (battery terminal voltage). [V]
    a0 : float
        Stall-torque intercept (an extrapolation to 0 V). [N m]
    a1 : float
        Stall-torque slope with voltage. [N m/V]

    Returns
    -------
    numpy.ndarray
        Stall torque. [N m]

    Notes
    -----
    Linear in V over the tested voltage range only (a 2S LiPo discharge, about 6.0–8.4 V); the
    intercept is not a physical 0 V torque. The value is not clipped: a negative result means the
    servo cannot produce torque at that voltage and :func:`available_torque` returns 0 there.

    References
    ----------
    [Roberts2019, eq. 1]; docs/equations.md section 1.1.
    """
    return a0 + a1 * np.asarray(voltage, dtype=float)


def free_speed(voltage, b0, b1):
    """Free-run (no-load) output speed at a supply voltage, ``omega_0 = b0 + b1*V``.

    Parameters
    ----------
    voltage : array_like
        Servo supply voltage. [V]
    b0 : float
        Free-speed intercept; negative for the S9352HV (free speed vanishes near 3.5 V). [rad/s]
    b1 : float
        Free-speed slope with voltage. [rad/s/V]

    Returns
    -------
    numpy.ndarray
        Free-run speed of the output shaft. [rad/s]

    Notes
    -----
    The paper's optimum-power speed falls from 12.9 to 6.6 rad/s over a discharge, i.e.
    ``omega_0`` from about 25.8 to 13.2 rad/s between 8.4 and 6.0 V (docs/equations.md section 1.2, check D8): not
    proportional to V, hence the intercept.

    References
    ----------
    [Roberts2019, eq. 1; sec. Actuator model]; docs/equations.md sections 1.1–1.2.
    """
    return b0 + b1 * np.asarray(voltage, dtype=float)


def available_torque(speed, voltage, a0, a1, b0, b1):
    """Available output torque on the bandwidth line at a speed and voltage.

    ``tau_avail = tau_s(V) * (1 - |omega|/omega_0(V))`` for ``|omega| <= omega_0(V)``, else 0.

    Parameters
    ----------
    speed : array_like
        Output-shaft angular speed; its sign is ignored. [rad/s]
    voltage : array_like
        Servo supply voltage. [V]
    a0, a1 : float
        Stall-torque coefficients, see :func:`stall_torque`. [N m], [N m/V]
    b0, b1 : float
        Free-speed coefficients, see :func:`free_speed`. [rad/s], [rad/s/V]

    Returns
    -------
    numpy.ndarray
        Magnitude of the largest torque the servo can deliver. [N m]

    Notes
    -----
    Steady state, full command (the servo's velocity controller saturated). Returns 0 beyond the
    free speed and wherever ``tau_s <= 0`` or ``omega_0 <= 0`` (below the model's validity).

    References
    ----------
    [Roberts2019, eq. 1] and Fig. 2; docs/model-forms.md section 1.
    """
    w = np.abs(np.asarray(speed, dtype=float))
    tau_s = stall_torque(voltage, a0, a1)
    w0 = free_speed(voltage, b0, b1)
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(w0 > 0, 1.0 - w / np.where(w0 > 0, w0, 1.0), 0.0)
    return np.where((frac > 0) & (tau_s > 0), tau_s * frac, 0.0)


def max_speed(torque, voltage, a0, a1, b0, b1):
    """Highest output speed at which a torque is available (inverse of the bandwidth line).

    ``omega_max = omega_0(V) * (1 - |tau|/tau_s(V))``, clipped to ``>= 0``.

    Parameters
    ----------
    torque : array_like
        Required output torque; its sign is ignored. [N m]
    voltage : array_like
        Servo supply voltage. [V]
    a0, a1, b0, b1 : float
        Bandwidth coefficients, see :func:`available_torque`.

    Returns
    -------
    numpy.ndarray
        Speed limit; 0 when the torque reaches or exceeds stall. [rad/s]

    Notes
    -----
    Used by the vehicle model's motor-feasibility correction (docs/equations.md section 7). Returns 0 where
    ``tau_s <= 0`` or ``omega_0 <= 0``.

    References
    ----------
    [Roberts2019, eq. 1]; docs/model-forms.md section 1.
    """
    t = np.abs(np.asarray(torque, dtype=float))
    tau_s = stall_torque(voltage, a0, a1)
    w0 = free_speed(voltage, b0, b1)
    with np.errstate(divide="ignore", invalid="ignore"):
        frac = np.where(tau_s > 0, 1.0 - t / np.where(tau_s > 0, tau_s, 1.0), 0.0)
    return np.where((frac > 0) & (w0 > 0), w0 * frac, 0.0)


def supply_current(torque, i0, k_tau):
    """Supply current drawn while delivering a torque, ``I = i0 + |tau|/k_tau``.

    Parameters
    ----------
    torque : array_like
        Output torque; its sign is ignored. [N m]
    i0 : float or array_like
        No-load current (electronics, friction); an array for the ``linear-bandwidth-i0v`` form,
        see :func:`no_load_current`. [A]
    k_tau : float
        Torque per ampere above the no-load current, at the output shaft. [N m/A]

    Returns
    -------
    numpy.ndarray
        Supply current. [A]

    Notes
    -----
    Steady state; no speed dependence (the servo's drive electronics regulate the motor).
    Geartrain acceleration losses are a separate term (:mod:`fwav_ident.models.geartrain`).

    References
    ----------
    [Roberts2019, sec. Actuator model] ("in terms of voltage and current"); docs/equations.md section 1.1; docs/model-forms.md section 1.
    """
    return np.asarray(i0, dtype=float) + np.abs(np.asarray(torque, dtype=float)) / k_tau


def no_load_current(voltage, i0, i0_v, v_ref=V_REF_DEFAULT):
    """Voltage-dependent no-load current of form ``linear-bandwidth-i0v``.

    ``i0(V) = i0 + i0_v*(V - v_ref)``.

    Parameters
    ----------
    voltage : array_like
        Servo supply voltage. [V]
    i0 : float
        No-load current at the reference voltage. [A]
    i0_v : float
        Slope of the no-load current with voltage. [A/V]
    v_ref : float, optional
        Reference voltage (a constant of the form, not fitted). [V]

    Returns
    -------
    numpy.ndarray
        No-load current; not clipped. [A]

    Notes
    -----
    Pass the result as ``i0`` to :func:`supply_current` and :func:`efficiency`. Valid over the
    fitted voltage range only.

    References
    ----------
    docs/equations.md section 1.2 (a constant ``i0`` cannot reproduce both optimum-speed drifts of [Roberts2019, sec. Actuator model]).
    """
    return i0 + i0_v * (np.asarray(voltage, dtype=float) - v_ref)


def output_power(torque, speed):
    """Mechanical output power, ``P_out = tau*omega``.

    Parameters
    ----------
    torque : array_like
        Output torque. [N m]
    speed : array_like
        Output-shaft angular speed. [rad/s]

    Returns
    -------
    numpy.ndarray
        Output power; negative when the load drives the servo. [W]

    References
    ----------
    [Roberts2019, eq. 2].
    """
    return np.asarray(torque, dtype=float) * np.asarray(speed, dtype=float)


def efficiency(torque, speed, voltage, i0, k_tau):
    """Steady efficiency ``eta = tau*omega / (V*I(tau))``.

    Parameters
    ----------
    torque : array_like
        Output torque. [N m]
    speed : array_like
        Output-shaft angular speed. [rad/s]
    voltage : array_like
        Servo supply voltage. [V]
    i0 : float or array_like
        No-load current. [A]
    k_tau : float
        Torque per ampere above the no-load current. [N m/A]

    Returns
    -------
    numpy.ndarray
        Efficiency [-]; ``nan`` where the input power is not positive.

    Notes
    -----
    Signed as ``P_out/P_in``; on the bandwidth line (``tau, omega >= 0``) it lies in [0, 1) for
    physical parameters.

    References
    ----------
    [Roberts2019, eqs. 3–4], Fig. 3.
    """
    p_in = np.asarray(voltage, dtype=float) * supply_current(torque, i0, k_tau)
    p_out = output_power(torque, speed)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(p_in > 0, p_out / np.where(p_in > 0, p_in, 1.0), np.nan)


def optimum_speeds(voltage, a0, a1, b0, b1, i0, k_tau):
    """Speeds of maximum output power and of maximum efficiency along the bandwidth line.

    Parameters
    ----------
    voltage : array_like
        Servo supply voltage. [V]
    a0, a1, b0, b1 : float
        Bandwidth coefficients, see :func:`available_torque`.
    i0 : float or array_like
        No-load current (an array from :func:`no_load_current` for the i0v form). [A]
    k_tau : float
        Torque per ampere above the no-load current. [N m/A]

    Returns
    -------
    omega_power : numpy.ndarray
        Speed of maximum ``P_out``, ``omega_0/2``. [rad/s]
    omega_efficiency : numpy.ndarray
        Speed of maximum efficiency, ``omega_0 * sqrt(I_s)/(sqrt(I_s) + sqrt(i0))`` with the stall
        current ``I_s = i0 + tau_s/k_tau``. [rad/s]

    Notes
    -----
    On the line ``tau = tau_s (1 - x)``, ``omega = omega_0 x``: ``P_out ∝ x(1-x)`` peaks at
    ``x = 1/2``; ``eta ∝ x(1-x)/(i0 + (tau_s/k_tau)(1-x))`` peaks where the current equals
    ``sqrt(i0*I_s)``, i.e. at ``x = sqrt(I_s)/(sqrt(I_s)+sqrt(i0))`` (exact; docs/equations.md section 1.2 gives
    the approximation ``1 - sqrt(i0/I_s)`` valid for ``i0 << I_s``). Both speeds are ``nan`` where
    ``omega_0 <= 0`` or ``tau_s <= 0``; ``omega_efficiency`` is ``nan`` where ``i0 < 0``.

    References
    ----------
    [Roberts2019, sec. Actuator model] (12.9 -> 6.6 rad/s for power, 16.5 -> 12.1 rad/s for efficiency) and Fig. 3;
    docs/equations.md section 1.2 and section 11, checks D8–D9.
    """
    tau_s = stall_torque(voltage, a0, a1)
    w0 = free_speed(voltage, b0, b1)
    ok = (w0 > 0) & (tau_s > 0)
    i0 = np.asarray(i0, dtype=float)
    i_s = i0 + np.where(ok, tau_s, 0.0) / k_tau
    with np.errstate(invalid="ignore", divide="ignore"):
        x_eta = np.sqrt(i_s) / (np.sqrt(i_s) + np.sqrt(i0))
    omega_power = np.where(ok, 0.5 * w0, np.nan)
    omega_eff = np.where(ok & (i0 >= 0), w0 * x_eta, np.nan)
    return omega_power, omega_eff
