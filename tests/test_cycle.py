"""Converged flapping cycle (models/cycle.py): actuator feasibility, current law, Strouhal,
bench mode, crank-rocker drive and the vehicle config."""

from __future__ import annotations

import json
from dataclasses import replace

import jsonschema
import numpy as np
import pytest
import yaml

from conftest import REPO
from fwav_ident.exceptions import ConfigError
from fwav_ident.models import kinematics
from fwav_ident.models.cycle import (
    CycleInput,
    cycle_options_from_config,
    resolve_options,
    solve_cycle,
)
from fwav_ident.models.geartrain import acceleration_power
from fwav_ident.models.servo import stall_torque
from fwav_ident.vehicle_config import empty_weight_N, wing_from_config

VEHICLE = yaml.safe_load((REPO / "config" / "vehicle.yaml").read_text())
SCHEMA = json.loads((REPO / "src" / "fwav_ident" / "schemas" / "config_vehicle.json").read_text())
SERVO = {"a0": -1.02, "a1": 0.42, "b0": -18.3, "b1": 5.25, "i0": 0.35, "k_tau": 0.45}
GEARTRAIN = {"p0": 0.12, "p1": 2.0e-3, "p2": 1.5e-5}
FLIGHT_TEST = CycleInput(airspeed_m_s=5.0, body_angle_rad=0.35, flap_frequency_Hz=4.0,
                         amplitude_rad=0.4, voltage_V=7.8)


def _options(**kw):
    return cycle_options_from_config(VEHICLE, **kw)


@pytest.fixture(scope="module")
def wing_c():
    return wing_from_config("C", VEHICLE)


@pytest.fixture(scope="module")
def nominal(wing_c):
    return solve_cycle(FLIGHT_TEST, wing_c, SERVO, GEARTRAIN, _options(structure="fd"))


def test_nominal_cycle_converges_and_follows_command(nominal):
    assert nominal.converged and nominal.feasible
    assert nominal.achieved_amplitude_rad == pytest.approx(0.4, rel=1e-3)
    assert nominal.saturated_fraction == 0.0
    assert nominal.lift_N > 0 and np.isfinite(nominal.thrust_N)


@pytest.mark.parametrize("structure", ["rigid", "fd"])
def test_weak_servo_reduces_amplitude_within_bandwidth(wing_c, structure):
    # stall torque 0.96 N m and free speed 10.6 rad/s at 7.8 V (command peaks at 10 rad/s)
    weak = {**SERVO, "a0": -0.6, "a1": 0.2, "b0": -5.0, "b1": 2.0}
    res = solve_cycle(FLIGHT_TEST, wing_c, weak, GEARTRAIN, _options(structure=structure))
    strong = solve_cycle(FLIGHT_TEST, wing_c, SERVO, GEARTRAIN, _options(structure=structure))
    assert res.converged
    assert res.achieved_amplitude_rad < 0.9 * strong.achieved_amplitude_rad
    assert res.saturated_fraction > 0.05
    tau_s = float(stall_torque(FLIGHT_TEST.voltage_V, weak["a0"], weak["a1"]))
    # required torque never exceeds the torque available at the achieved speed
    assert np.all(np.abs(res.torque_Nm) <= res.torque_available_Nm + 0.02 * tau_s)
    assert np.all(np.abs(res.servo_torque_Nm) <= res.torque_available_Nm * (1 + 1e-12))
    assert np.max(np.abs(res.torque_Nm)) < tau_s


def test_pack_current_follows_servo_current_law(nominal):
    dt = nominal.t_s[1] - nominal.t_s[0]
    phi_ddot = kinematics.periodic_second_derivative(nominal.phi_rad, dt)
    p_acc = acceleration_power(phi_ddot, GEARTRAIN["p0"], GEARTRAIN["p1"], GEARTRAIN["p2"])
    per_servo = (SERVO["i0"] + np.abs(nominal.torque_Nm) / SERVO["k_tau"]
                 + p_acc / FLIGHT_TEST.voltage_V)
    np.testing.assert_allclose(nominal.current_A, 2 * per_servo, rtol=1e-12)
    assert nominal.mean_current_A == pytest.approx(np.mean(nominal.current_A), rel=1e-12)
    assert nominal.mean_power_W == pytest.approx(FLIGHT_TEST.voltage_V * nominal.mean_current_A,
                                                 rel=1e-12)
    assert np.min(nominal.current_A) >= 2 * SERVO["i0"]


def test_strouhal_uses_achieved_amplitude(nominal, wing_c):
    amp = 0.5 * np.ptp(nominal.phi_rad)
    mean = 0.5 * (nominal.phi_rad.max() + nominal.phi_rad.min())
    expected = 4.0 * 2 * wing_c.semispan_m * np.cos(mean) * np.sin(amp) / 5.0
    assert nominal.strouhal == pytest.approx(expected, rel=1e-12)


def test_energy_balance_electrical_power_covers_the_shaft_power(nominal):
    # First law at the servo: the pack delivers at least the mechanical power the servos put into
    # the wings (the rest is copper, idle and geartrain loss), and a thrust-producing wing takes
    # power from the servo over a cycle. Fails if the torque or current bookkeeping has a sign or
    # a per-servo/pack factor wrong.
    assert nominal.thrust_N > 0
    assert nominal.mean_shaft_power_W > 0
    assert nominal.mean_power_W > nominal.mean_shaft_power_W
    # the idle draw alone is n_servos * i0 * V: the difference must at least cover it
    idle = nominal.info["n_servos"] * SERVO["i0"] * nominal.info["voltage_V"]
    assert nominal.mean_power_W - nominal.mean_shaft_power_W > idle
    # independent quadrature of the shaft power: the trapezoid rule over one period of
    # torque x stroke rate (the model takes the rectangle mean; both converge to the same integral)
    t = np.append(nominal.t_s, nominal.t_s[-1] + (nominal.t_s[1] - nominal.t_s[0]))
    p = np.append(nominal.torque_Nm * nominal.phi_dot_rad_s,
                  nominal.torque_Nm[0] * nominal.phi_dot_rad_s[0])
    shaft = nominal.info["n_servos"] * np.trapezoid(p, t) / (t[-1] - t[0])
    assert shaft == pytest.approx(nominal.mean_shaft_power_W, rel=1e-2)


def test_tail_and_body_drag_scale_with_dynamic_pressure(wing_c):
    # tail drag and body parasite drag are dynamic pressure times a constant area coefficient at
    # a fixed incidence: doubling the airspeed quadruples them (independent of the flapping)
    opts = _options(structure="rigid")
    slow = solve_cycle(FLIGHT_TEST, wing_c, SERVO, GEARTRAIN, opts)
    fast = solve_cycle(replace(FLIGHT_TEST, airspeed_m_s=2 * FLIGHT_TEST.airspeed_m_s), wing_c,
                       SERVO, GEARTRAIN, opts)
    assert slow.drag_N > 0
    assert fast.drag_N / slow.drag_N == pytest.approx(4.0, rel=1e-9)


def test_bench_mode_has_no_forward_speed(wing_c):
    res = solve_cycle(FLIGHT_TEST, wing_c, SERVO, GEARTRAIN, _options(mode="bench"))
    assert res.converged
    assert np.isnan(res.strouhal)
    assert res.drag_N == 0.0 and res.lift_tail_N == 0.0
    assert res.mean_current_A > 2 * SERVO["i0"]


def test_crank_rocker_keeps_amplitude_and_slows_down(wing_c):
    weak = {**SERVO, "a0": -0.6, "a1": 0.2, "b0": -5.0, "b1": 2.0}
    res = solve_cycle(FLIGHT_TEST, wing_c, weak, GEARTRAIN,
                      _options(structure="rigid", drive="crank-rocker"))
    assert res.achieved_amplitude_rad == pytest.approx(0.4, rel=1e-2)
    assert res.achieved_frequency_Hz < 0.95 * FLIGHT_TEST.flap_frequency_Hz


def test_vehicle_config_is_valid_and_strict():
    jsonschema.validate(VEHICLE, SCHEMA)
    bad = yaml.safe_load((REPO / "config" / "vehicle.yaml").read_text())
    bad["vehicle"]["wings"]["C"]["semispan"] = 0.5
    with pytest.raises(jsonschema.ValidationError, match="semispan"):
        jsonschema.validate(bad, SCHEMA)


def test_wings_grow_from_a_to_d_and_c_sets_the_baseline_weight():
    wings = [wing_from_config(n, VEHICLE) for n in "ABCD"]
    assert all(a.area_m2 < b.area_m2 for a, b in zip(wings, wings[1:], strict=False))
    assert empty_weight_N(wings[2], VEHICLE) == pytest.approx(2.65)
    assert empty_weight_N(wings[0], VEHICLE) < 2.65 < empty_weight_N(wings[3], VEHICLE)


def test_bad_names_are_reported():
    with pytest.raises(ConfigError, match="no wing 'E'"):
        wing_from_config("E", VEHICLE)
    with pytest.raises(ConfigError, match="structure='beam'"):
        resolve_options({"structure": "beam"})
    with pytest.raises(ConfigError, match="unknown keys"):
        resolve_options({"n_strip": 8})
    wing = wing_from_config("C", VEHICLE)
    with pytest.raises(ValueError, match="airspeed_m_s = 0.0"):
        solve_cycle(CycleInput(0.0, 0.35, 4.0, 0.4, 7.8), wing, SERVO, GEARTRAIN, _options())


def test_diverging_aeroelastic_iteration_is_reported_not_raised(wing_c):
    """Far outside the trade space (10 m/s, 6.4 Hz) the soft wing's iteration diverges (stall
    flutter of the torsion): the cycle says so instead of overflowing."""
    inp = CycleInput(airspeed_m_s=9.77, body_angle_rad=0.46, flap_frequency_Hz=6.42,
                     amplitude_rad=0.65, voltage_V=7.35)
    res = solve_cycle(inp, wing_c, SERVO, GEARTRAIN, _options(structure="fd"))
    assert res.info["diverged"]
    assert not res.converged and not res.feasible
    assert np.isfinite(res.lift_N) and np.all(np.isfinite(res.current_A))
