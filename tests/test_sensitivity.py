"""One-at-a-time sensitivity of the published comparison and its mechanism column.

The sweep machinery on known answers (the vehicle weight moves with the battery mass law and the
frame weight by exactly the mass law's amount, and not at all with a wing's torsional stiffness),
the mechanism text on a hand-made sweep, and the report's partial. The sweep on the real fast path
(reduced grid) is in tests/test_tradespace.py, beside the reduced table it reuses.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pandas as pd
import pytest

from fwav_ident.validation import published, sensitivity
from fwav_ident.validation.sensitivity import Sweep, one_at_a_time, perturb

G = 9.80665


def _weight_eval(c, parameter, value):
    return [("X", "weight C 1000 mAh", "N", c.weight_N("C", 1000)),
            ("X", "GJ of wing C", "N m^2", c.wing("C").GJ_Nm2)]


def test_a_parameter_that_moves_the_output_does_and_one_that_cannot_does_not(vehicle_ctx):
    ctx = vehicle_ctx
    sweeps = [Sweep("battery_k_m", (0.5, 1.5)), Sweep("frame_weight", (1.2,)),
              Sweep("GJ", (0.25, 2.0)), Sweep("gk_k2", (3.0,))]
    df = one_at_a_time(_weight_eval, ctx, sweeps, "C", method="test")
    assert list(df.columns) == list(sensitivity.SENSITIVITY_COLUMNS)
    w = df[df["quantity"] == "weight C 1000 mAh"].set_index(["parameter", "value"])["ours"]
    base = ctx.weight_N("C", 1000)
    k_m = float(ctx.mission["battery_mass"]["k_m_kg_per_mAh"])
    # the pack mass law m = m_0 + k_m Q: k_m x0.5 takes 0.5 k_m Q g off the weight
    assert w["battery_k_m", 0.5] == pytest.approx(base - 0.5 * k_m * 1000 * G, rel=1e-12)
    assert w["battery_k_m", 1.5] == pytest.approx(base + 0.5 * k_m * 1000 * G, rel=1e-12)
    frame = float(ctx.vehicle["body"]["baseline_weight_N"]) - 2 * G * ctx.wing("C").mass_kg
    assert w["frame_weight", 1.2] == pytest.approx(base + 0.2 * frame, rel=1e-12)
    # a wing's stiffness and stall lag cannot change the vehicle's weight
    for p in ("GJ", "gk_k2"):
        assert np.all(w[p].to_numpy() == base)
    gj = df[df["quantity"] == "GJ of wing C"].set_index(["parameter", "value"])["ours"]
    assert gj["GJ", 0.25] == pytest.approx(0.25 * ctx.wing("C").GJ_Nm2)
    assert gj["battery_k_m", 0.5] == ctx.wing("C").GJ_Nm2
    # the baseline is marked once per parameter and carries the baseline value
    b = df[df["is_baseline"]]
    assert sorted(set(b["parameter"])) == ["GJ", "battery_k_m", "frame_weight", "gk_k2"]
    assert set(b[b["parameter"] == "gk_k2"]["value"]) == {ctx.cycle_options("C")["aero"]["gk_k2"]}


def test_perturb_copies_and_leaves_the_context_alone(vehicle_ctx):
    before = (vehicle_ctx.weight_N("C", 800), dict(vehicle_ctx.battery), vehicle_ctx.wing_params)
    c = perturb(vehicle_ctx, "battery_r0", 4.0, "C")
    assert c.battery["r0"] == pytest.approx(4.0 * vehicle_ctx.battery["r0"])
    c = perturb(vehicle_ctx, "strouhal_floor", 0.32, "C")
    assert list(c.mission["strouhal_bounds"]) == [0.32, 0.4]
    c = perturb(vehicle_ctx, "gk_k2", 5.0, "C")
    assert c.cycle_options("C")["aero"]["gk_k2"] == 5.0
    assert c.cycle_options("A")["aero"]["gk_k2"] == vehicle_ctx.cycle_options("A")["aero"]["gk_k2"]
    assert (vehicle_ctx.weight_N("C", 800), dict(vehicle_ctx.battery),
            vehicle_ctx.wing_params) == before
    with pytest.raises(ValueError, match="unknown parameter 'span'"):
        Sweep("span", (1.1,))


def _hand_sweep():
    """Ours 2.0 at baseline; GJ x0.25 -> 0.1 (crosses the paper's 0.15), frame x1.2 -> 1.5."""
    rows = []
    for parameter, unit, vals in (("GJ", "factor", ((0.25, 0.1), (0.5, 1.0), (1.0, 2.0))),
                                  ("frame_weight", "factor", ((0.8, 2.5), (1.0, 2.0), (1.2, 1.5))),
                                  ("battery_r0", "factor", ((1.0, 2.0), (4.0, 2.0)))):
        for v, o in vals:
            rows.append({"item": 11, "quantity": "wing C max net lift", "unit": "N",
                         "parameter": parameter, "parameter_unit": unit, "value": v,
                         "baseline_value": 1.0, "is_baseline": v == 1.0, "ours": o,
                         "paper": 0.15, "method": "test"})
    return pd.DataFrame(rows, columns=list(sensitivity.SENSITIVITY_COLUMNS))


def test_mechanism_names_the_parameter_and_its_numbers():
    sens = _hand_sweep()
    text = published.mechanism(11, "wing C max net lift", 0.15, 2.0, sens)
    first = text.split(";")[0]
    assert first.startswith("wing torsional stiffness GJ x0.25: 2 -> 0.1")
    # crosses between x0.25 (0.1) and x0.5 (1.0): 0.25 + 0.25 * 0.05 / 0.9
    assert f"reaches the paper at x{0.25 + 0.25 * 0.05 / 0.9:.3g}" in first
    assert "frame weight" in text and "2 -> 1.5 (toward the paper, 27% of the gap)" in text
    assert "battery resistance r0 x4: unchanged at 2" in text
    assert published.mechanism(11, "wing C max net lift", 0.15, 0.16, sens) == "within 10 %"
    assert published.mechanism(23, "bench endurance, 850 mAh to 3.0 V/cell", 884.0, 500.0,
                               sens).startswith("not swept")
    # the settle-it measurement of the two headline rows
    cap = sens.assign(quantity="wing C capacity of max net lift", unit="mAh", paper=1000.0)
    cap["ours"] = cap["ours"] * 200
    assert "settle:" in published.mechanism(11, "wing C capacity of max net lift", 1000.0, 400.0,
                                            cap)


def test_comparison_fills_the_mechanism_of_every_row_beyond_ten_percent():
    caps = list(range(400, 1900, 100))
    rows = [{"wing": w, "capacity_mAh": q, "objective": o, "max_net_lift_N": 2.0 - q / 1e4,
             "discharge_time_s": q * 1.0, "endurance_s": q * 0.5, "strouhal_min": 0.3,
             "strouhal_max": 0.31} for w in "ABCD" for q in caps for o in ("max_lift", "endurance")]
    ts = pd.DataFrame(rows)
    sweep = pd.DataFrame({"strouhal": [0.3, 0.35], "lift_N": [5.0, 3.1], "weight_N": [3.0, 3.0]})
    bending = [{"stiffness_factor": 1.0, "lift_N": 3.2}, {"stiffness_factor": 0.1, "lift_N": 3.3}]
    bench = [{"capacity_mAh": q, "discharge_time_s": q * 1.04, "mean_current_A": 3.4}
             for q in (800, 850, 900)]
    weights = {(w, q): 3.0 + q / 1e4 for w in "ABCD" for q in caps}
    df = published.comparison(ts, sweep, bending, bench, weights, sensitivity=_hand_sweep())
    assert list(df.columns) == list(published.COLUMNS) and df.columns[-1] == "mechanism"
    assert df["mechanism"].notna().all() and (df["mechanism"].str.len() > 0).all()
    off = (df["ratio"] - 1).abs() > 0.10
    assert (df.loc[~off & df["ratio"].notna(), "mechanism"] == "within 10 %").all()
    assert (df.loc[off, "mechanism"] != "within 10 %").all()
    row = df[df["quantity"] == "wing C max net lift"].iloc[0]
    assert "GJ" in row["mechanism"]


def test_report_shows_the_sensitivity_beside_the_comparison(tmp_path):
    from conftest import REPO  # noqa: F401  (tests/ on the path)
    from fwav_ident.pipeline.report import ReportInputs, build_report
    from fwav_ident.plotting.sensitivity import sensitivity_figure

    sens = _hand_sweep()
    sens_csv = tmp_path / "results" / "validation" / "published_sensitivity.csv"
    sens_csv.parent.mkdir(parents=True)
    sens.to_csv(sens_csv, index=False)
    fig = tmp_path / "results" / "validation" / "figures" / "published_sensitivity.png"
    fig.parent.mkdir(parents=True)
    sensitivity_figure(sens).savefig(fig, dpi=40)
    comp = pd.DataFrame([{"item": 11, "quantity": "wing C max net lift", "unit": "N",
                          "paper": 0.15, "ours": 2.0, "ratio": 2.0 / 0.15, "basis": "prediction",
                          "assumption": "a", "mechanism": published.mechanism(
                              11, "wing C max net lift", 0.15, 2.0, sens)}])
    comp_csv = tmp_path / "results" / "validation" / "published_comparison.csv"
    comp.to_csv(comp_csv, index=False)
    inputs = ReportInputs(vehicle_tables=[str(comp_csv)], sensitivity=[str(sens_csv), str(fig)])
    info = {"created": "2026-01-01T00:00:00Z", "commit": "0" * 40, "dirty": False, "versions": {}}
    html = build_report(inputs, tmp_path / "out", info=info).read_text(encoding="utf-8")
    assert 'id="published-sensitivity"' in html
    assert "reaches the paper at x0.264" in html
    assert "sensitivity-ranges" in html and 'src="figures/sensitivity/' in html
    assert dataclasses.fields(ReportInputs)[-1].name == "sensitivity"


def test_the_hill_climb_finds_the_capacity_of_max_endurance_and_says_when_it_is_at_the_edge():
    caps = list(range(400, 1900, 100))
    calls = []

    def peaked(q):                      # one maximum at 1300 mAh
        calls.append(q)
        return 1000.0 - (q - 1300) ** 2 / 1e3

    r = sensitivity.best_endurance(peaked, caps, start_mAh=1700)
    assert (r["capacity_mAh"], r["at_edge"]) == (1300, False)
    assert r["endurance_s"] == pytest.approx(1000.0)
    # a move of 4 grid steps costs about 4 + 3 runs, not the 15 of a full scan, none repeated
    assert len(calls) == len(set(calls)) <= 8
    rising = sensitivity.best_endurance(lambda q: float(q), caps, start_mAh=1000)
    assert (rising["capacity_mAh"], rising["at_edge"]) == (1800, True)
    # the middle capacity when the start is not on the grid; nothing flies -> NaN
    assert sensitivity.best_endurance(peaked, caps, start_mAh=1234)["capacity_mAh"] == 1300
    none = sensitivity.best_endurance(lambda q: np.nan, caps, start_mAh=900)
    assert np.isnan(none["capacity_mAh"]) and none["endurance_s"] == 0.0


def test_a_best_capacity_on_the_edge_of_the_grid_says_the_optimum_may_lie_beyond_it():
    ts = pd.DataFrame({"capacity_mAh": [400, 1000, 1800]})
    assert "largest capacity of the trade space" in published._edge(ts, 1800.0)
    assert "smallest capacity" in published._edge(ts, 400.0)
    assert published._edge(ts, 1000.0) == "" and published._edge(ts, np.nan) == ""
