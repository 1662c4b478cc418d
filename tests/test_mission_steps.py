"""The adaptive mission step (simulation/mission.py ``next_step``; docs/mission.md, "Two time
scales"): the loaded pack voltage's change per step stays under ``mission.step.max_dV_frac``, the
step never goes below ``min_dt_s``, and a full mission to the cutoff keeps invariant 3 (no lift jump
above 1 % at an unchanged active set) where uniform 2 s steps broke it in the cutoff tail.

The full missions run on wing C of the reduced trim box of the tests (tests/conftest.py) with one
max_lift trim curve over the voltage and no verification solves (they do not change the history's
lift, only add the ``verify_*`` columns).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import yaml

from conftest import REPO
from fwav_ident.simulation import tradespace
from fwav_ident.simulation.mission import (
    BatterySpec,
    MissionSettings,
    next_step,
    run_mission,
    step_settings,
)
from fwav_ident.simulation.trimtable import CurveTrimmer
from fwav_ident.validation.invariants import check_cases, lift_jumps

PACK = BatterySpec(Q_Ah=0.4, n_s=2, K1=0.06, K2=2.0, tau_b=25.0, r0=0.03)


def test_config_step_matches_the_defaults_and_is_read():
    mission = yaml.safe_load((REPO / "config/mission.yaml").read_text(encoding="utf-8"))["mission"]
    base = MissionSettings(dt_s=float(mission["dt_s"]))
    s = step_settings(base, mission)
    # the defaults are what config/mission.yaml states (runs that build MissionSettings directly)
    assert (s.max_dV_frac, s.min_dt_s, s.max_dL_frac) == (base.max_dV_frac, base.min_dt_s,
                                                          base.max_dL_frac)
    assert step_settings(base, {"step": {"max_dV_frac": 0.01}}).max_dV_frac == 0.01
    with pytest.raises(ValueError, match="unknown keys"):
        step_settings(base, {"step": {"max_dv": 0.01}})
    with pytest.raises(ValueError, match="min_dt_s"):
        MissionSettings(dt_s=2.0, min_dt_s=3.0)


@pytest.mark.parametrize("soc", [0.9, 0.05])
def test_next_step_meets_the_voltage_bound_or_stops_at_the_floor(soc):
    s = MissionSettings(dt_s=2.0, max_dV_frac=0.002, min_dt_s=0.1, max_dL_frac=None)
    i, g, v_p = 6.0, 0.05, 0.04
    V = PACK.voltage(soc, v_p, i)
    dt, soc1, vp1 = next_step(PACK, s, soc, v_p, V, i, g)
    dv = abs(PACK.voltage(soc1, vp1, i) / V - 1)
    assert s.min_dt_s <= dt <= s.dt_s
    assert dv <= 0.002 or dt == s.min_dt_s
    if soc == 0.05:  # the steep end of the open-circuit curve: the step shrinks
        assert dt < s.dt_s and dv > 0.0015
    # a lift sensitivity of 4 tightens the bound to 0.5 % / 4
    dt4, soc4, vp4 = next_step(PACK, dataclasses.replace(s, max_dL_frac=0.005), soc, v_p, V, i,
                               g, lift_sensitivity=4.0)
    assert abs(PACK.voltage(soc4, vp4, i) / V - 1) <= 0.005 / 4 or dt4 == s.min_dt_s
    assert dt4 <= dt
    # uniform steps without the bound
    assert next_step(PACK, dataclasses.replace(s, max_dV_frac=None), soc, v_p, V, i, g)[0] == 2.0


@pytest.fixture(scope="module")
def lift_curve(vehicle_ctx):
    ctx = tradespace.without_verification(vehicle_ctx)
    m = dict(ctx.mission)
    m["trim_curve"] = {**m.get("trim_curve", {}), "voltage_step_V": 0.1}  # one coarse curve
    ctx = dataclasses.replace(ctx, mission=m)
    sur = tradespace.surrogate(ctx, tradespace.build_table(ctx, "C"), "C")
    volts, curves = tradespace.wing_curves(ctx, "C", sur, [], ["max_lift"])
    return ctx, volts, curves[("max_lift", None)]


def _full_mission(lift_curve, settings, capacity_mAh=400):
    ctx, volts, res = lift_curve
    c = ctx.constraints("max_lift", ctx.weight_N("C", capacity_mAh))
    out = run_mission(None, ctx.pack(capacity_mAh), ctx.bounds, c, settings,
                      trimmer=CurveTrimmer(volts, res, c))
    assert out.end_reason == "voltage_cutoff"
    return out


@pytest.mark.slow
def test_full_mission_to_the_cutoff_keeps_invariant_3(lift_curve):
    """400 mAh, max_lift, to the cutoff: uniform 2 s steps jump by > 1 % in the tail (the
    shipped run's finding); the adaptive steps do not, checked by validation/invariants.py."""
    ctx = lift_curve[0]
    adaptive = ctx.settings()
    assert adaptive.max_dV_frac == 0.002 and adaptive.dt_s == 2.0
    uniform = _full_mission(lift_curve, dataclasses.replace(adaptive, max_dV_frac=None))
    assert len(lift_jumps(uniform.history, 0.01)) > 0
    out = _full_mission(lift_curve, adaptive)
    rec = {"wing": "C", "capacity_mAh": 400, "objective": "max_lift", "history": out.history}
    row = check_cases([rec]).set_index("invariant").loc["no_lift_jump_without_active_change"]
    assert row["verdict"] == "pass" and row["n_checked"] == out.n_steps - 1, row.to_dict()
    t = np.asarray(out.history["t_s"])
    V = np.asarray(out.history["voltage_V"])
    dt = np.diff(t)
    assert dt.min() >= adaptive.min_dt_s - 1e-12 and dt.max() <= adaptive.dt_s + 1e-12
    assert dt.min() < 0.5 * adaptive.dt_s                  # the tail did shorten the steps
    dv = np.abs(np.diff(V)) / V[:-1]
    assert np.all((dv <= adaptive.max_dV_frac * (1 + 1e-9)) | (dt <= adaptive.min_dt_s + 1e-12))
    assert out.n_steps < 1.5 * uniform.n_steps             # the cost stays small


@pytest.mark.slow
def test_adaptive_and_uniformly_fine_steps_agree_on_the_end_times(lift_curve):
    """Against uniform 0.25 s steps: discharge within 0.2 % (the 2 s steps of mid-discharge lag
    the current by one step), endurance within one longest step (it counts whole steps)."""
    ctx = lift_curve[0]
    adaptive = ctx.settings()
    fine = _full_mission(lift_curve, dataclasses.replace(adaptive, dt_s=0.25, max_dV_frac=None))
    out = _full_mission(lift_curve, adaptive)
    assert out.discharge_time_s == pytest.approx(fine.discharge_time_s, rel=0.002)
    assert abs(out.endurance_s - fine.endurance_s) <= adaptive.dt_s
    assert 0 < out.endurance_s < out.discharge_time_s      # the case loses its weight first
    assert fine.n_steps > 3 * out.n_steps


def test_interpolated_endurance_uses_each_steps_own_length():
    from fwav_ident.uncertainty.propagation import interpolated_endurance

    h = {"t_s": [0.0, 2.0, 2.5, 3.0], "flying": [True, True, False, False],
         "net_lift_N": [0.3, 0.1, -0.1, -0.3]}
    # flying_time: 2 s + 0.5 s; the net lift crosses zero half-way through the 0.5 s step
    # (a fixed dt_s of 2 s would take 1 s off instead of 0.25 s)
    assert interpolated_endurance(h, 3.5, 2.0) == pytest.approx(2.25)


def test_the_trade_space_reads_the_adaptive_step_from_its_mission_config(vehicle_ctx):
    import dataclasses

    mission = {**vehicle_ctx.mission, "step": {"max_dV_frac": 0.004, "min_dt_s": 0.2}}
    s = dataclasses.replace(vehicle_ctx, mission=mission).settings()
    assert (s.max_dV_frac, s.min_dt_s) == (0.004, 0.2)
    off = dataclasses.replace(vehicle_ctx, mission={**vehicle_ctx.mission,
                                                    "step": {"max_dV_frac": None}}).settings()
    assert off.max_dV_frac is None
