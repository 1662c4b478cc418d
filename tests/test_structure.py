"""Wing structure (models/structure.py): closed-form cantilever limits and FD vs BVP."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from fwav_ident.models import structure
from fwav_ident.models.cycle import CycleInput, solve_cycle
from fwav_ident.models.wing import Wing

SERVO = {"a0": -1.02, "a1": 0.42, "b0": -18.3, "b1": 5.25, "i0": 0.35, "k_tau": 0.45}
GEARTRAIN = {"p0": 0.1, "p1": 0.002, "p2": 1e-5}


def _uniform(tension=0.0, cg=0.0):
    return Wing("uniform", semispan_m=0.5, root_chord_m=0.2, tip_chord_m=0.2, mass_kg=0.011,
                EI_root_Nm2=0.48, GJ_Nm2=0.05, tension_N=tension, cg_offset_frac=cg)


def _solver(kind, wing, n_el=8):
    edges = np.linspace(0.0, wing.semispan_m, n_el + 1)
    return structure.make_solver(kind, wing, edges, aero_constants={}, airspeed=5.0,
                                 amplitude=0.4, frequency=4.0)


@pytest.mark.parametrize("kind", ["fd", "bvp"])
def test_cantilever_tip_deflection_matches_euler_bernoulli(kind):
    wing = _uniform()
    q = 3.0
    res = _solver(kind, wing).static_response(np.full(8, q))
    expected = structure.euler_bernoulli_tip_deflection(q, wing.semispan_m, wing.EI_root_Nm2)
    assert res["w_nodes"][-1] == pytest.approx(expected, rel=0.005)
    assert res["w_nodes"][0] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("kind", ["fd", "bvp"])
def test_tension_stiffens_the_spar(kind):
    slack = _solver(kind, _uniform(tension=0.0)).static_response(np.full(8, 3.0))
    taut = _solver(kind, _uniform(tension=5.0)).static_response(np.full(8, 3.0))
    assert taut["w_nodes"][-1] < 0.99 * slack["w_nodes"][-1]


def test_fd_and_bvp_agree_on_static_bending_and_twist_with_tension():
    wing = _uniform(tension=2.0, cg=0.2)
    rng_load = np.linspace(1.0, 4.0, 8)
    moment = np.linspace(-0.2, 0.1, 8)
    fd = _solver("fd", wing).static_response(rng_load, moment)
    bvp = _solver("bvp", wing).static_response(rng_load, moment)
    assert fd["w_nodes"][-1] == pytest.approx(bvp["w_nodes"][-1], rel=1e-3)
    np.testing.assert_allclose(fd["th"], bvp["th"], rtol=2e-3, atol=1e-6)


def test_first_bending_frequency_matches_cantilever_theory():
    wing = _uniform()
    fe = _solver("fd", wing, n_el=16)
    n_nodal = 3 * fe.n_s
    bend = np.sort(np.concatenate([np.arange(0, n_nodal, 3), np.arange(1, n_nodal, 3)]))
    K = fe.K_el[np.ix_(bend, bend)]
    M = fe.M[np.ix_(bend, bend)]
    omega1 = np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True)[0])
    m = wing.mass_kg / wing.semispan_m
    expected = 1.8751**2 * np.sqrt(wing.EI_root_Nm2 / (m * wing.semispan_m**4))
    assert omega1 == pytest.approx(expected, rel=0.005)


def test_fd_and_bvp_cycles_agree_within_one_percent():
    """Coupled aeroelastic cycle (wing-C-like, flight-test point): FD vs per-harmonic BVP."""
    wing = Wing("C", semispan_m=0.56, root_chord_m=0.26, tip_chord_m=0.148, mass_kg=0.0119,
                EI_root_Nm2=0.477, GJ_Nm2=0.05)
    inp = CycleInput(airspeed_m_s=5.0, body_angle_rad=0.35, flap_frequency_Hz=4.0,
                     amplitude_rad=0.4, voltage_V=7.8)
    out = {}
    for kind in ("fd", "bvp"):
        out[kind] = solve_cycle(inp, wing, SERVO, GEARTRAIN,
                                {"structure": kind, "n_steps": 32, "n_strips": 10,
                                 "tolerance": 1e-4})
        assert out[kind].converged
    fd, bvp = out["fd"], out["bvp"]
    assert np.ptp(fd.tip_deflection_m) > 0.05                # the wing really bends
    assert np.ptp(fd.tip_deflection_m) == pytest.approx(np.ptp(bvp.tip_deflection_m), rel=0.01)
    assert np.max(np.abs(fd.tip_deflection_m - bvp.tip_deflection_m)) < 0.01 * np.ptp(
        bvp.tip_deflection_m)
    assert fd.lift_N == pytest.approx(bvp.lift_N, rel=0.01)


def test_pitch_speed_is_the_airspeed_in_flight_and_the_flapping_speed_on_the_bench():
    assert structure.pitch_speed(5.0, 6.0) == 5.0
    assert structure.pitch_speed(0.0, 4.6) == 4.6


def test_fd_and_bvp_bench_cycles_converge_and_agree():
    """Bench mode (U = 0): with ``U`` in its pitch terms the preconditioner had no aero pitch
    stiffness or damping and the iteration diverged (map spectral radius 2.2 at the fixed point);
    with the flapping speed both structures converge to the same feathering wing."""
    wing = Wing("C", semispan_m=0.56, root_chord_m=0.26, tip_chord_m=0.148, mass_kg=0.0119,
                EI_root_Nm2=0.477, GJ_Nm2=0.05)
    inp = CycleInput(airspeed_m_s=0.0, body_angle_rad=0.0, flap_frequency_Hz=4.0,
                     amplitude_rad=0.436, voltage_V=8.2)
    out = {}
    for kind in ("fd", "bvp"):
        out[kind] = solve_cycle(inp, wing, SERVO, GEARTRAIN,
                                {"structure": kind, "mode": "bench", "n_steps": 32,
                                 "n_strips": 8, "tolerance": 1e-4})
        assert out[kind].converged and not out[kind].info["diverged"]
    fd, bvp = out["fd"], out["bvp"]
    assert np.max(np.abs(fd.twist_tip_rad)) > 0.5            # the wing really feathers
    assert np.max(np.abs(fd.twist_tip_rad)) == pytest.approx(
        np.max(np.abs(bvp.twist_tip_rad)), rel=0.01)
    assert fd.thrust_N == pytest.approx(bvp.thrust_N, rel=0.01)
    assert fd.mean_current_A == pytest.approx(bvp.mean_current_A, rel=0.01)
