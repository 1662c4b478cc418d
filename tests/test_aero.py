"""Strip aerodynamics against closed-form limits (tests of models/aero.py)."""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.models import aero
from fwav_ident.models.cycle import CycleInput, solve_cycle
from fwav_ident.models.wing import Wing

RHO, NU = 1.225, 1.5e-5
STRONG_SERVO = {"a0": 50.0, "a1": 0.0, "b0": 500.0, "b1": 0.0, "i0": 0.3, "k_tau": 0.5}
NO_GEARTRAIN = {"p0": 0.0, "p1": 0.0, "p2": 0.0}


def _steady_wing_lift_coefficient(alpha, aspect_ratio, chord=0.2, airspeed=5.0):
    """C_L of a rigid rectangular flat plate in steady attached flow, from the strip functions."""
    semispan = 0.5 * aspect_ratio * chord
    n_s = 20
    y = (np.arange(n_s) + 0.5) * semispan / n_s
    c = np.full(n_s, chord)
    zeros = np.zeros((1, n_s))
    theta = np.full((1, n_s), alpha)
    kin = dict(h_dot=zeros, theta=theta, theta_dot=zeros, theta_ddot=zeros, theta_a=alpha,
               chord=c, airspeed=airspeed, alpha0=0.0, theta_bar=0.0)
    flow = aero.strip_inflow(h_ddot=zeros, omega=0.0, aspect_ratio=aspect_ratio, **kin)
    x = aero.gk_quasi_steady(flow["alpha_e"], 20.0, np.deg2rad(20.0))
    f = aero.strip_forces(flow, x, rho=RHO, nu=NU, eta_s=0.98, cm_ac=0.0,
                          elastic_axis=0.25 * c, **kin)
    lift = 2.0 * np.sum(f["lift"]) * semispan / n_s
    return lift / (0.5 * RHO * airspeed**2 * 2 * semispan * chord), y


@pytest.mark.parametrize("aspect_ratio", [3.0, 5.5, 8.0])
def test_flat_plate_lift_slope_is_finite_wing_slope(aspect_ratio):
    alpha = np.deg2rad(1.0)
    cl, _ = _steady_wing_lift_coefficient(alpha, aspect_ratio)
    expected = 2 * np.pi * aspect_ratio / (2 + aspect_ratio)
    assert cl / alpha == pytest.approx(expected, rel=0.02)


def test_cycle_at_zero_amplitude_gives_finite_wing_slope():
    """The whole cycle pipeline (two wings, cos(phi), GK state) in steady attached flow."""
    wing = Wing("flat", semispan_m=0.5, root_chord_m=0.2, tip_chord_m=0.2, mass_kg=0.01,
                EI_root_Nm2=1.0, GJ_Nm2=0.1)
    alpha = np.deg2rad(1.0)
    inp = CycleInput(airspeed_m_s=5.0, body_angle_rad=alpha, flap_frequency_Hz=0.01,
                     amplitude_rad=0.0, voltage_V=7.4)
    res = solve_cycle(inp, wing, STRONG_SERVO, NO_GEARTRAIN,
                      {"structure": "rigid", "tail": {"area_m2": 0.0, "cf": 0.0},
                       "aero": {"alpha0_rad": 0.0}, "n_steps": 16})
    cl = res.lift_wings_N / (0.5 * RHO * 25.0 * 2 * wing.area_m2)
    ar = wing.aspect_ratio
    assert res.converged
    assert cl / alpha == pytest.approx(2 * np.pi * ar / (2 + ar), rel=0.02)


def test_pure_plunge_thrust_matches_quasi_steady_suction():
    """Slow plunge of a flat plate at zero incidence: mean thrust = suction - friction."""
    chord, airspeed, ar = 0.2, 5.0, 6.0
    k = 0.01
    omega = 2 * airspeed * k / chord
    plunge_speed = 0.15 * airspeed                     # 8.5 deg peak induced angle: attached
    n_t = 256
    t = np.arange(n_t) * 2 * np.pi / omega / n_t
    h_dot = (plunge_speed * np.cos(omega * t))[:, None]
    h_ddot = (-plunge_speed * omega * np.sin(omega * t))[:, None]
    zeros = np.zeros_like(h_dot)
    c = np.array([chord])
    kin = dict(h_dot=h_dot, theta=zeros, theta_dot=zeros, theta_ddot=zeros, theta_a=0.0,
               chord=c, airspeed=airspeed, alpha0=0.0, theta_bar=0.0)
    flow = aero.strip_inflow(h_ddot=h_ddot, omega=omega, aspect_ratio=ar, **kin)
    dt = t[1] - t[0]
    x = aero.gk_periodic(flow["alpha_e"], np.gradient(flow["alpha_e"], dt, axis=0), flow["V_e"],
                         c, dt, 20.0, np.deg2rad(20.0), 3.0, 1.0)
    eta_s = 0.9
    f = aero.strip_forces(flow, x, rho=RHO, nu=NU, eta_s=eta_s, cm_ac=0.0,
                          elastic_axis=0.25 * c, **kin)
    fin = ar / (2 + ar)
    suction = eta_s * np.pi * RHO * chord * fin**2 * plunge_speed**2 / 2
    friction = aero.skin_friction_coefficient(airspeed * chord / NU) * 0.5 * RHO * airspeed**2 * chord
    assert np.mean(f["thrust"]) == pytest.approx(suction - friction, rel=0.02)
    assert suction > 2 * friction                       # the check is not dominated by friction


def test_goman_khrabrov_relaxes_to_quasi_steady_for_slow_motion():
    n_t, chord, speed = 200, np.array([0.2]), 5.0
    a1, a_star = 20.0, np.deg2rad(20.0)

    def run(period):
        t = np.arange(n_t) * period / n_t
        alpha = (0.35 + 0.2 * np.sin(2 * np.pi * t / period))[:, None]
        alpha_dot = (0.2 * 2 * np.pi / period * np.cos(2 * np.pi * t / period))[:, None]
        x = aero.gk_periodic(alpha, alpha_dot, np.full_like(alpha, speed), chord, period / n_t,
                             a1, a_star, 3.0, 1.0)
        return x, aero.gk_quasi_steady(alpha, a1, a_star)

    x_slow, x0_slow = run(period=2000.0)         # tau1 = 0.12 s << period
    x_mid, x0_mid = run(period=200.0)
    err_slow = np.max(np.abs(x_slow - x0_slow))
    assert err_slow < 2e-3
    # the residual is the first-order lag (tau1 + tau2) dx0/dt, so it scales with 1/period
    assert np.max(np.abs(x_mid - x0_mid)) / err_slow == pytest.approx(10.0, rel=0.1)
    x_fast, x0_fast = run(period=0.25)           # 4 Hz: strong hysteresis
    assert np.max(np.abs(x_fast - x0_fast)) > 0.05


def test_tail_flat_plate_at_right_angle():
    lift, drag = aero.tail_forces(airspeed=5.0, incidence=np.pi / 2, area=0.04, rho=RHO,
                                  cd_crossflow=1.98, cf=0.01)
    q_s = 0.5 * RHO * 25.0 * 0.04
    assert drag == pytest.approx(q_s * (1.98 + 0.01), rel=1e-9)
    assert abs(lift) < 1e-9 * q_s
    with pytest.raises(ValueError, match="tail model"):
        aero.tail_forces(airspeed=5.0, incidence=0.1, area=0.04, rho=RHO, cd_crossflow=1.98,
                         cf=0.01, model="bogus")


def test_lift_deficiency_limits():
    F, G = aero.lift_deficiency(0.2, 0.0, 5.0, 6.0)          # steady
    assert F == pytest.approx(1.0)
    c1, _ = aero.jones_coefficients(6.0)
    F0, G0 = aero.lift_deficiency(0.2, 25.0, 0.0, 6.0)       # bench: k -> infinity
    assert F0 == pytest.approx(1.0 - c1)
    assert G0 == 0.0


@pytest.mark.parametrize("axis_frac", [0.0, 0.25, 0.75])
def test_pitch_rate_moves_three_quarter_chord_about_the_pitch_axis(axis_frac):
    """Pure pitch rate about an axis at x_ea: the 3/4-chord normal velocity is (0.75 c - x_ea)
    theta_dot; pitching about the 3/4-chord point itself induces none."""
    c = np.array([0.2])
    one, zero = np.ones((1, 1)), np.zeros((1, 1))
    flow = aero.strip_inflow(h_dot=zero, h_ddot=zero, theta=0.1 * one, theta_dot=2.0 * one,
                             theta_ddot=3.0 * one, theta_a=0.1, chord=c, airspeed=5.0, omega=0.0,
                             aspect_ratio=6.0, alpha0=0.0, theta_bar=0.1,
                             elastic_axis=axis_frac * c)
    lever = (0.75 - axis_frac) * 0.2
    assert flow["v_alpha"][0, 0] == pytest.approx(lever * 2.0, abs=1e-12)
    assert flow["v_alpha_dot"][0, 0] == pytest.approx(lever * 3.0 + 5.0 * 2.0, abs=1e-12)
