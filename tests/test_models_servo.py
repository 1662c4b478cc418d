"""Servo and geartrain models: closed forms, inverses and the paper's check numbers."""

from __future__ import annotations

import numpy as np
import pytest

from fwav_ident.models import geartrain, servo

# docs/equations.md section 1.2 / D8: omega_0 = 25.8 rad/s at 8.4 V and 13.2 rad/s at 6.0 V
B1 = (25.8 - 13.2) / (8.4 - 6.0)
B0 = 25.8 - B1 * 8.4
P = {"a0": -1.02, "a1": 0.42, "b0": B0, "b1": B1}
I0, K_TAU = 0.35, 0.45


def test_linear_in_voltage():
    v = np.array([6.0, 7.2, 8.4])
    np.testing.assert_allclose(servo.stall_torque(v, 0.1, 0.3), 0.1 + 0.3 * v)
    np.testing.assert_allclose(servo.free_speed(v, B0, B1), [13.2, 19.5, 25.8], rtol=1e-12)


def test_available_torque_ends_and_sign():
    v = 7.4
    ts = servo.stall_torque(v, P["a0"], P["a1"])
    w0 = servo.free_speed(v, P["b0"], P["b1"])
    assert servo.available_torque(0.0, v, **P) == pytest.approx(ts)
    assert servo.available_torque(w0, v, **P) == pytest.approx(0.0, abs=1e-12)
    assert servo.available_torque(1.5 * w0, v, **P) == 0.0
    assert servo.available_torque(-0.5 * w0, v, **P) == pytest.approx(0.5 * ts)


def test_below_validity_gives_zero():
    # omega_0 <= 0 below about 3.5 V
    assert servo.available_torque(1.0, 3.0, **P) == 0.0
    assert servo.max_speed(0.1, 3.0, **P) == 0.0


def test_max_speed_inverts_available_torque(rng):
    v = rng.uniform(6.0, 8.4, 200)
    w = rng.uniform(0.0, 1.0, 200) * servo.free_speed(v, P["b0"], P["b1"])
    tau = servo.available_torque(w, v, **P)
    np.testing.assert_allclose(servo.max_speed(tau, v, **P), w, rtol=1e-10, atol=1e-10)


def test_max_speed_clipped_beyond_stall():
    ts = servo.stall_torque(7.4, P["a0"], P["a1"])
    np.testing.assert_array_equal(servo.max_speed([ts, 2 * ts, -2 * ts], 7.4, **P), 0.0)


def test_current_power_efficiency():
    tau, w, v = 0.9, 10.0, 7.4
    i = servo.supply_current(tau, I0, K_TAU)
    assert i == pytest.approx(I0 + tau / K_TAU)
    assert servo.supply_current(-tau, I0, K_TAU) == pytest.approx(i)
    assert servo.output_power(tau, w) == pytest.approx(9.0)
    assert servo.efficiency(tau, w, v, I0, K_TAU) == pytest.approx(9.0 / (v * i))
    assert np.isnan(servo.efficiency(tau, w, 0.0, I0, K_TAU))


@pytest.mark.parametrize("voltage", [6.0, 7.4, 8.4])
def test_optimum_speeds_match_brute_force(voltage):
    w0 = servo.free_speed(voltage, P["b0"], P["b1"])
    w = np.linspace(0.0, w0, 200001)
    tau = servo.available_torque(w, voltage, **P)
    eta = servo.efficiency(tau, w, voltage, I0, K_TAU)
    w_p, w_e = servo.optimum_speeds(voltage, **P, i0=I0, k_tau=K_TAU)
    assert w_p == pytest.approx(w[np.argmax(servo.output_power(tau, w))], abs=2e-4)
    assert w_e == pytest.approx(w[np.nanargmax(eta)], abs=2e-4)


def test_optimum_power_speed_reproduces_paper_drift():
    """[Roberts2019, sec. Actuator model]: 12.9 -> 6.6 rad/s between 8.4 and 6.0 V
    (docs/equations.md section 11, check D8)."""
    w_p, _ = servo.optimum_speeds(np.array([8.4, 6.0]), **P, i0=I0, k_tau=K_TAU)
    np.testing.assert_allclose(w_p, [12.9, 6.6], atol=1e-9)


def test_efficiency_optimum_approximation_for_small_i0():
    """docs/equations.md section 1.2: omega_eta/omega_0 ~ 1 - sqrt(i0/I_s) when i0 << I_s."""
    i0 = 0.01
    ts = servo.stall_torque(8.4, P["a0"], P["a1"])
    i_s = i0 + ts / K_TAU
    _, w_e = servo.optimum_speeds(8.4, **P, i0=i0, k_tau=K_TAU)
    ratio = w_e / servo.free_speed(8.4, P["b0"], P["b1"])
    assert ratio == pytest.approx(1 - np.sqrt(i0 / i_s), abs=0.01)
    assert ratio == pytest.approx(1 / (1 + np.sqrt(i0 / i_s)), rel=1e-12)


def test_optimum_speeds_nan_outside_validity():
    w_p, w_e = servo.optimum_speeds(3.0, **P, i0=I0, k_tau=K_TAU)
    assert np.isnan(w_p) and np.isnan(w_e)


def test_no_load_current_voltage_form():
    assert servo.no_load_current(servo.V_REF_DEFAULT, 0.3, 0.05) == pytest.approx(0.3)
    assert servo.no_load_current(8.4, 0.3, 0.05) == pytest.approx(0.35)
    i0v = servo.no_load_current(np.array([6.0, 8.4]), 0.3, 0.05)
    _, w_e = servo.optimum_speeds(np.array([6.0, 8.4]), **P, i0=i0v, k_tau=K_TAU)
    _, w_e_const = servo.optimum_speeds(np.array([6.0, 8.4]), **P, i0=0.3, k_tau=K_TAU)
    assert w_e[0] > w_e_const[0] and w_e[1] < w_e_const[1]  # lower i0 at 6 V moves the optimum up


def test_parameter_units_cover_forms():
    assert list(servo.PARAMETER_UNITS) == list(servo.FORMS)
    assert set(servo.PARAMETER_UNITS["linear-bandwidth"]) == {"a0", "a1", "b0", "b1", "i0", "k_tau"}


def test_acceleration_power():
    a = np.array([-200.0, 0.0, 50.0, 200.0])
    p = geartrain.acceleration_power(a, p0=0.5, p1=0.01, p2=1e-4)
    np.testing.assert_allclose(p, [0.5 + 2 + 4, 0.5, 0.5 + 0.5 + 0.25, 0.5 + 2 + 4])
