"""Known-answer tests of the form quadratic-damping-motor (models/driveline_motor.py)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from fwav_ident.models import driveline as dl
from fwav_ident.models import driveline_motor as dm

K_S, K_T, R = 9.815e-3, 8.1e-4, 1.4
J_LOAD, J_M = 3.64e-7 + 1.846e-7, 5e-10  # wing 4 + gear, rotor (synth truths)
B_LOAD, B_M = 1e-6, 5e-9
B_AERO = float(dl.aero_damping(1.225, 0.0633, 0.020, 0.57, 3.4, 2))
N = 13.0
J_S = J_LOAD + N**2 * J_M


@pytest.mark.parametrize("a", [1e-3, 0.3, 1.0, 4.0, 30.0, 1e3])
def test_coulomb_describing_function_matches_adaptive_quadrature(a):
    ref = (
        4
        / np.pi
        * quad(
            lambda s: np.tanh(a * np.sin(s)) * np.sin(s),
            0,
            np.pi / 2,
            limit=400,
            epsabs=1e-15,
            epsrel=1e-13,
        )[0]
    )
    assert dm.coulomb_harmonic(a * 0.7, 0.7) == pytest.approx(ref, rel=1e-9)
    c, dc = dm.coulomb_harmonic(a, 1.0, derivative=True)
    h = 1e-6 * a
    assert dc == pytest.approx(
        (dm.coulomb_harmonic(a + h, 1.0) - dm.coulomb_harmonic(a - h, 1.0)) / (2 * h), rel=1e-5
    )


def test_coulomb_describing_function_limits():
    assert dm.coulomb_harmonic(1e4, 1e-2) == pytest.approx(4 / np.pi, rel=1e-9)  # sharp sign
    assert dm.coulomb_harmonic(0.0, 1.0) == 0.0


def test_without_motor_terms_the_form_is_the_default_one():
    w = 2 * np.pi * np.linspace(12, 30, 40)
    a0, l0 = dl.harmonic_response(w, 0.2, J_S, 6e-6, B_AERO, K_S, N, K_T)
    a1, l1 = dm.harmonic_response(w, 0.2, J_S, 6e-6, 0.0, 0.0, 1.0, B_AERO, K_S, N, K_T)
    np.testing.assert_allclose(a1, a0, rtol=1e-10)
    np.testing.assert_allclose(l1, l0, atol=1e-10)


def test_harmonic_balance_solves_the_amplitude_equation_and_inverts():
    w = 2 * np.pi * np.linspace(5, 60, 200)
    cur = np.linspace(0.01, 0.5, 200)
    Ns = np.linspace(5, 30, 200)
    js = dm.total_inertia(Ns, J_LOAD, J_M)
    amp, lag = dm.harmonic_response(w, cur, js, B_LOAD, B_M, 1e-5, 0.4, B_AERO, K_S, Ns, K_T)
    q = dm.damping_force_amplitude(w, amp, Ns, B_LOAD, B_M, 1e-5, 0.4, B_AERO)
    np.testing.assert_allclose(np.hypot(amp * (K_S - js * w**2), q), Ns * K_T * cur, rtol=1e-10)
    assert np.all((lag > 0) & (lag < np.pi))
    back = dm.current_for_amplitude(w, amp, js, B_LOAD, B_M, 1e-5, 0.4, B_AERO, K_S, Ns, K_T)
    np.testing.assert_allclose(back, cur, rtol=1e-10)
    eq = dm.equivalent_damping(w, amp, Ns, B_LOAD, B_M, 1e-5, 0.4, B_AERO)
    np.testing.assert_allclose(eq * w * amp, q, rtol=1e-12)


def _agreement(freqs, coulomb_fraction, current=0.3, multi=False):
    w = 2 * np.pi * np.asarray(freqs)
    t_c = coulomb_fraction * K_T * current
    eps = 0.02 * float(
        np.min(
            w * dm.harmonic_response(w, current, J_S, B_LOAD, B_M, t_c, 1.0, B_AERO, K_S, N, K_T)[0]
        )
    )
    args = (w, current, J_S, B_LOAD, B_M, t_c, eps, B_AERO, K_S, N, K_T)
    hb = dm.harmonic_response_multi(*args) if multi else dm.harmonic_response(*args)
    ti = dm.steady_response_integrated(*args)
    return np.abs(hb[0] / ti[0] - 1), np.degrees(np.abs(hb[1] - ti[1]))


def test_harmonic_balance_matches_time_integration_with_coulomb_across_resonance():
    """At the sweep ends and at the natural frequency (19.8 Hz), 1 % in amplitude and 2 deg in
    phase: the first-harmonic balance at a Coulomb torque of 8 % of the drive torque (the example
    sweeps' largest), the eight-harmonic balance at 45 %."""
    da, dp = _agreement([16.0, 19.8, 26.0], 0.08)
    assert da.max() < 0.01 and dp.max() < 2.0, (da, dp)
    da, dp = _agreement([16.0, 19.8, 26.0], 0.45, multi=True)
    assert da.max() < 0.01 and dp.max() < 2.0, (da, dp)


@pytest.mark.slow
@pytest.mark.parametrize(
    ("frac", "multi"),
    [
        (0.04, False),
        (0.08, False),
        (0.15, False),
        (0.25, False),
        (0.1, True),
        (0.3, True),
        (0.49, True),
    ],
)
def test_harmonic_balance_matches_time_integration_over_the_whole_sweep(frac, multi):
    da, dp = _agreement(np.arange(16.0, 26.01, 0.5), frac, multi=multi)
    assert da.max() < 0.01 and dp.max() < 2.0, (da, dp)


def test_first_harmonic_alone_misses_at_half_the_drive_torque():
    """The first harmonic alone is off by more than 1 % at a Coulomb torque of half the drive
    torque, which is why the fit switches to several harmonics above HB_COULOMB_VALIDITY."""
    da, _ = _agreement([16.0, 26.0], 0.5)
    assert da.max() > 0.01
    assert dm.HB_COULOMB_VALIDITY < 0.5


def test_multi_harmonic_balance_reduces_to_the_first_harmonic_for_a_linear_drive_line():
    w = 2 * np.pi * np.linspace(14, 28, 15)
    a1 = dm.harmonic_response(w, 0.2, J_S, 6e-6, 0.0, 0.0, 1.0, 0.0, K_S, N, K_T)
    am = dm.harmonic_response_multi(w, 0.2, J_S, 6e-6, 0.0, 0.0, 1.0, 0.0, K_S, N, K_T)
    np.testing.assert_allclose(am[0], a1[0], rtol=1e-9)
    np.testing.assert_allclose(am[1], a1[1], atol=1e-9)


@pytest.mark.parametrize("f_Hz", [17.0, 19.8, 24.0])
def test_energy_balance_over_an_integrated_cycle(f_Hz):
    """<V_m i> = copper + motor mechanical + load-side + aerodynamic losses, within 0.5 %."""
    w = 2 * np.pi * f_Hz
    t_c = 2e-5
    p = dm.integrated_cycle_powers(
        w, 0.25, J_S, B_LOAD, B_M, t_c, 0.5, B_AERO, K_S, N, K_T, R, n_points=4096
    )
    losses = p["P_copper"] + p["P_motor_viscous"] + p["P_motor_coulomb"] + p["P_load"] + p["P_aero"]
    assert p["P_el"][0] == pytest.approx(losses[0], rel=0.005)
    assert min(p["P_motor_coulomb"][0], p["P_motor_viscous"][0], p["P_load"][0]) > 0
    # the harmonic-balance bookkeeping at the same current agrees with the integrated cycle
    amp, _ = dm.harmonic_response(w, 0.25, J_S, B_LOAD, B_M, t_c, 0.5, B_AERO, K_S, N, K_T)
    hb = dm.cycle_powers(w, amp, 0.25, N, B_LOAD, B_M, t_c, 0.5, B_AERO, R)
    assert hb["P_el"] == pytest.approx(hb["P_copper"] + hb["P_friction"] + hb["P_aero"], rel=1e-12)
    assert hb["P_el"] == pytest.approx(p["P_el"][0], rel=0.01)


def test_voltage_amplitude_at_resonance_adds_resistive_and_back_emf_parts():
    w0 = np.sqrt(K_S / J_S)
    v = dm.voltage_amplitude(w0, 0.5, np.pi / 2, 0.2, N, K_T, R)
    assert v == pytest.approx(R * 0.2 + K_T * N * w0 * 0.5, rel=1e-12)
