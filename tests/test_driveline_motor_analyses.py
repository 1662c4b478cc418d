"""Gear-ratio and spring analyses with the motor-side losses (simulation/driveline_motor.py,
simulation/driveline_motor_sensitivity.py, the conclusions rows)."""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest
import yaml

from conftest import REPO
from fwav_ident.models import driveline_motor as dm
from fwav_ident.simulation import driveline_motor as sm
from fwav_ident.simulation.driveline_motor_sensitivity import sensitivity_motor
from fwav_ident.synth import driveline_motor as synth
from fwav_ident.validation.driveline import build_claims

CFG = yaml.safe_load((REPO / "config" / "driveline.yaml").read_text())["driveline"]
T = synth.truth(synth.EXAMPLES[0])
GEOM = synth.EXAMPLES[0].load


def _entry(v, unit="-"):
    return {"value": v, "stderr": None, "unit": unit, "vary": True, "min": None, "max": None}


def _paramfile(**over):
    """A converged quadratic-damping-motor file at the synthetic truths of wing 4."""
    p = {k: T[k] for k in ("J_load", "J_m", "B_load", "B_m", "T_c", "C_D")}
    p.update(over)
    consts = {
        "K_s": 9.815e-3,
        "N": 10.0,
        "K_t": 8.1e-4,
        "R": 1.4,
        "J_L": GEOM["inertia_kg_m2"],
        "rho": 1.225,
        "R_w": GEOM["length_m"],
        "c_mean": GEOM["mean_chord_m"],
        "r3_hat": GEOM["r3_hat"],
        "n_wings": GEOM["n_wings"],
        "load_type": "wing_1dof",
        "w_eps": 0.4,
        "V_supply": 3.7,
    }
    return {
        "form": "quadratic-damping-motor",
        "group": "example-wing4-gears",
        "parameters": {k: _entry(v) for k, v in p.items()},
        "constants": {k: {"value": v, "unit": "-"} for k, v in consts.items()},
        "statistics": {"success": True, "aic": -100.0, "bic": -90.0, "n_gear_ratios": 3},
        "correlation": {"B_load,B_m": -0.9},
        "comparison": [{"form": "quadratic-damping", "aic": -50.0, "bic": -45.0, "path": ""}],
        "basis": {k: "identified" for k in p},
    }


def test_at_resonance_the_loss_components_add_up_to_the_input_power():
    p = sm.motor_parameters(_paramfile())
    N = np.array([4.0, 10.0, 13.0, 20.0, 35.0])
    op = sm.at_resonance(
        N,
        p["K_s"],
        3.0,
        p["r_ac"],
        sm.MotorDrive.from_parameters(p),
    )
    total = op["P_copper"] + op["P_motor_mech"] + op["P_load"] + op["P_aero"]
    np.testing.assert_allclose(total, op["P_el"], rtol=1e-12)
    np.testing.assert_allclose(op["f_Hz"], op["f0_Hz"], rtol=1e-12)
    # the copper loss falls and the motor mechanical loss rises with N
    assert np.all(np.diff(op["P_copper"]) < 0) and np.all(np.diff(op["P_motor_mech"]) > 0)


def test_motor_losses_give_an_interior_gear_ratio_optimum_and_none_without_them():
    p = sm.motor_parameters(_paramfile())
    drive = sm.MotorDrive.from_parameters(p)
    n_opt, _ = sm.unconstrained_optimum(1.0, 80.0, 3.0, p["r_ac"], p["K_s"], drive)
    assert 1.0 < n_opt < 80.0
    load_only = dataclasses.replace(drive, B_m=0.0, T_c=0.0)
    n_none, _ = sm.unconstrained_optimum(1.0, 80.0, 3.0, p["r_ac"], p["K_s"], load_only)
    assert np.isnan(
        n_none
    )  # load-side losses only: the efficiency rises up to the end of the range


def test_at_resonance_and_fixed_velocity_the_efficiency_does_not_depend_on_the_spring():
    p = sm.motor_parameters(_paramfile())
    ks = p["K_s"] * np.linspace(0.5, 2.0, 7)
    op = sm.at_resonance(
        13.0,
        ks,
        3.0,
        p["r_ac"],
        sm.MotorDrive.from_parameters(p),
    )
    np.testing.assert_allclose(op["efficiency"], op["efficiency"][0], rtol=1e-12)
    assert np.ptp(op["amplitude_rad"]) > 0.1  # the spring moves the stroke (feasibility)


def test_supply_voltage_binds_when_low_and_each_limit_is_named():
    p = sm.motor_parameters(_paramfile())
    N = np.array([2.0, 13.0, 40.0])
    common = (
        N,
        p["K_s"],
        3.0,
        p["r_ac"],
        sm.MotorDrive.from_parameters(p),
    )
    op = sm.at_resonance(
        *common,
        current_limit_A=1.0,
        stroke_limit_rad=np.pi / 2,
        supply_voltage_V=1.0,
        f_band_Hz=(0.0, np.inf),
    )
    assert op["binding_limit"][-1] == "voltage" and not op["feasible"][-1]
    v = dm.voltage_amplitude(
        2 * np.pi * op["f_Hz"],
        op["amplitude_rad"],
        np.pi / 2,
        op["current_amplitude_A"],
        N,
        p["K_t"],
        p["R"],
    )
    np.testing.assert_allclose(op["voltage_amplitude_V"], v, rtol=1e-9)
    op = sm.at_resonance(*common, current_limit_A=0.05, supply_voltage_V=100.0)
    assert op["binding_limit"][0] == "current" and not op["feasible"][0]
    op = sm.at_resonance(*common, supply_voltage_V=100.0, f_band_Hz=(16.0, 26.0))
    assert op["binding_limit"][-1] == "band" and not op["feasible"][-1]


def test_sensitivity_summary_tables_and_conclusion_rows_with_basis():
    d = _paramfile()
    summary, gear, spring, grid, arr = sensitivity_motor(d, CFG)
    assert set(gear["spring_case"]) == {"fixed", "adapted"}
    assert len(grid) == CFG["grid"]["gear_ratio"]["n"] * CFG["grid"]["spring_factor"]["n"]
    assert summary["limits"]["supply_voltage_V"] == 3.7
    assert summary["limits"]["supply_voltage_source"] == "sidecar"
    assert len(summary["binding"]) == len(gear)
    assert set(gear["binding_limit"]) <= set(sm.LIMITS)
    # adapted spring: every gear ratio flaps at the rig's natural frequency at the reference N
    adapted = gear[gear["spring_case"] == "adapted"]
    np.testing.assert_allclose(adapted["f_Hz"], adapted["f_Hz"].iloc[0], rtol=1e-12)
    fixed = gear[gear["spring_case"] == "fixed"]
    np.testing.assert_allclose(adapted["efficiency"], fixed["efficiency"], rtol=1e-10)
    rows = build_claims(_empty(), _empty(), {}, summary, CFG)
    assert list(rows.columns)[-2:] == ["basis", "basis_terms"]
    assert set(rows["basis"]) == {"identified"}
    d2 = copy.deepcopy(d)
    d2["basis"].update({"T_c": "datasheet", "B_m": "assumed"})
    rows2 = build_claims(_empty(), _empty(), {}, sensitivity_motor(d2, CFG)[0], CFG)
    assert set(rows2["basis"]) == {"assumed"}
    assert rows2["basis_terms"].str.contains("T_c datasheet").all()


def test_supply_voltage_falls_back_to_config():
    d = _paramfile()
    del d["constants"]["V_supply"]
    summary = sensitivity_motor(d, {**CFG, "supply_voltage_V": 2.5})[0]
    assert summary["limits"]["supply_voltage_V"] == 2.5
    assert summary["limits"]["supply_voltage_source"] == "config"


def _empty():
    import pandas as pd

    return pd.DataFrame()


@pytest.mark.parametrize("name", ["J_load", "B_m"])
def test_motor_parameters_reads_the_file(name):
    p = sm.motor_parameters(_paramfile())
    assert p[name] == T[name]
    assert p["r_ac"] == pytest.approx(GEOM["r3_hat"] * GEOM["length_m"])
