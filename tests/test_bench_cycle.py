"""Prescribed-stroke cycle and root reaction of a wing pair on a load cell (models/bench.py)."""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
import yaml

from fwav_ident.models.bench import inertial_root_force, solve_prescribed
from fwav_ident.models.cycle import cycle_options_from_config
from fwav_ident.vehicle_config import wing_from_config

CFG = yaml.safe_load((Path(__file__).resolve().parents[1] / "config" / "vehicle.yaml").read_text())


def _first_moment(w):
    """Closed form of int_0^R m(y) y dy for the linear taper, m = mass c(y) / area. [kg m]"""
    c0, c1, r = w.root_chord_m, w.tip_chord_m, w.semispan_m
    return w.mass_kg / w.area_m2 * (c0 * r**2 / 2 + (c1 - c0) * r**2 / 3)


def test_rigid_wing_in_vacuum_reaction_is_the_analytic_inertial_force():
    w = wing_from_config("C", CFG)
    opt = cycle_options_from_config(CFG, structure="rigid", n_strips=64, n_steps=128)
    opt["aero"] = {**opt["aero"], "rho_kg_m3": 1e-12}
    f, amp, mean, mount = 4.0, 0.5, 0.1, 0.3
    res, rr = solve_prescribed(0.0, mount, f, amp, w, mean_rad=mean, options=opt)
    assert res.converged
    om = 2 * np.pi * f
    t = rr.t_s
    phi = mean + amp * np.sin(om * t)
    pd_ = amp * om * np.cos(om * t)
    pdd = -amp * om**2 * np.sin(om * t)
    np.testing.assert_allclose(rr.phi_rad, phi, atol=1e-12)
    fz = -2 * _first_moment(w) * (pdd * np.cos(phi) - pd_**2 * np.sin(phi))
    scale = np.max(np.abs(fz))
    assert scale > 1.0   # about 3 N: as large as the aerodynamic lift at these dwells
    np.testing.assert_allclose(rr.lift_N, fz * np.cos(mount), atol=2e-3 * scale)
    np.testing.assert_allclose(rr.thrust_N, -fz * np.sin(mount), atol=2e-3 * scale)
    assert np.max(np.abs(rr.lift_aero_N)) < 1e-9


def test_inertial_force_cycle_mean_is_zero_for_a_flexible_wing_in_a_tunnel():
    w = replace(wing_from_config("C", CFG), GJ_Nm2=0.15)
    opt = cycle_options_from_config(CFG, n_strips=16, n_steps=64)
    res, rr = solve_prescribed(5.0, 0.3, 4.0, 0.5, w, mean_rad=0.05, options=opt)
    assert res.converged
    assert abs(np.mean(rr.inertial_z_N)) < 1e-3 * np.ptp(rr.inertial_z_N)
    # the load cell's mean is the aerodynamic mean
    assert rr.mean_lift_N == pytest.approx(np.mean(rr.lift_aero_N), abs=1e-3)
    assert rr.mean_thrust_N == pytest.approx(np.mean(rr.thrust_aero_N), abs=1e-3)


def test_phase_of_the_prescribed_stroke_shifts_the_cycle():
    w = replace(wing_from_config("B", CFG), GJ_Nm2=0.09)
    opt = cycle_options_from_config(CFG, n_strips=8, n_steps=32, tolerance=1e-8)
    _, r0 = solve_prescribed(5.0, 0.3, 4.0, 0.4, w, options=opt)
    _, r1 = solve_prescribed(5.0, 0.3, 4.0, 0.4, w, phase_rad=np.pi / 2, options=opt)
    np.testing.assert_allclose(r1.phi_rad, np.roll(r0.phi_rad, -8), atol=1e-12)
    np.testing.assert_allclose(r1.lift_N, np.roll(r0.lift_N, -8), atol=1e-5)


def test_inertial_root_force_rigid_formula_and_negative_airspeed_rejected():
    y = np.array([0.1, 0.3])
    m = np.array([0.02, 0.01])
    phi = np.array([0.2])
    f = inertial_root_force(y, 0.2, m, np.zeros(2), phi, np.array([3.0]), np.array([50.0]))
    s1 = float(np.sum(m * y) * 0.2)
    assert f[0] == pytest.approx(-s1 * (50 * np.cos(0.2) - 9 * np.sin(0.2)))
    with pytest.raises(ValueError, match="airspeed"):
        solve_prescribed(-1.0, 0.0, 4.0, 0.4, wing_from_config("A", CFG))
