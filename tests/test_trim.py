"""Trim on a lattice: admissibility, objectives, determinism (unit tests on a cycle test double)."""

from __future__ import annotations

import itertools

import pytest

from fwav_ident.simulation.cyclecache import DirectEvaluator
from fwav_ident.simulation.trim import (
    TrimConstraints,
    TrimSpace,
    TrimVariable,
    admissible,
    score,
    trim,
)
from vehicle_test_double import fake_solver

SPACE_CFG = {
    "airspeed_m_s": {"lo": 3.0, "hi": 8.0, "coarse": 6, "refine": 2},
    "body_angle_rad": {"lo": 0.2, "hi": 0.5, "coarse": 3, "refine": 2},
    "tail_angle_rad": {"value": 0.1},
    "flap_frequency_Hz": {"lo": 3.0, "hi": 5.0, "coarse": 3, "refine": 1},
    "amplitude_rad": {"lo": 0.25, "hi": 0.45, "coarse": 3, "refine": 1},
    "mean_angle_rad": {"value": 0.0},
}


@pytest.fixture
def space():
    return TrimSpace.from_config(SPACE_CFG)


@pytest.fixture
def evaluator():
    return DirectEvaluator(fake_solver(K2=1.3))


def all_keys(space):
    return list(itertools.product(*[range(v.n_max + 1) for v in space.variables]))


def test_lattice_round_trip():
    v = TrimVariable("airspeed_m_s", 3.0, 8.0, coarse=6, refine=2)
    assert v.n_max == 20
    assert v.value(0) == pytest.approx(3.0) and v.value(20) == pytest.approx(8.0)
    assert v.value(4) == pytest.approx(4.0)
    assert v.index(5.26) == 9 and v.index(100.0) == 20
    with pytest.raises(ValueError, match="lo <= hi"):
        TrimVariable("airspeed_m_s", 3.0, 1.0, coarse=2)
    with pytest.raises(ValueError, match="expected one of"):
        TrimVariable("speed", 1.0, 2.0)


def test_max_lift_is_admissible_local_optimum_and_near_global(space, evaluator):
    c = TrimConstraints("max_lift", weight_N=3.0)
    res = trim(evaluator, space, c, voltage_V=8.0, method="compass")
    assert res is not None and res.flying
    assert 0.3 <= res.averages.strouhal <= 0.4
    for k in space.neighbours(res.key, 1):
        s = score(evaluator(k, space.point(k), 8.0), c, "max_lift")
        assert s is None or s <= res.averages.lift_N - 3.0 + 1e-12
    best = max(s for k in all_keys(space)
               if (s := score(evaluator(k, space.point(k), 8.0), c, "max_lift")) is not None)
    assert res.averages.lift_N - 3.0 >= best - 0.02 * abs(best + 3.0)


def test_endurance_holds_weight_at_min_power(space, evaluator):
    W = 3.0
    c = TrimConstraints("endurance", weight_N=W)
    res = trim(evaluator, space, c, voltage_V=8.0, method="compass")
    assert res.flying and res.objective == "endurance"
    a = res.averages
    assert a.lift_N >= W and a.thrust_N >= a.drag_N and 0.3 <= a.strouhal <= 0.4
    powers = [a2.mean_power_W for k in all_keys(space)
              if score(a2 := evaluator(k, space.point(k), 8.0), c, "endurance") is not None]
    assert a.mean_power_W <= min(powers) * 1.05
    lift_trim = trim(evaluator, space, TrimConstraints("max_lift", weight_N=W), voltage_V=8.0,
                     method="compass")
    assert a.mean_power_W < lift_trim.averages.mean_power_W


def test_strouhal_outside_bounds_rejected(space, evaluator):
    c = TrimConstraints("max_lift", weight_N=3.0, strouhal_min=0.30, strouhal_max=0.32)
    res = trim(evaluator, space, c, voltage_V=8.0, method="compass")
    assert 0.30 <= res.averages.strouhal <= 0.32
    a = evaluator(None, {**space.point(res.key), "airspeed_m_s": 3.0}, 8.0)
    assert a.strouhal > 0.4 and not admissible(a, TrimConstraints("max_lift", 3.0))


def test_deterministic_and_warm_start_consistent(space):
    c = TrimConstraints("max_lift", weight_N=3.0)
    r1 = trim(DirectEvaluator(fake_solver(1.3)), space, c, voltage_V=7.6, method="compass")
    r2 = trim(DirectEvaluator(fake_solver(1.3)), space, c, voltage_V=7.6, method="compass")
    assert r1.key == r2.key and r1.averages == r2.averages
    warm = trim(DirectEvaluator(fake_solver(1.3)), space, c, voltage_V=7.6, start=r1.key,
                method="compass")
    assert warm.key == r1.key and warm.n_evals < r1.n_evals


def test_exhaustive_finds_the_lattice_optimum(evaluator):
    small = TrimSpace.from_config({**SPACE_CFG,
                                   "airspeed_m_s": {"lo": 3.0, "hi": 8.0, "coarse": 11, "refine": 0},
                                   "body_angle_rad": {"lo": 0.2, "hi": 0.5, "coarse": 3, "refine": 0},
                                   "flap_frequency_Hz": {"lo": 3.0, "hi": 5.0, "coarse": 5, "refine": 0},
                                   "amplitude_rad": {"lo": 0.25, "hi": 0.45, "coarse": 3, "refine": 0}})
    c = TrimConstraints("max_lift", weight_N=3.0)
    res = trim(evaluator, small, c, voltage_V=7.8)
    scores = [s for k in small.all_keys()
              if (s := score(evaluator(k, small.point(k), 7.8), c, "max_lift")) is not None]
    assert res.n_evals == small.size == 495
    assert res.averages.lift_N - 3.0 == pytest.approx(max(scores), abs=1e-12)
    with pytest.raises(ValueError, match="search method"):
        trim(evaluator, small, c, voltage_V=7.8, method="simplex")


def test_endurance_falls_back_to_best_effort_when_too_heavy(space, evaluator):
    c = TrimConstraints("endurance", weight_N=50.0)
    res = trim(evaluator, space, c, voltage_V=8.0, method="compass")
    assert res is not None and not res.flying and res.objective == "max_lift"


def test_no_admissible_candidate_returns_none(space, evaluator):
    c = TrimConstraints("max_lift", weight_N=3.0, strouhal_min=5.0, strouhal_max=6.0)
    assert trim(evaluator, space, c, voltage_V=8.0, method="compass") is None
