"""TEST DOUBLE of the flapping-cycle solver, for the unit tests of trim and mission marching only.

``fake_solve_cycle`` is NOT a physical model. It mimics the *interface* of
``fwav_ident.models.cycle.solve_cycle`` with smooth closed-form trends (lift grows with airspeed,
angle, frequency and amplitude; the servo saturates at low voltage and high frequency, reducing the
achieved amplitude; the pack current oscillates at twice the flapping frequency) so that the trim
and battery logic can be tested in milliseconds and independently of the aeroelastic model.
Integration tests use the real solver.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

SEMISPAN_M = 0.6


def fake_solve_cycle(airspeed_m_s, body_angle_rad, flap_frequency_Hz, amplitude_rad, voltage_V,
                     mean_angle_rad=0.0, tail_angle_rad=0.0, ripple=0.8, n=64):
    """Closed-form stand-in returning a CycleResult-like namespace."""
    f, U = flap_frequency_Hz, airspeed_m_s
    # servo rate limit: plunge rate 2*pi*f*Phi capped by a voltage-dependent free speed
    omega_max = 2.2 * (voltage_V - 4.0)
    phi_ach = min(amplitude_rad, omega_max / (2 * np.pi * f)) if omega_max > 0 else 0.0
    feasible = phi_ach > 0.05
    A = 2 * SEMISPAN_M * np.cos(mean_angle_rad) * np.sin(phi_ach)
    st = f * A / U if U > 0 else np.inf
    lift = 0.12 * U**2 * body_angle_rad * 3.0 + 1.1 * (f * phi_ach) ** 2 * 0.55
    thrust = 0.35 * (f * A) ** 2
    drag = 0.012 * U**2 * (1 + 4 * body_angle_rad**2) + 0.002 * U**2 * abs(tail_angle_rad)
    t = np.arange(n) / (n * f)
    i_mean = 0.6 + 0.9 * (f * phi_ach) ** 2
    current = i_mean * (1 + ripple * np.sin(4 * np.pi * f * t))
    torque = 0.05 * (f * phi_ach) ** 2 * np.sin(2 * np.pi * f * t)
    return SimpleNamespace(
        lift_N=lift, thrust_N=thrust, drag_N=drag, achieved_amplitude_rad=phi_ach, strouhal=st,
        feasible=bool(feasible), converged=True, t_s=t, current_A=current,
        mean_current_A=float(np.mean(current)), mean_power_W=float(np.mean(current)) * voltage_V,
        torque_Nm=torque, phi_rad=phi_ach * np.sin(2 * np.pi * f * t),
        tip_deflection_m=np.zeros(n), bending_m=None)


def fake_solver(K2, ripple=0.8, calls=None):
    """``solve(point, voltage_V) -> CycleAverages`` built on the test double."""
    from fwav_ident.simulation.cyclecache import averages_from_result

    def solve(point, voltage_V):
        if calls is not None:
            calls.append((dict(point), voltage_V))
        return averages_from_result(fake_solve_cycle(voltage_V=voltage_V, ripple=ripple, **point), K2)

    return solve


def fake_points(X, voltage_V, tail_angle_rad=0.1, ripple=0.8, K2=1.3, extra_drag=0.0):
    """Vectorised points evaluator of the continuous trim on the same closed forms as
    :func:`fake_solve_cycle` (columns of ``X``: airspeed, body angle, frequency, amplitude)."""
    from fwav_ident.simulation.cyclecache import NUMERIC_FIELDS

    X = np.atleast_2d(np.asarray(X, dtype=float))
    U, th, f, amp = X.T
    omega_max = 2.2 * (voltage_V - 4.0)
    phi = np.minimum(amp, omega_max / (2 * np.pi * f)) if omega_max > 0 else np.zeros_like(amp)
    A = 2 * SEMISPAN_M * np.sin(phi)
    i_mean = 0.6 + 0.9 * (f * phi) ** 2
    out = {"lift_N": 0.12 * U**2 * th * 3.0 + 1.1 * (f * phi) ** 2 * 0.55,
           "thrust_N": 0.35 * (f * A) ** 2,
           "drag_N": 0.012 * U**2 * (1 + 4 * th**2) + 0.002 * U**2 * abs(tail_angle_rad)
           + extra_drag,
           "mean_current_A": i_mean, "mean_current_sq_A2": i_mean**2 * (1 + ripple**2 / 2),
           "rate_moment": i_mean**K2, "mean_power_W": i_mean * voltage_V, "strouhal": f * A / U,
           "achieved_amplitude_rad": phi, "torque_peak_Nm": 0.05 * (f * phi) ** 2}
    assert set(out) == set(NUMERIC_FIELDS)
    out["ok"] = phi > 0.05
    out["margin"] = np.where(out["ok"], phi / amp - 0.5, -1.0)
    return out
