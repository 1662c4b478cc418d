"""A wing pair on a load cell: prescribed-stroke cycle and the root reaction it measures.

On a wing bench (docs/data-contract.md section 6) the plunge angle is measured, not produced by a
servo model, so the cycle solver runs with ``drive="prescribed"``: the stroke is the measured
fundamental ``phi(t) = mean + amplitude sin(2 pi f t + phase)`` of a dwell, at the dwell's airspeed
(0: still air, solver ``mode="bench"``) and mount (body) angle. The load cell at the wing roots
measures the **root reaction** of both wings: the aerodynamic force plus the wings' own inertial
force (d'Alembert), :func:`root_reaction`.

Sign conventions (earth axes, free stream from the front):

- ``lift_N``: force on the load cell normal to the free stream, **positive up**;
- ``thrust_N``: force along the free stream, **positive forward** (against the stream).

The mount angle ``theta_a`` pitches the flapping axis nose-up relative to the free stream; a force
``F_z`` along the body's up axis then contributes ``F_z cos(theta_a)`` to lift and
``-F_z sin(theta_a)`` to thrust.

References
----------
[Roberts2019, eq. 25] (sinusoidal stroke), eqs. 9-24 (strip aerodynamics, GK state, structure);
docs/model-forms.md section 6.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass

import numpy as np

from fwav_ident.models.cycle import CycleInput, CycleResult, resolve_options, solve_cycle
from fwav_ident.models.wing import Wing


def single_blas_thread():
    """Context limiting BLAS to one thread (threadpoolctl; a no-op without it).

    The structural solver inverts many small matrices per cycle; a multi-threaded BLAS spends
    more on thread hand-offs than on the work (about 10x slower on a loaded 2-core machine).
    """
    try:
        from threadpoolctl import threadpool_limits
    except ImportError:  # pragma: no cover - optional
        return contextlib.nullcontext()
    return threadpool_limits(limits=1, user_api="blas")


@dataclass
class RootReaction:
    """Load-cell force of both wings over one cycle (see the module docstring for signs).

    Attributes
    ----------
    t_s, phi_rad : ndarray
        Time over the period and plunge angle. [s], [rad]
    lift_N, thrust_N : ndarray
        Root reaction, aerodynamic + inertial. [N]
    lift_aero_N, thrust_aero_N : ndarray
        Aerodynamic part. [N]
    inertial_z_N : ndarray
        Inertial force of both wings along the body's up axis. [N]
    mean_lift_N, mean_thrust_N : float
        Cycle means of ``lift_N`` and ``thrust_N``. [N]
    """

    t_s: np.ndarray
    phi_rad: np.ndarray
    lift_N: np.ndarray
    thrust_N: np.ndarray
    lift_aero_N: np.ndarray
    thrust_aero_N: np.ndarray
    inertial_z_N: np.ndarray
    mean_lift_N: float
    mean_thrust_N: float


def inertial_root_force(y, dy, mass_per_span, x_theta, phi, phi_dot, phi_ddot, deformation=None):
    """Inertial (d'Alembert) force of one wing on its root, along the body's up axis. [N]

    A strip at span ``y`` with offset ``d = w - x_theta th`` normal to the wing plane sits at
    height ``z = y sin(phi) + d cos(phi)``; the root carries ``-sum m(y) z_ddot dy``.

    Parameters
    ----------
    y : array_like, shape (n_s,)
        Strip centres from the root. [m]
    dy : float
        Strip width. [m]
    mass_per_span : array_like, shape (n_s,)
        Wing mass per unit span. [kg/m]
    x_theta : array_like, shape (n_s,)
        Section centre of mass aft of the elastic axis. [m]
    phi, phi_dot, phi_ddot : array_like, shape (n_t,)
        Plunge angle and its rates. [rad], [rad/s], [rad/s^2]
    deformation : dict, optional
        ``w, w_dot, w_ddot, th, th_dot, th_ddot`` of shape (n_t, n_s) (bending deflection [m]
        and twist [rad] with rates); None for a rigid wing.

    Returns
    -------
    ndarray, shape (n_t,)
        Force on the root, positive up (body axes). [N]

    Notes
    -----
    Rigid wing: ``-m r_cg (phi_ddot cos(phi) - phi_dot**2 sin(phi))`` with ``m r_cg`` the first
    moment of the span mass; the cycle mean is zero for any periodic stroke (it is the mean of
    a second time derivative).
    """
    yy = np.asarray(y, dtype=float)[None, :]
    m = np.asarray(mass_per_span, dtype=float)[None, :]
    p = np.asarray(phi, dtype=float)[:, None]
    pd = np.asarray(phi_dot, dtype=float)[:, None]
    pdd = np.asarray(phi_ddot, dtype=float)[:, None]
    z_dd = yy * (pdd * np.cos(p) - pd**2 * np.sin(p))
    if deformation is not None:
        xt = np.asarray(x_theta, dtype=float)[None, :]
        d = deformation["w"] - xt * deformation["th"]
        d_d = deformation["w_dot"] - xt * deformation["th_dot"]
        d_dd = deformation["w_ddot"] - xt * deformation["th_ddot"]
        z_dd = z_dd + (d_dd * np.cos(p) - 2 * d_d * pd * np.sin(p)
                       - d * (pdd * np.sin(p) + pd**2 * np.cos(p)))
    return -np.sum(m * z_dd, axis=1) * dy


def root_reaction(result: CycleResult, wing: Wing, mount_angle_rad: float,
                  n_strips: int) -> RootReaction:
    """Root reaction of both wings from a converged cycle (aerodynamic + inertial).

    Parameters
    ----------
    result : CycleResult
        Output of :func:`fwav_ident.models.cycle.solve_cycle` (any drive).
    wing : Wing
        The wing solved (mass distribution from config).
    mount_angle_rad : float
        Pitch of the flapping axis relative to the free stream (the cycle's body angle). [rad]
    n_strips : int
        Strips the cycle was solved with.

    Returns
    -------
    RootReaction
    """
    edges = np.linspace(0.0, wing.semispan_m, n_strips + 1)
    y = 0.5 * (edges[1:] + edges[:-1])
    dy = wing.semispan_m / n_strips
    c = wing.chord(y)
    defo = result.info.get("deformation")
    phi_ddot = result.info.get("phi_ddot_rad_s2")
    if phi_ddot is None:
        raise ValueError("root_reaction needs a CycleResult from solve_cycle "
                         "(info['phi_ddot_rad_s2'])")
    fz = 2.0 * inertial_root_force(y, dy, wing.mass_per_span(y), wing.cg_offset_frac * c,
                                   result.phi_rad, result.phi_dot_rad_s, phi_ddot, defo)
    ca, sa = np.cos(mount_angle_rad), np.sin(mount_angle_rad)
    lift = result.lift_t_N + fz * ca
    thrust = result.thrust_t_N - fz * sa
    return RootReaction(t_s=result.t_s, phi_rad=result.phi_rad, lift_N=lift, thrust_N=thrust,
                        lift_aero_N=result.lift_t_N, thrust_aero_N=result.thrust_t_N,
                        inertial_z_N=fz, mean_lift_N=float(np.mean(lift)),
                        mean_thrust_N=float(np.mean(thrust)))


def solve_prescribed(airspeed_m_s: float, mount_angle_rad: float, frequency_Hz: float,
                     amplitude_rad: float, wing: Wing, *, mean_rad: float = 0.0,
                     phase_rad: float = 0.0, options: dict | None = None,
                     initial: CycleResult | None = None) -> tuple[CycleResult, RootReaction]:
    """Converged cycle of a wing pair driven by a prescribed sinusoidal stroke, and its reaction.

    Parameters
    ----------
    airspeed_m_s : float
        Free-stream speed; 0 for still air (solver ``mode="bench"``). [m/s]
    mount_angle_rad : float
        Pitch of the flapping axis relative to the free stream. [rad]
    frequency_Hz, amplitude_rad : float
        Fundamental of the measured plunge. [Hz], [rad]
    wing : Wing
        One wing of the pair.
    mean_rad, phase_rad : float
        Mean and phase of the stroke, ``phi = mean + amplitude sin(2 pi f t + phase)``. [rad]
    options : dict, optional
        Cycle options (``n_strips``, ``n_steps``, ``structure``, ``aero`` ...); ``drive`` and
        ``mode`` are set here.
    initial : CycleResult, optional
        Warm start (a converged cycle of a nearby point, e.g. the same dwell at other wing
        parameters).

    Returns
    -------
    (CycleResult, RootReaction)

    Raises
    ------
    ValueError
        For a negative airspeed.
    """
    if airspeed_m_s < 0 or not np.isfinite(airspeed_m_s):
        raise ValueError(f"airspeed_m_s = {airspeed_m_s!r}: expected a finite value >= 0")
    opt = resolve_options({**(options or {}), "drive": "prescribed",
                           "mode": "bench" if airspeed_m_s == 0 else "flight"})
    inp = CycleInput(airspeed_m_s=float(airspeed_m_s), body_angle_rad=float(mount_angle_rad),
                     flap_frequency_Hz=float(frequency_Hz), amplitude_rad=float(amplitude_rad),
                     voltage_V=1.0, mean_angle_rad=float(mean_rad), phase_rad=float(phase_rad))
    res = solve_cycle(inp, wing, {}, {}, opt, initial=initial)
    return res, root_reaction(res, wing, mount_angle_rad, int(opt["n_strips"]))
