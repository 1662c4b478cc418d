"""Fisher identifiability of a test design (docs/uncertainty.md, "Identifiability")."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from battery_helpers import load_run
from fwav_ident.fitting.paramfile import RunData
from fwav_ident.synth import discharge as synth
from fwav_ident.uncertainty import fisher, problems

RAW = Path(__file__).resolve().parents[1] / "raw_data" / "discharge"


def _truth_file(names_fixed=()):
    """A rate-kernel parameter file at the synthetic lab's true parameters (a prior point)."""
    return {"model": "battery", "form": "rate-kernel", "group": "example-turnigy-2s-370",
            "parameters": {n: {"value": v, "stderr": None, "vary": n not in names_fixed,
                               "min": None, "max": None} for n, v in synth.TRUTH.items()},
            "flags": [], "statistics": {"success": True}}


def _constant_current_run(mean_A, seed):
    rng = np.random.default_rng(seed)
    t, v, i = synth._sample(lambda t: np.full_like(t, mean_A), synth.TRUTH,
                            1.3 * 3600 * synth.CAPACITY_MAH / 1000.0 / mean_A, rng)
    table = pd.DataFrame({"time_s": t, "voltage_V": v, "current_A": i})
    meta = {"battery": {"type": synth.BATTERY_TYPE, "cells_series": synth.N_S,
                        "capacity_mAh": synth.CAPACITY_MAH, "initial_soc": 1.0,
                        "cutoff_V_per_cell": synth.CUTOFF_V_PER_CELL}}
    return RunData(f"cc-{mean_A:g}A", table, meta)


def test_one_c_rate_design_is_flagged_with_a_second_rate_suggested():
    run = _constant_current_run(3.2, seed=11)
    pr = problems.battery_problem([run], _truth_file())
    res = fisher.fisher_check(pr)
    assert not res.identifiable
    weak = {n for w in res.weak for n in w["parameters"]}
    assert {"K1", "K2"} <= weak
    # at one constant rate only K1*C**K2 is seen (the current noise alone moves the rate):
    # that direction is undetermined to more than 100 %
    assert max(w["relative_sd"] for w in res.weak) > 1.0
    assert any("second C-rate" in s for s in fisher.suggest(pr, res))


def test_shipped_multi_rate_design_is_identifiable():
    runs = [load_run(p) for p in sorted(RAW.glob("example-turnigy-2s-370_*.csv"))]
    assert len(runs) == 4
    pr = problems.battery_problem(runs, _truth_file())
    res = fisher.fisher_check(pr)
    assert res.identifiable, res.weak
    assert res.rank == len(res.names) == 10
    assert res.relative_sd["K2"] < 0.05 and res.relative_sd["K1"] < 0.05
    assert fisher.suggest(pr, res) == []
    rows = fisher.rows(pr, res)
    assert len(rows) == 1 and rows[0]["identifiable"] and rows[0]["weak_combination"] == ""


def test_fisher_matches_a_linear_least_squares_problem():
    # y = a + b x with sigma 0.1: F = X^T X / sigma^2 exactly; x spanning 0 only -> b weak
    x = np.linspace(0.0, 1.0, 50)
    rng = np.random.default_rng(3)
    y = 1.0 + 2.0 * x + rng.normal(0, 0.1, x.size)

    def residual(vals, ids):
        return (vals["a"] + vals["b"] * x) - y

    pr = problems.FitProblem("geartrain", "line", "g", ["r"], {"a": 1.0, "b": 2.0}, ["a", "b"],
                          ["a", "b"], {}, residual, lambda v, r: {}, "-")
    res = fisher.fisher_check(pr, sigma2=0.01)
    X = np.column_stack([np.ones_like(x), x])
    np.testing.assert_allclose(res.fisher, X.T @ X / 0.01, rtol=1e-6)
    assert res.identifiable and res.rank == 2
    # the same parameters from a design with x near one point: collinear columns
    x[:] = 0.5 + 1e-4 * np.arange(x.size)
    res2 = fisher.fisher_check(pr, sigma2=0.01)
    assert not res2.identifiable
    assert sorted(res2.weak[0]["parameters"]) == ["a", "b"]
    X = np.column_stack([np.ones_like(x), x])
    f_rel = X.T @ X / 0.01 * np.outer([1.0, 2.0], [1.0, 2.0])
    lam = np.linalg.eigvalsh(f_rel)
    assert res2.condition == pytest.approx(lam[-1] / lam[0], rel=1e-4)
    assert res2.weak[0]["relative_sd"] == pytest.approx(1 / np.sqrt(lam[0]), rel=1e-4)


@pytest.mark.parametrize("flag,text", [("single_voltage", "second supply voltage"),
                                       ("not_identified", "second gear ratio"),
                                       ("still_air_only", "tunnel dwells"),
                                       ("single_rate", "second C-rate (at least 1.5x apart "
                                        "from the present one) to separate the rate terms "
                                        "(K2 is held: single_rate)")])
def test_suggestions_follow_the_design_flags(flag, text):
    model = {"single_voltage": "servo", "not_identified": "driveline",
             "still_air_only": "wing", "single_rate": "battery"}[flag]
    pr = problems.FitProblem(model, "f", "g", ["r"], {"a": 1.0}, ["a"], ["a"], {},
                          lambda v, i: np.array([v["a"] - 1.0, 0.0]), lambda v, r: {}, "-",
                          flags=[{"code": flag, "parameter": None}])
    res = fisher.fisher_check(pr, sigma2=1.0)
    assert any(text in s for s in fisher.suggest(pr, res))


def _servo_runs(names):
    from fwav_ident.io.csvlog import read_csv_log
    from fwav_ident.io.sidecar import load_sidecar

    runs = []
    for name in names:
        path = RAW.parent / "dynamometer" / f"{name}.csv"
        meta, _, _ = load_sidecar(path, "dynamometer", {})
        runs.append(RunData(name, read_csv_log(path, "dynamometer", meta).table, meta, str(path)))
    return runs, meta["synthetic"]["truth"]["servo"]


def test_servo_voltage_terms_are_weaker_from_one_voltage():
    names = ["example-s9352hv_6V0", "example-s9352hv_6V6", "example-s9352hv_7V4",
             "example-s9352hv_8V2"]
    runs, truth = _servo_runs(names)
    d = {"model": "servo", "form": "linear-bandwidth", "group": "example-futaba-s9352hv",
         "parameters": {n: {"value": v, "stderr": None, "vary": True, "min": None, "max": None}
                        for n, v in truth.items()}, "flags": []}
    res = fisher.fisher_check(problems.servo_problem(runs, d))
    assert res.identifiable and res.rank == 6
    one = problems.servo_problem(runs[:1], d)
    res1 = fisher.fisher_check(one)
    # one log: only the supply's sag under load (30 mOhm leads) spreads the voltage, so the
    # voltage terms are determined far worse than from four supply voltages
    for n in ("a1", "b1"):
        assert res1.relative_sd[n] > 10 * res.relative_sd[n]
    one.flags = [{"code": "single_voltage", "parameter": "a1,b1"}]
    assert any("second supply voltage" in s for s in fisher.suggest(one, res1))
