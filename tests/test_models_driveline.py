"""Known-answer tests of the drive-line model (models/driveline.py, [ISMA2018], docs/equations.md section 4)."""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.models import driveline as dl

K_S = 9.815e-3        # docs/equations.md section 4.5
J0 = 2.691e-7
N, K_T, R = 13.0, 8.1e-4, 1.4
#: [ISMA2018, Tables 1-2]: (load inertia, published f0)
TABLES = {"beam1": (2.82e-7, 21.24), "beam2": (2.37e-7, 22.16), "beam3": (2.03e-7, 22.95),
          "wing1": (2.33e-7, 22.25), "wing2": (2.95e-7, 21.00), "wing3": (2.87e-7, 21.14),
          "wing4": (3.64e-7, 19.81), "wing5": (3.40e-7, 20.21)}
F_SWEEP = np.arange(16.0, 26.01, 0.5)

#: One parameter set per load type (B_aero from [ISMA2018]'s geometry, C_D of a 90 deg plate).
LOAD_TYPES = {
    "inertia_beam": dict(J_s=2.82e-7 + J0, B_l=5e-6, B_aero=0.0, current=0.05),
    "wing_2dof": dict(J_s=2.95e-7 + J0, B_l=6e-6,
                      B_aero=float(dl.aero_damping(1.225, 0.0684, 0.022, 0.57, 1.5, 2)), current=0.3),
    "wing_1dof": dict(J_s=3.64e-7 + J0, B_l=6e-6,
                      B_aero=float(dl.aero_damping(1.225, 0.0633, 0.020, 0.57, 3.4, 2)), current=0.3),
}


def test_tables_1_2_natural_frequencies_from_one_spring_and_drive_line_inertia():
    """D1: K_s and J0 of docs/equations.md section 4.5 reproduce all eight f0 of [ISMA2018] to <= 0.01 Hz."""
    for name, (j_l, f0) in TABLES.items():
        assert dl.natural_frequency(K_s=K_S, J_s=j_l + J0) == pytest.approx(f0, abs=0.01), name


def test_aero_damping_order_of_magnitude_and_units():
    """docs/equations.md section 4.2: R = 73.5 mm, c = 25 mm, r3 = 0.55, C_D = 3.4 gives ~2.5e-7 kg m^2 per wing."""
    b = dl.aero_damping(rho=1.225, R_w=0.0735, c_mean=0.025, r3_hat=0.55, C_D=3.4, n_wings=1)
    assert b == pytest.approx(2.5e-7, rel=0.05)
    assert dl.aero_damping(1.225, 0.0735, 0.025, 0.55, 3.4, 2) == pytest.approx(2 * b)
    assert dl.aero_damping(2.45, 0.0735, 0.025, 0.55, 3.4, 1) == pytest.approx(2 * b)  # rho restored


def test_harmonic_balance_is_exact_for_a_linear_drive_line():
    w = 2 * np.pi * F_SWEEP
    j, bl = 5.5e-7, 5e-6
    amp, lag = dl.harmonic_response(w, 0.1, j, bl, 0.0, K_S, N, K_T)
    h = N * K_T * 0.1 / (K_S - j * w**2 + 1j * w * bl)
    np.testing.assert_allclose(amp, np.abs(h), rtol=1e-12)
    np.testing.assert_allclose(lag, -np.angle(h), atol=1e-12)


def test_harmonic_balance_solves_the_amplitude_equation_and_inverts():
    p = LOAD_TYPES["wing_1dof"]
    w = 2 * np.pi * np.linspace(5, 60, 300)
    cur = np.linspace(0.01, 0.5, 300)
    amp, lag = dl.harmonic_response(w, cur, p["J_s"], p["B_l"], p["B_aero"], K_S, N, K_T)
    b_eq = dl.equivalent_damping(w, amp, p["B_l"], p["B_aero"])
    lhs = amp**2 * ((K_S - p["J_s"] * w**2) ** 2 + (w * b_eq) ** 2)
    np.testing.assert_allclose(lhs, (N * K_T * cur) ** 2, rtol=1e-10)
    assert np.all((lag > 0) & (lag < np.pi))
    back = dl.current_for_amplitude(w, amp, p["J_s"], p["B_l"], p["B_aero"], K_S, N, K_T)
    np.testing.assert_allclose(back, cur, rtol=1e-10)


def test_harmonic_balance_limits():
    amp, _ = dl.harmonic_response(2 * np.pi * 20.0, 0.0, 5e-7, 5e-6, 1e-7, K_S, N, K_T)
    assert amp == 0.0
    w0 = np.sqrt(K_S / 5e-7)
    amp, lag = dl.harmonic_response(w0, 0.1, 5e-7, 0.0, 0.0, K_S, N, K_T)
    assert np.isinf(amp)
    amp, lag = dl.harmonic_response(w0, 0.1, 5e-7, 0.0, 1e-7, K_S, N, K_T)  # aero damping only
    assert np.isfinite(amp) and lag == pytest.approx(np.pi / 2)


@pytest.mark.parametrize("load_type", list(LOAD_TYPES))
def test_harmonic_balance_matches_time_integration_across_the_sweep(load_type):
    """HB and solve_ivp agree within 1 % in amplitude over 16-26 Hz for each load type."""
    p = LOAD_TYPES[load_type]
    w = 2 * np.pi * F_SWEEP
    hb, _ = dl.harmonic_response(w, p["current"], p["J_s"], p["B_l"], p["B_aero"], K_S, N, K_T)
    ti, _ = dl.steady_response_integrated(w, p["current"], p["J_s"], p["B_l"], p["B_aero"], K_S, N, K_T)
    rel = np.abs(hb / ti - 1)
    assert rel.max() < 0.01, f"{load_type}: largest HB/integration difference {rel.max():.4%}"


@pytest.mark.parametrize("load_type", ["inertia_beam", "wing_1dof"])
def test_harmonic_balance_matches_simulate_from_rest(load_type):
    """The real-time solve_ivp (from rest, steady tail fitted) agrees with HB within 1 %."""
    p = LOAD_TYPES[load_type]
    for f in (17.0, 21.0, 25.0):
        w = 2 * np.pi * f
        t = np.arange(0, 2.5, 1e-3)
        out = dl.simulate(t, lambda tt, w=w: p["current"] * np.sin(w * tt), p["J_s"], p["B_l"],
                          p["B_aero"], K_S, N, K_T, R=R, rtol=1e-8)
        tail = t > 1.5
        A = np.column_stack([np.sin(w * t[tail]), np.cos(w * t[tail]), np.ones(tail.sum())])
        coef, *_ = np.linalg.lstsq(A, out["angle_rad"][tail], rcond=None)
        hb, _ = dl.harmonic_response(w, p["current"], p["J_s"], p["B_l"], p["B_aero"], K_S, N, K_T)
        assert np.hypot(*coef[:2]) == pytest.approx(hb, rel=0.01), f"{load_type} at {f} Hz"
        np.testing.assert_allclose(out["voltage_V"], R * out["current_A"] + K_T * N * out["speed_rad_s"])


def test_simulate_accepts_sampled_current():
    t = np.linspace(0, 0.2, 801)
    i = 0.1 * np.sin(2 * np.pi * 20 * t)
    a = dl.simulate(t, (t, i), 5e-7, 5e-6, 0.0, K_S, N, K_T)
    b = dl.simulate(t, lambda tt: 0.1 * np.sin(2 * np.pi * 20 * tt), 5e-7, 5e-6, 0.0, K_S, N, K_T)
    np.testing.assert_allclose(a["angle_rad"], b["angle_rad"], atol=1e-4 * np.abs(b["angle_rad"]).max())


def test_peak_lies_below_natural_frequency_and_matches_linear_formula():
    j, bl = 5.5e-7, 2e-5
    f_pk = dl.peak_frequency(0.1, j, bl, 0.0, K_S, N, K_T)
    assert f_pk == pytest.approx(float(dl.peak_frequency_linear(K_S, j, bl)), rel=1e-5)
    assert f_pk < float(dl.natural_frequency(K_S, j))
    p = LOAD_TYPES["wing_1dof"]
    f_pk_w = dl.peak_frequency(0.3, p["J_s"], p["B_l"], p["B_aero"], K_S, N, K_T)
    assert f_pk_w < float(dl.natural_frequency(K_S, p["J_s"]))
    assert np.isnan(dl.peak_frequency_linear(K_S, j, 2 * np.sqrt(K_S * j)))  # zeta = 1: no peak


def test_cycle_powers_balance():
    p = LOAD_TYPES["wing_1dof"]
    w = 2 * np.pi * 20.0
    amp, _ = dl.harmonic_response(w, 0.3, p["J_s"], p["B_l"], p["B_aero"], K_S, N, K_T)
    pw = dl.cycle_powers(w, amp, 0.3, p["B_l"], p["B_aero"], R)
    assert pw["P_el"] == pytest.approx(pw["P_copper"] + pw["P_friction"] + pw["P_aero"])
    assert pw["P_copper"] == pytest.approx(0.5 * R * 0.3**2)
    assert 0 < pw["efficiency"] < 1
