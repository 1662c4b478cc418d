"""Gear-ratio and spring analyses with the motor-side losses (form ``quadratic-damping-motor``).

Pure, vectorised functions of the identified ``J_load, J_m, B_load, B_m, T_c, C_D``
(docs/model-forms.md section 7). As in :mod:`fwav_ident.simulation.driveline`, every operating
point holds a **wing-velocity amplitude** ``v = omega*Phi*r_ac`` ([ISMA2018, section 3.2.1]) and
the current that holds it comes in closed form from the harmonic balance.

At a resonance (``K_s = J_s omega**2``) the motor supplies only the damping torque, whose
amplitude depends on the stroke-speed amplitude ``V = v/r_ac`` and on ``N`` but not on the
frequency, so at a fixed ``v`` the efficiency depends on ``N`` and not on ``K_s``: a spring moves
the frequency, the stroke amplitude ``Phi = V/omega`` and thereby only the feasibility. The
motor-side terms make the efficiency fall again at high ``N`` (``N**2 B_m`` and ``N T_c``) while
the copper loss falls as ``Q(N)**2/N**2``.

Feasibility checks four limits; the one with the largest ratio binds:
``current`` (``I/I_max``), ``stroke`` (``Phi/Phi_max``), ``voltage`` (first-harmonic amplitude of
``V_m = R i + K_t N phi_dot`` over the supply) and ``band`` (natural frequency outside the useful
flapping band: ``max(f_lo/f, f/f_hi)``).

References
----------
[ISMA2018, section 3.2.4] (gear ratio and spring at the adapted natural frequency);
docs/model-forms.md section 7.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from fwav_ident.models import driveline_motor as dm
from fwav_ident.models.driveline import aero_damping, natural_frequency

LIMITS = ("current", "stroke", "voltage", "band")


@dataclass(frozen=True)
class MotorDrive:
    """The identified motor-side drive line of one load, as the operating-point functions take it.

    Attributes
    ----------
    J_load, J_m : float
        Load-side inertia and rotor inertia. [kg m^2]
    B_load, B_m : float
        Load-side and motor-side viscous damping. [N m s/rad]
    T_c : float
        Motor-side Coulomb friction torque. [N m]
    w_eps : float
        Smoothing speed of the Coulomb term. [rad/s]
    B_aero : float
        Quadratic aerodynamic damping of the wings. [N m s^2/rad^2]
    K_t : float
        Torque constant. [N m/A]
    R : float
        Terminal resistance. [ohm]
    """

    J_load: float
    J_m: float
    B_load: float
    B_m: float
    T_c: float
    w_eps: float
    B_aero: float
    K_t: float
    R: float

    @classmethod
    def from_parameters(cls, p: dict) -> MotorDrive:
        """From the flat values of :func:`motor_parameters` (extra keys are ignored)."""
        return cls(**{f.name: float(p[f.name]) for f in fields(cls)})

    def total_inertia(self, N):
        """``J_s = J_load + N**2 J_m`` at gear ratio ``N``. [kg m^2]"""
        return dm.total_inertia(N, self.J_load, self.J_m)


def operating_point(
    omega,
    velocity_amplitude,
    r_ac,
    N,
    K_s,
    drive: MotorDrive,
    *,
    current_limit_A=np.inf,
    stroke_limit_rad=np.pi / 2,
    supply_voltage_V=np.inf,
    f_band_Hz=(0.0, np.inf),
):
    """Steady operation at a wing-velocity amplitude, by loss component, with the binding limit.

    Parameters
    ----------
    omega : array_like
        Drive angular frequency. [rad/s]
    velocity_amplitude : array_like
        Velocity amplitude of the aerodynamic centre. [m/s]
    r_ac : array_like
        Radius of the aerodynamic centre. [m]
    N, K_s : array_like
        Gear ratio [-] and spring stiffness [N m/rad] (broadcast, e.g. ``N[:, None]``,
        ``K_s[None, :]`` for a grid).
    drive : MotorDrive
        Identified parameters, the smoothing speed, torque constant and resistance
        (docs/model-forms.md section 7).
    current_limit_A, stroke_limit_rad, supply_voltage_V : float, optional
        Current amplitude [A], stroke amplitude [rad] and supply voltage [V] limits.
    f_band_Hz : (float, float), optional
        Useful band of the natural frequency. [Hz]

    Returns
    -------
    dict of numpy.ndarray
        ``f_Hz, f0_Hz, J_s, amplitude_rad, current_amplitude_A, voltage_amplitude_V``, the powers
        of :func:`fwav_ident.models.driveline_motor.cycle_powers` [W], ``efficiency`` [-],
        ``ratio_<limit>`` for each of :data:`LIMITS` [-], ``binding_limit`` (name of the largest
        ratio), ``feasible`` (every ratio <= 1).
    """
    d = drive
    w = np.asarray(omega, dtype=float)
    n = np.asarray(N, dtype=float)
    J_s = d.total_inertia(n)
    phi = np.asarray(velocity_amplitude, dtype=float) / (w * np.asarray(r_ac, dtype=float))
    losses = (d.B_load, d.B_m, d.T_c, d.w_eps, d.B_aero)
    cur = dm.current_for_amplitude(w, phi, J_s, *losses, K_s, n, d.K_t)
    Q = dm.damping_force_amplitude(w, phi, n, *losses)
    lag = np.arctan2(Q, phi * (np.asarray(K_s, dtype=float) - J_s * w**2))
    volt = dm.voltage_amplitude(w, phi, lag, cur, n, d.K_t, d.R)
    out = dm.cycle_powers(w, phi, cur, n, *losses, d.R)
    f = w / (2 * np.pi)
    f0 = natural_frequency(K_s, J_s)
    ratios = {
        "current": cur / current_limit_A,
        "stroke": phi / stroke_limit_rad,
        "voltage": volt / supply_voltage_V,
        "band": np.maximum(f_band_Hz[0] / f0, f0 / f_band_Hz[1]),
    }
    shape = np.broadcast_shapes(*(np.shape(r) for r in ratios.values()), np.shape(out["P_el"]))
    stack = np.stack([np.broadcast_to(ratios[k], shape) for k in LIMITS])
    out.update(
        {
            "f_Hz": np.broadcast_to(f, shape),
            "f0_Hz": np.broadcast_to(f0, shape),
            "J_s": np.broadcast_to(J_s, shape),
            "amplitude_rad": np.broadcast_to(phi, shape),
            "current_amplitude_A": cur,
            "voltage_amplitude_V": volt,
            "phase_rad": lag,
            **{f"ratio_{k}": stack[j] for j, k in enumerate(LIMITS)},
            "binding_limit": np.asarray(LIMITS)[np.argmax(stack, axis=0)],
            "feasible": np.all(stack <= 1.0, axis=0),
        }
    )
    return out


def at_resonance(N, K_s, velocity_amplitude, r_ac, drive: MotorDrive, **limits):
    """:func:`operating_point` at the adapted natural frequency ``sqrt(K_s/J_s(N))/(2 pi)``.

    Parameters
    ----------
    N, K_s, velocity_amplitude, r_ac, drive :
        As in :func:`operating_point`.
    **limits
        ``current_limit_A, stroke_limit_rad, supply_voltage_V, f_band_Hz``.

    Returns
    -------
    dict of numpy.ndarray
        As :func:`operating_point`.
    """
    omega = 2 * np.pi * natural_frequency(K_s, drive.total_inertia(N))
    return operating_point(omega, velocity_amplitude, r_ac, N, K_s, drive, **limits)


def adapted_spring(N, J_load, J_m, frequency_Hz):
    """Spring that puts the natural frequency at ``frequency_Hz`` for gear ratio ``N``. [N m/rad]

    Parameters
    ----------
    N : array_like
        Gear ratio. [-]
    J_load, J_m : float
        Load-side and rotor inertia. [kg m^2]
    frequency_Hz : float
        Target natural frequency. [Hz]

    Returns
    -------
    numpy.ndarray
        ``K_s = J_s(N) (2 pi f)**2``. [N m/rad]
    """
    return (
        dm.total_inertia(N, J_load, J_m) * (2 * np.pi * np.asarray(frequency_Hz, dtype=float)) ** 2
    )


def best_feasible(x, efficiency, feasible):
    """The ``x`` of the highest feasible efficiency and that efficiency (NaN, NaN if none)."""
    eff = np.where(np.asarray(feasible, dtype=bool), efficiency, -np.inf)
    k = int(np.argmax(eff))
    if not np.isfinite(eff[k]):
        return float("nan"), float("nan")
    return float(np.asarray(x)[k]), float(eff[k])


def unconstrained_optimum(N_min, N_max, velocity_amplitude, r_ac, K_s, drive: MotorDrive, *,
                          n=4001):
    """Gear ratio of the highest efficiency at resonance with no limit applied (grid search). [-]

    Returns
    -------
    (float, float)
        Optimum ``N`` (NaN if it sits at an end of ``[N_min, N_max]``) and its efficiency.
    """
    Ns = np.linspace(N_min, N_max, n)
    op = at_resonance(Ns, K_s, velocity_amplitude, r_ac, drive)
    k = int(np.argmax(op["efficiency"]))
    if k in (0, n - 1):
        return float("nan"), float(op["efficiency"][k])
    return float(Ns[k]), float(op["efficiency"][k])


def motor_parameters(d: dict) -> dict:
    """Flat ``{name: value}`` of a ``quadratic-damping-motor`` parameter file, with ``B_aero``,
    ``r_ac`` (``r3_hat*R_w``, NaN without wing geometry) and the file's ``basis``."""
    p = {k: v["value"] for k, v in d["parameters"].items()}
    c = {k: v["value"] for k, v in d.get("constants", {}).items()}
    out = {**c, **p}
    wing = all(c.get(k) is not None for k in ("R_w", "c_mean", "r3_hat", "n_wings"))
    out["B_aero"] = (
        float(
            aero_damping(
                c.get("rho", 1.225),
                c["R_w"],
                c["c_mean"],
                c["r3_hat"],
                p.get("C_D") or 0.0,
                c["n_wings"],
            )
        )
        if wing
        else 0.0
    )
    out["r_ac"] = c["r3_hat"] * c["R_w"] if wing else float("nan")
    out["group"] = d.get("group")
    out["basis"] = dict(d.get("basis") or {})
    out["N_ref"] = c["N"]
    return out
