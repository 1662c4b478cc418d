"""Drive-line analyses of [ISMA2018, sec. 3.2]: input power, efficiency, torques, sensitivities.

Pure, vectorised functions of the fitted drive-line parameters (docs/model-forms.md section 4). Every
analysis runs at a constant **wing-velocity amplitude** ``v = omega*Phi*r_ac`` ([ISMA2018]
section 3.2.1: the aerodynamic force depends on the velocity of the aerodynamic centre), with the
current amplitude that holds it solved in closed form from the harmonic balance
(:func:`fwav_ident.models.driveline.current_for_amplitude`).

Gear ratio and inertia. ``J_s = J_L + J_G + N**2*J_m``; the fit identifies ``J_s`` at the
sidecar's gear ratio ``N_ref``, the sidecar gives ``J_L``, and the rotor inertia ``J_m`` is a
*reading* of the motor data (config ``driveline.motor_inertia``): the gear inertia is then
``J_G = J_s - J_L - N_ref**2*J_m`` (clipped at 0 when that reading cannot hold ``N_ref``;
docs/equations.md section 4.5). Changing ``N`` or ``K_s`` moves the natural frequency; the efficiency is
compared at the adapted natural frequency ([ISMA2018, sec. 3.2.4]).

References
----------
[ISMA2018] sections 3.2.1–3.2.4 and Figs. 10–14; docs/equations.md sections 4.3–4.5; docs/model-forms.md section 4.
"""

from __future__ import annotations

import numpy as np

from fwav_ident.models.driveline import (
    aero_damping,
    current_for_amplitude,
    cycle_powers,
    damping_ratio,
    equivalent_damping,
    first_harmonic,
    harmonic_response,
    natural_frequency,
    peak_frequency,
    peak_frequency_linear,
    steady_cycle,
)

#: Mechanical stroke limit ([ISMA2018, sec. 2.1.1]). [rad]
STROKE_LIMIT_RAD = np.pi / 2


def operating_point(omega, velocity_amplitude, r_ac, J_s, B_l, B_aero, K_s, N, K_t, R, *,
                    current_limit_A=np.inf, stroke_limit_rad=STROKE_LIMIT_RAD):
    """Steady operation at a given wing-velocity amplitude (harmonic balance), broadcasting.

    Parameters
    ----------
    omega : array_like
        Drive angular frequency. [rad/s]
    velocity_amplitude : array_like
        Velocity amplitude of the aerodynamic centre ``omega*Phi*r_ac``. [m/s]
    r_ac : array_like
        Radius of the aerodynamic centre. [m]
    J_s, B_l, B_aero, K_s, N, K_t, R : array_like
        Drive-line parameters and constants (docs/model-forms.md section 4). [SI]
    current_limit_A : float, optional
        Largest current amplitude the motor may draw. [A]
    stroke_limit_rad : float, optional
        Largest stroke amplitude. [rad]

    Returns
    -------
    dict of numpy.ndarray
        ``amplitude_rad, current_amplitude_A, voltage_amplitude_V`` (first harmonic of
        ``V_m = R i + K_t N phi_dot``), the powers of :func:`cycle_powers` [W],
        ``efficiency`` [-], ``feasible`` (within both limits) [bool].
    """
    w = np.asarray(omega, dtype=float)
    phi = np.asarray(velocity_amplitude, dtype=float) / (w * np.asarray(r_ac, dtype=float))
    cur = current_for_amplitude(w, phi, J_s, B_l, B_aero, K_s, N, K_t)
    _, lag = harmonic_response(w, cur, J_s, B_l, B_aero, K_s, N, K_t)
    # V_m = R I sin(wt) + K_t N w Phi cos(wt - lag): first-harmonic phasor sum
    emf = np.asarray(K_t, dtype=float) * np.asarray(N, dtype=float) * w * phi
    volt = np.abs(np.asarray(R, dtype=float) * cur + emf * np.exp(1j * (np.pi / 2 - lag)))
    out = cycle_powers(w, phi, cur, B_l, B_aero, R)
    out.update({"amplitude_rad": phi, "current_amplitude_A": cur, "voltage_amplitude_V": volt,
                "feasible": (cur <= current_limit_A) & (phi <= stroke_limit_rad)})
    return out


def constant_velocity_curves(frequency_Hz, velocity_amplitudes, r_ac, J_s, B_l, B_aero, K_s, N,
                             K_t, R, **limits):
    """Input power and efficiency vs frequency along curves of constant wing velocity (Figs. 10–11).

    Parameters
    ----------
    frequency_Hz : array_like
        Drive frequencies, shape ``(F,)``. [Hz]
    velocity_amplitudes : array_like
        Wing-velocity amplitudes, shape ``(V,)``. [m/s]
    r_ac, J_s, B_l, B_aero, K_s, N, K_t, R : float
        As in :func:`operating_point`. [SI]
    **limits
        ``current_limit_A``, ``stroke_limit_rad``.

    Returns
    -------
    dict of numpy.ndarray
        Arrays of shape ``(V, F)`` as :func:`operating_point` returns them, plus
        ``frequency_Hz`` and ``velocity_amplitude_m_s`` broadcast to that shape.
    """
    f = np.asarray(frequency_Hz, dtype=float)[None, :]
    v = np.asarray(velocity_amplitudes, dtype=float)[:, None]
    out = operating_point(2 * np.pi * f, v, r_ac, J_s, B_l, B_aero, K_s, N, K_t, R, **limits)
    out["frequency_Hz"] = np.broadcast_to(f, out["P_el"].shape)
    out["velocity_amplitude_m_s"] = np.broadcast_to(v, out["P_el"].shape)
    return out


def _golden_min(fun, lo, hi, *, tol=1e-10, maxiter=200):
    """Vectorised golden-section minimisation of ``fun`` (elementwise) on ``[lo, hi]``."""
    g = (np.sqrt(5.0) - 1.0) / 2.0
    a, b = np.asarray(lo, dtype=float).copy(), np.asarray(hi, dtype=float).copy()
    c, d = b - g * (b - a), a + g * (b - a)
    fc, fd = fun(c), fun(d)
    for _ in range(maxiter):
        left = fc < fd
        b = np.where(left, d, b)
        a = np.where(left, a, c)
        c_new = b - g * (b - a)
        d_new = a + g * (b - a)
        c, d = c_new, d_new
        fc, fd = fun(c), fun(d)
        if np.all(b - a <= tol * np.abs(b)):
            break
    return 0.5 * (a + b)


def extremum_frequency(velocity_amplitudes, r_ac, J_s, B_l, B_aero, K_s, N, K_t, R, *,
                       quantity="P_el", f_bounds=(5.0, 60.0)):
    """Frequency minimising ``P_el`` (or maximising ``efficiency``) along each constant-velocity
    curve, by vectorised golden-section search on the harmonic-balance power. [Hz]

    Parameters
    ----------
    velocity_amplitudes : array_like
        Wing-velocity amplitudes. [m/s]
    r_ac, J_s, B_l, B_aero, K_s, N, K_t, R : float
        As in :func:`operating_point`. [SI]
    quantity : {"P_el", "efficiency"}
        What to minimise (``P_el``) or maximise (``efficiency``).
    f_bounds : (float, float)
        Search interval. [Hz]

    Returns
    -------
    numpy.ndarray
        One frequency per velocity amplitude. [Hz]

    Notes
    -----
    Along a constant-velocity curve ``B_eq`` and the mechanical power are constant, and
    ``I**2 ∝ (K_s/omega - J_s omega)**2 + B_eq**2``, so the harmonic balance puts the minimum of
    ``P_el`` at the natural frequency for any damping (docs/equations.md section 11 item 33).
    """
    v = np.atleast_1d(np.asarray(velocity_amplitudes, dtype=float))
    sign = 1.0 if quantity == "P_el" else -1.0

    def fun(f):
        return sign * operating_point(2 * np.pi * f, v, r_ac, J_s, B_l, B_aero, K_s, N, K_t, R)[quantity]

    return _golden_min(fun, np.full(v.shape, f_bounds[0]), np.full(v.shape, f_bounds[1]))


def torque_breakdown(frequency_Hz, current_amplitude, J_s, B_l, B_aero, K_s, N, K_t, *,
                     n_points=256):
    """Torques over one steady, time-integrated cycle (Fig. 12), for one or more frequencies.

    Parameters
    ----------
    frequency_Hz : array_like
        Drive frequencies, shape ``(K,)``. [Hz]
    current_amplitude : array_like
        Current amplitudes, broadcast to ``(K,)``. [A]
    J_s, B_l, B_aero, K_s, N, K_t : float
        Drive-line parameters. [SI]
    n_points : int, optional
        Samples per cycle. [-]

    Returns
    -------
    dict of numpy.ndarray
        Shape ``(K, n_points)``: ``time_s, angle_rad`` and the torques at the load [N m]
        ``inertial`` (``J_s phi_ddot``), ``spring`` (``K_s phi``), ``friction`` (``B_l phi_dot``),
        ``aero`` (``B_aero |phi_dot| phi_dot``), ``motor`` (``N K_t i``); the balance
        ``motor = inertial + spring + friction + aero`` holds sample by sample. Also
        ``harmonic`` : dict of first-harmonic amplitudes, shape ``(K,)``, per torque, and
        ``spring_inertia_residual`` : ``|first harmonic of (spring + inertial)|`` over the
        inertial amplitude [-].
    """
    cyc = steady_cycle(2 * np.pi * np.atleast_1d(np.asarray(frequency_Hz, dtype=float)),
                       current_amplitude, J_s, B_l, B_aero, K_s, N, K_t, n_points=n_points)
    phi, dphi = cyc["angle_rad"], cyc["speed_rad_s"]
    tq = {"inertial": J_s * cyc["acceleration_rad_s2"], "spring": K_s * phi, "friction": B_l * dphi,
          "aero": B_aero * np.abs(dphi) * dphi, "motor": N * K_t * cyc["current_A"]}
    harm = {k: first_harmonic(v)[0] for k, v in tq.items()}
    resid = first_harmonic(tq["spring"] + tq["inertial"])[0] / harm["inertial"]
    return {"time_s": cyc["time_s"], "angle_rad": phi, **tq, "harmonic": harm,
            "spring_inertia_residual": resid}


def gear_inertia(J_s_ref, J_L, J_m, N_ref):
    """Gear inertia implied by an identified total inertia and a rotor-inertia reading. [kg m^2]

    ``J_G = J_s_ref - J_L - N_ref**2 J_m``, clipped at 0 (a reading that makes it negative cannot
    hold the reference gear ratio; docs/equations.md section 4.5).
    """
    return np.maximum(np.asarray(J_s_ref, dtype=float) - J_L - np.asarray(N_ref, dtype=float) ** 2 * J_m, 0.0)


def total_inertia(N, J_L, J_G, J_m):
    """``J_s = J_L + J_G + N**2 J_m`` ([ISMA2018, eq. 1]). [kg m^2]"""
    return J_L + J_G + np.asarray(N, dtype=float) ** 2 * J_m


def resonant_efficiency(N, K_s, velocity_amplitude, r_ac, J_L, J_G, J_m, B_l, B_aero, K_t, R, *,
                        N_ref=None, friction_motor_fraction=0.0, current_limit_A=np.inf,
                        stroke_limit_rad=STROKE_LIMIT_RAD, f_band_Hz=(0.0, np.inf)):
    """Operation at the adapted natural frequency for gear ratios and springs (Figs. 13–14, grid).

    Parameters
    ----------
    N : array_like
        Gear ratios. [-]
    K_s : array_like
        Spring stiffnesses, broadcast against ``N`` (``N[:, None]``, ``K_s[None, :]`` for a grid).
        [N m/rad]
    velocity_amplitude : float
        Wing-velocity amplitude held constant. [m/s]
    r_ac : float
        Radius of the aerodynamic centre. [m]
    J_L, J_G, J_m : float
        Load, gear and rotor inertia. [kg m^2]
    B_l, B_aero : float
        Identified damping at ``N_ref``. [N m s/rad], [kg m^2]
    K_t, R : float
        Motor torque constant [N m/A] and resistance [ohm].
    N_ref : float, optional
        Gear ratio of the identification (needed when ``friction_motor_fraction > 0``).
    friction_motor_fraction : float, optional
        Share of ``B_l`` that sits on the motor side and scales with ``(N/N_ref)**2``; 0 (the
        default) keeps ``B_l`` constant, as [ISMA2018]'s model does. [-]
    current_limit_A, stroke_limit_rad : float, optional
        Motor current limit [A] and stroke limit [rad].
    f_band_Hz : (float, float), optional
        Useful flapping band; points outside are infeasible. [Hz]

    Returns
    -------
    dict of numpy.ndarray
        As :func:`operating_point`, plus ``f0_Hz``, ``J_s`` and ``feasible`` (limits and band).
    """
    Nb = np.asarray(N, dtype=float)
    J_s = total_inertia(Nb, J_L, J_G, J_m)
    f0 = natural_frequency(K_s, J_s)
    if friction_motor_fraction:
        b_l = B_l * ((1 - friction_motor_fraction) + friction_motor_fraction * (Nb / N_ref) ** 2)
    else:
        b_l = B_l
    out = operating_point(2 * np.pi * f0, velocity_amplitude, r_ac, J_s, b_l, B_aero, K_s, Nb, K_t,
                          R, current_limit_A=current_limit_A, stroke_limit_rad=stroke_limit_rad)
    out["f0_Hz"], out["J_s"] = f0, np.broadcast_to(J_s, np.shape(f0))
    out["feasible"] = out["feasible"] & (f0 >= f_band_Hz[0]) & (f0 <= f_band_Hz[1])
    return out


def best_feasible(x, efficiency, feasible):
    """The ``x`` of the highest feasible efficiency (NaN if none is feasible), and that efficiency."""
    eff = np.where(np.asarray(feasible, dtype=bool), efficiency, -np.inf)
    k = int(np.argmax(eff))
    if not np.isfinite(eff[k]):
        return float("nan"), float("nan")
    return float(np.asarray(x)[k]), float(eff[k])


def peak_below_natural(f_peak_Hz, f0_Hz, zeta):
    """Predicted and measured relative peak shift: ``f_peak/f0`` vs ``sqrt(1 - 2 zeta**2)``. [-]"""
    return np.asarray(f_peak_Hz) / np.asarray(f0_Hz), np.sqrt(np.clip(1 - 2 * np.asarray(zeta) ** 2, 0, None))


def integrated_cycle_powers(frequency_Hz, current_amplitude, J_s, B_l, B_aero, K_s, N, K_t, R, *,
                            n_points=512):
    """Cycle averages of a steady time-integrated cycle: ``<V_m i>``, copper loss, dissipation. [W]

    Returns
    -------
    dict of numpy.ndarray
        ``P_el`` (``<V_m i>`` with ``V_m = R i + K_t N phi_dot``), ``P_copper`` (``R <i**2>``),
        ``P_mech`` (``<B_l phi_dot**2 + B_aero |phi_dot|**3>``), ``amplitude_rad`` (first harmonic).
    """
    cyc = steady_cycle(2 * np.pi * np.atleast_1d(np.asarray(frequency_Hz, dtype=float)),
                       current_amplitude, J_s, B_l, B_aero, K_s, N, K_t, n_points=n_points)
    i, w = cyc["current_A"], cyc["speed_rad_s"]
    v = R * i + K_t * N * w
    return {"P_el": np.mean(v * i, axis=-1), "P_copper": R * np.mean(i**2, axis=-1),
            "P_mech": np.mean(B_l * w**2 + B_aero * np.abs(w) ** 3, axis=-1),
            "amplitude_rad": first_harmonic(cyc["angle_rad"])[0]}


def drive_parameters(d: dict) -> dict:
    """Flat ``{name: value}`` of a drive-line parameter-file dict, with ``B_aero`` and ``r_ac``.

    ``B_aero`` follows from the fitted ``C_D`` and the wing geometry in ``constants`` (0 for an
    inertia beam); ``r_ac = r3_hat*R_w`` is the radius used for the wing-velocity amplitude
    (NaN without wing geometry).
    """
    p = {k: v["value"] for k, v in d["parameters"].items()}
    c = {k: v["value"] for k, v in d.get("constants", {}).items()}
    out = {**c, **p}
    wing = all(c.get(k) is not None for k in ("R_w", "c_mean", "r3_hat", "n_wings"))
    out["B_aero"] = (float(aero_damping(c.get("rho", 1.225), c["R_w"], c["c_mean"], c["r3_hat"],
                                        p.get("C_D") or 0.0, c["n_wings"])) if wing else 0.0)
    out["r_ac"] = c["r3_hat"] * c["R_w"] if wing else float("nan")
    out["group"] = d.get("group")
    out["f0_Hz"] = float(natural_frequency(c["K_s"], p["J_s"]))
    return out


def resonance_summary(p: dict, current_amplitude: float) -> dict:
    """Natural and peak frequency of a load, and the peak shift against the damping ratio.

    Parameters
    ----------
    p : dict
        Drive parameters of one load (:func:`drive_parameters`): ``J_s`` [kg m^2], ``B_l``
        [N m s/rad], ``B_aero`` [N m s^2/rad^2], ``K_s`` [N m/rad], ``N`` [-], ``K_t`` [N m/A],
        ``f0_Hz`` [Hz], ``group``, ``load_type``.
    current_amplitude : float
        Current amplitude of the sweep the peak is sought at. [A]

    Returns
    -------
    dict
        ``f_peak_Hz`` [Hz] (model peak at that current), ``peak_amplitude_rad`` [rad],
        ``zeta_at_peak`` [-] (damping ratio of the equivalent linear damping at the peak),
        ``f_peak_predicted_Hz`` [Hz] (the linear prediction ``f0 sqrt(1 - 2 zeta**2)``),
        ``peak_below_f0`` and the load's name, type, ``f0_Hz`` and the current.
    """
    f_peak = peak_frequency(current_amplitude, p["J_s"], p["B_l"], p["B_aero"], p["K_s"], p["N"], p["K_t"])
    amp_pk, _ = harmonic_response(2 * np.pi * f_peak, current_amplitude, p["J_s"], p["B_l"],
                                  p["B_aero"], p["K_s"], p["N"], p["K_t"])
    b_eq = equivalent_damping(2 * np.pi * f_peak, amp_pk, p["B_l"], p["B_aero"])
    zeta = float(damping_ratio(b_eq, p["K_s"], p["J_s"]))
    return {"load": p["group"], "load_type": p.get("load_type"), "f0_Hz": p["f0_Hz"],
            "current_amplitude_A": current_amplitude, "f_peak_Hz": f_peak,
            "peak_amplitude_rad": float(amp_pk), "zeta_at_peak": zeta,
            "f_peak_predicted_Hz": float(peak_frequency_linear(p["K_s"], p["J_s"], b_eq)),
            "peak_below_f0": bool(f_peak < p["f0_Hz"])}


def load_response(p: dict, frequency_Hz, current_amplitude):
    """Steady harmonic response of one load to a sinusoidal current (first harmonic).

    Parameters
    ----------
    p : dict
        Drive parameters of the load (:func:`drive_parameters`).
    frequency_Hz : array_like
        Excitation frequency. [Hz]
    current_amplitude : array_like
        Current amplitude, broadcast against ``frequency_Hz``. [A]

    Returns
    -------
    amplitude_rad, phase_lag_rad : ndarray
        Output amplitude [rad] and its lag behind the current [rad]
        (:func:`fwav_ident.models.driveline.harmonic_response`).
    """
    omega = 2 * np.pi * np.asarray(frequency_Hz, dtype=float)
    return harmonic_response(omega, current_amplitude, p["J_s"], p["B_l"], p["B_aero"], p["K_s"],
                             p["N"], p["K_t"])
