"""Known answers for the battery models (docs/model-forms.md section 3; docs/equations.md sections 3.1, 3.4)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import brentq

from fwav_ident.models import battery as rk
from fwav_ident.models import battery_alt as alt

Q = 0.37
PARAMS = {"K1": 0.012, "K2": 1.25, "tau_b": 25.0, "r0": 0.008}


def _loop(t, u, tau, x0=0.0):
    """Reference: the zero-order-hold recurrence, one sample at a time."""
    x = np.empty_like(t)
    x[0] = x0
    for k in range(t.size - 1):
        a = np.exp(-(t[k + 1] - t[k]) / tau)
        x[k + 1] = a * x[k] + (1 - a) * u[k]
    return x


# ----------------------------------------------------------------------------- OCV
@pytest.mark.parametrize("soc, expected", [(1.0, 4.103), (0.5, 3.803), (0.1, 3.675),
                                           (0.05, 3.516), (0.0, 2.654)])
def test_ocv_at_chen_coefficients_matches_equations_d10(soc, expected):
    assert rk.open_circuit_voltage(soc) == pytest.approx(expected, abs=1.5e-3)
    assert rk.open_circuit_voltage(soc, **rk.CHEN_OCV) == pytest.approx(expected, abs=1.5e-3)


def test_chen_ocv_reaches_3v_at_soc_0012():
    soc = brentq(lambda s: rk.open_circuit_voltage(s) - 3.0, 0.0, 0.1)
    assert soc == pytest.approx(0.012, abs=1e-3)


def test_ocv_is_vectorised():
    soc = np.linspace(0, 1, 11)
    v = rk.open_circuit_voltage(soc)
    assert v.shape == soc.shape
    assert np.all(np.diff(v) > 0)


# ----------------------------------------------------------------------------- rate term
def test_rate_term_is_odd_zero_at_rest_and_c_rate_normalised():
    i = np.array([-2.0, -0.1, 0.0, 0.1, 2.0])
    g = rk.rate_term(i, Q, 0.02, 1.3)
    np.testing.assert_allclose(g, -g[::-1])
    assert g[2] == 0.0
    assert rk.rate_term(Q, Q, 0.02, 1.3) == pytest.approx(0.02)          # K1 is the 1 C value
    # same C-rate, different capacity: same rate term
    assert rk.rate_term(3.0, 1.5, 0.02, 1.3) == pytest.approx(rk.rate_term(0.74, 0.37, 0.02, 1.3))


def test_cycle_mean_rate_term_differs_from_rate_term_of_mean_for_ripple():
    t = np.arange(0, 1.0, 1e-3)                                  # four whole 4 Hz cycles
    i = 3.0 * (1 + 0.35 * np.sin(2 * np.pi * 4 * t) + 0.45 * np.sin(4 * np.pi * 4 * t))
    g_of_mean = rk.rate_term(np.mean(i), Q, 0.012, 1.25)
    mean_of_g = rk.cycle_mean_rate_term(i, Q, 0.012, 1.25)
    assert mean_of_g > g_of_mean * 1.02                          # visible: about 4 % here
    assert rk.cycle_mean_rate_term(i, Q, 0.012, 1.0) == pytest.approx(
        rk.rate_term(np.mean(i), Q, 0.012, 1.0), rel=1e-9)       # linear: no difference


# ----------------------------------------------------------------------------- recurrence
def test_first_order_response_uniform_and_non_uniform_match_loop(rng):
    tu = np.arange(0, 200, 0.05)
    tn = np.cumsum(rng.uniform(0.01, 0.09, 4000))
    for t in (tu, tn):
        u = rng.normal(size=t.size)
        np.testing.assert_allclose(rk.first_order_response(t, u, 0.7, x0=0.3),
                                   _loop(t, u, 0.7, 0.3), atol=1e-10)


def test_first_order_response_step_is_exact_and_survives_long_logs(rng):
    t = np.sort(rng.uniform(0, 5000, 20000))                     # 5000 time constants
    t[0] = 0.0
    x = rk.first_order_response(t, np.ones_like(t), 1.0)
    assert np.all(np.isfinite(x))
    np.testing.assert_allclose(x, 1 - np.exp(-t), atol=1e-12)


def test_simulate_discharge_constant_current_closed_form():
    t = np.arange(0, 600.0, 0.05)
    i = np.full_like(t, 2.0)
    sim = rk.simulate_discharge(t, i, Q, 2, 1.0, **PARAMS)
    soc = 1 - 2.0 * t / (3600 * Q)
    g = rk.rate_term(2.0, Q, PARAMS["K1"], PARAMS["K2"])
    v_p = g * (1 - np.exp(-t / PARAMS["tau_b"]))
    np.testing.assert_allclose(sim["soc"], soc, atol=1e-12)
    np.testing.assert_allclose(sim["v_p"], v_p, atol=1e-12)
    v_cell = rk.open_circuit_voltage(soc) - PARAMS["r0"] / Q * 2.0 - v_p
    np.testing.assert_allclose(sim["v_cell_V"], v_cell, atol=1e-12)
    np.testing.assert_allclose(sim["v_pack_V"], 2 * v_cell)
    np.testing.assert_allclose(
        rk.terminal_voltage(sim["soc"], sim["v_p"], i, Q, 2, PARAMS["r0"]), sim["v_pack_V"])


def test_step_agrees_with_simulate_discharge_for_constant_current():
    t = np.linspace(0.0, 300.0, 6001)                             # 0.05 s grid, ends at 300 s
    sim = rk.simulate_discharge(t, np.full_like(t, 1.5), Q, 2, 1.0, **PARAMS)
    g = rk.rate_term(1.5, Q, PARAMS["K1"], PARAMS["K2"])
    soc, v_p = 1.0, 0.0
    for k in range(1, 31):                                        # 30 steps of 10 s
        soc, v_p = rk.step(soc, v_p, 10.0, 1.5, g, Q, PARAMS["tau_b"])
        j = 200 * k
        assert soc == pytest.approx(sim["soc"][j], abs=1e-12)
        assert v_p == pytest.approx(sim["v_p"][j], abs=1e-12)
    assert v_p > 0.9 * g * (1 - np.exp(-300.0 / PARAMS["tau_b"]))


def test_step_with_cycle_mean_rate_term_tracks_rippled_simulation():
    """The mission fast path: steps of whole flap cycles with <i> and <g(i)> (docs/model-forms.md section 5)."""
    fs, f, mean_A = 400.0, 4.0, 3.0
    t = np.arange(0, 120.0, 1 / fs)
    i = mean_A * (1 + 0.35 * np.sin(2 * np.pi * f * t) + 0.45 * np.sin(4 * np.pi * f * t))
    sim = rk.simulate_discharge(t, i, Q, 2, 1.0, **PARAMS)
    cyc = i[: int(fs / f)]
    g_mean = rk.cycle_mean_rate_term(cyc, Q, PARAMS["K1"], PARAMS["K2"])
    g_naive = rk.rate_term(np.mean(cyc), Q, PARAMS["K1"], PARAMS["K2"])
    soc, vp_fast, vp_naive = 1.0, 0.0, 0.0
    for _ in range(int(120.0 * f)):
        soc, vp_fast = rk.step(soc, vp_fast, 1 / f, np.mean(cyc), g_mean, Q, PARAMS["tau_b"])
        _, vp_naive = rk.step(1.0, vp_naive, 1 / f, np.mean(cyc), g_naive, Q, PARAMS["tau_b"])
    vp_end = np.mean(sim["v_p"][-int(fs / f):])
    assert soc == pytest.approx(sim["soc"][-1], abs=1e-4)
    assert vp_fast == pytest.approx(vp_end, rel=2e-3)
    assert abs(vp_naive - vp_end) > 10 * abs(vp_fast - vp_end)    # g(<i>) is visibly wrong


def test_time_to_cutoff_interpolates_and_reports_never():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    assert rk.time_to_cutoff(t, [4.0, 3.5, 2.5, 2.0], 3.0) == pytest.approx(1.5)
    assert np.isnan(rk.time_to_cutoff(t, [4.0, 3.9, 3.8, 3.7], 3.0))
    assert rk.time_to_cutoff(t, [2.9, 3.5, 2.5, 2.0], 3.0) == 0.0


def test_constant_current_time_to_cutoff_pure_ocv_closed_form():
    soc_star = brentq(lambda s: rk.open_circuit_voltage(s) - 3.0, 0.0, 0.2)
    expected = (1 - soc_star) * 3600 * Q / 0.37
    got = rk.constant_current_time_to_cutoff(0.37, Q, 1.0, 0.0, 1.0, 10.0, 0.0, dt_s=0.5)
    assert got == pytest.approx(expected, abs=0.5)
    loaded = rk.constant_current_time_to_cutoff(0.37 * 5, Q, 1.0, **PARAMS)
    assert loaded < expected / 5                                  # rate derating


# ----------------------------------------------------------------------------- KiBaM
def test_kibam_constant_current_height_difference_and_recovery():
    c, k = 0.6, 1e-3
    t = np.arange(0, 2000.0, 0.5)
    i = np.where(t < 600.0, 1.0, 0.0)
    soc, h1 = alt.available_state_of_charge(t, i, Q, 1.0, c, k)
    tau = alt.kibam_time_constant(c, k)
    on = t < 600.0
    delta_ss = (1 - c) * 1.0 / (3600 * Q * k)
    delta = delta_ss * (1 - np.exp(-t[on] / tau))
    np.testing.assert_allclose(soc[on] - h1[on], (1 - c) * delta, atol=1e-12)
    d600 = delta_ss * (1 - np.exp(-600.0 / tau))                  # rest: the wells level out
    np.testing.assert_allclose(soc[~on] - h1[~on],
                               (1 - c) * d600 * np.exp(-(t[~on] - 600.0) / tau), atol=1e-12)
    sim = alt.simulate_discharge_kibam(t, i, Q, 2, 1.0, c, k, 0.01)
    assert sim["v_pack_V"][-1] > sim["v_pack_V"][np.flatnonzero(on)[-1]]   # voltage recovers


def test_kibam_reduces_to_coulomb_counting_with_fast_valve():
    t = np.arange(0, 500.0, 1.0)
    i = np.full_like(t, 1.0)
    soc, h1 = alt.available_state_of_charge(t, i, Q, 1.0, 0.5, 10.0)
    np.testing.assert_allclose(h1, soc, atol=1e-4)


# ----------------------------------------------------------------------------- two-RC
def test_two_rc_step_response_closed_form():
    t = np.arange(0, 900.0, 0.5)
    i = np.full_like(t, 0.74)                                    # 2 C
    p = {"r0": 0.01, "r_ts": 0.006, "tau_ts": 30.0, "r_tl": 0.004, "tau_tl": 220.0}
    sim = alt.simulate_discharge_two_rc(t, i, Q, 2, 1.0, **p)
    drop = (p["r0"] + p["r_ts"] * (1 - np.exp(-t / 30.0))
            + p["r_tl"] * (1 - np.exp(-t / 220.0))) * 0.74 / Q
    np.testing.assert_allclose(sim["v_cell_V"], rk.open_circuit_voltage(sim["soc"]) - drop,
                               atol=1e-12)


def test_simulate_form_dispatches_and_rejects_unknown_forms():
    t = np.arange(0, 100.0, 1.0)
    i = np.full_like(t, 1.0)
    params = {**PARAMS, **rk.CHEN_OCV, "c": 0.6, "k": 1e-3}
    np.testing.assert_allclose(alt.simulate_form("rate-kernel", t, i, Q, 2, 1.0, **params)["v_pack_V"],
                               rk.simulate_discharge(t, i, Q, 2, 1.0, **PARAMS)["v_pack_V"])
    assert "soc_available" in alt.simulate_form("kibam", t, i, Q, 2, 1.0, **params)
    with pytest.raises(ValueError, match="unknown battery form 'peukert'"):
        alt.simulate_form("peukert", t, i, Q, 2, 1.0, **params)
