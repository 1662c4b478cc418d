"""Propagation of the parameter distribution: nested draws, statistics, linearised vs sampled."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fwav_ident.pipeline.propagation import (
    UNCERTAINTY_COLUMNS,
    bootstrap_quantile_ci,
    capacity_optimum,
    summarise,
)
from fwav_ident.uncertainty.distribution import Block
from fwav_ident.uncertainty.propagation import (
    Design,
    context_with,
    interpolated_endurance,
    linearised,
    nested_draws,
    parameter_moments,
)
from fwav_ident.uncertainty.sampler import JointSampler


def normal_block(key, names, mean, sd, corr=None):
    sd = np.asarray(sd, dtype=float)
    corr = np.eye(len(names)) if corr is None else np.asarray(corr, dtype=float)
    return Block(key, key.split("/")[0], "g", "f", dict(zip(names, mean, strict=True)),
                 normal=list(names), mean=np.asarray(mean, dtype=float),
                 cov=corr * np.outer(sd, sd))


def blocks(sd_scale=1.0):
    return [normal_block("servo", ["a1", "i0"], [0.42, 0.35], [0.004 * sd_scale, 0.003 * sd_scale]),
            normal_block("geartrain", ["p0"], [0.6], [0.01 * sd_scale]),
            normal_block("wing/B", ["GJ_Nm2", "gk_k2"], [0.15, 2.5], [0.003 * sd_scale,
                                                                    0.05 * sd_scale],
                         corr=[[1.0, 0.5], [0.5, 1.0]]),
            normal_block("battery", ["K1", "r0"], [0.0123, 0.008], [2e-4 * sd_scale,
                                                                   1e-4 * sd_scale])]


DESIGN = Design(2, 2, 8, ("B",), (400, 900), ("max_lift",))


def test_nested_draws_reproducible_and_split_by_block():
    s1, s2 = JointSampler(blocks(), seed=7), JointSampler(blocks(), seed=7)
    w1, o1, i1 = nested_draws(s1, "B", DESIGN)
    w2, o2, i2 = nested_draws(s2, "B", DESIGN)
    assert w1 == w2 and o1 == o2 and i1 == i2
    assert (len(w1), len(o1), len(i1)) == (2, 2, 8)
    # wing draws vary the wing only, servo draws the servo and geartrain, inner ones the battery
    assert len({d["wing/B"]["GJ_Nm2"] for d in w1}) == 2
    assert {d["servo"]["a1"] for d in w1} == {0.42}
    assert len({d["servo"]["a1"] for d in o1}) == 2 and len({d["geartrain"]["p0"] for d in o1}) == 2
    assert {d["wing/B"]["GJ_Nm2"] for d in o1} == {0.15}
    assert {d["battery"]["K1"] for d in o1} == {0.0123}
    assert len({d["battery"]["K1"] for d in i1}) == 8
    assert {d["servo"]["a1"] for d in i1} == {0.42}
    _, o3, _ = nested_draws(JointSampler(blocks(), seed=8), "B", DESIGN)
    assert o3 != o1
    # a held wing: one draw at the fitted values
    held = Design(0, 2, 8, ("B",), (400,), ("max_lift",))
    wh, _, _ = nested_draws(JointSampler(blocks(), seed=7), "B", held)
    assert len(wh) == 1 and wh[0]["wing/B"]["GJ_Nm2"] == 0.15 and held.n_draws == 16


def test_zero_covariance_gives_zero_width_band():
    """A synthetic case whose parameters are known exactly: every draw equal, a zero-width band
    and zero-width confidence intervals."""
    wings, outer, inner = nested_draws(JointSampler(blocks(0.0), seed=1), "B", DESIGN)
    assert all(d == wings[0] for d in wings)
    assert all(d == outer[0] for d in outer) and all(d == inner[0] for d in inner)

    def f(d):  # any deterministic function of the draw
        return 100.0 * d["wing/B"]["GJ_Nm2"] + 1e4 * d["battery"]["K1"]

    rows = [{"wing": "B", "capacity_mAh": 400, "objective": "max_lift", "draw": m * 8 + k,
             "max_net_lift_N": f({**o, "battery": i["battery"]}),
             "discharge_time_s": 400.0, "endurance_s": 380.0, "flies": 1.0}
            for m, o in enumerate(outer) for k, i in enumerate(inner)]
    s = summarise(pd.DataFrame(rows), n_resamples=200, seed=3)
    assert list(s.columns) == list(UNCERTAINTY_COLUMNS)
    r = s.iloc[0]
    for o in ("max_net_lift_N", "discharge_time_s", "endurance_s"):
        assert r[f"{o}_std"] == 0.0
        assert r[f"{o}_q05"] == r[f"{o}_q95"] == r[f"{o}_mean"]
        assert r[f"{o}_q05_lo"] == r[f"{o}_q05_hi"] == r[f"{o}_q95_hi"]
    assert r["p_flies"] == r["p_flies_lo"] == r["p_flies_hi"] == 1.0


def test_bootstrap_interval_covers_the_quantile_and_is_seeded():
    x = np.random.default_rng(0).normal(size=64)
    lo, hi = bootstrap_quantile_ci(x, 0.95, n_resamples=500, seed=11)
    assert lo < np.quantile(x, 0.95) <= hi
    assert (lo, hi) == bootstrap_quantile_ci(x, 0.95, n_resamples=500, seed=11)
    # 64 draws put few samples in a tail: the interval of q95 is wider than that of the median
    mlo, mhi = bootstrap_quantile_ci(x, 0.5, n_resamples=500, seed=11)
    assert hi - lo > mhi - mlo


def test_linearised_agrees_with_sampling_on_a_linear_output_and_not_at_an_edge():
    """Linearised vs sampled standard deviation: equal (within 25 %) on an output linear in the
    parameters, far apart on one at a feasibility edge (``max(0, .)``), where the sampled band is
    the one to report."""
    bl = blocks()
    g = {("wing/B", "GJ_Nm2"): 300.0, ("wing/B", "gk_k2"): 8.0, ("servo", "a1"): -50.0,
         ("battery", "K1"): 2000.0}

    def lin(d):
        return sum(c * d[k][n] for (k, n), c in g.items())

    lin0 = lin({b.key: dict(b.values) for b in bl})

    def outputs(d):
        x = lin(d) - lin0
        return {"far": x, "edge": max(0.0, x + 0.1)}   # the edge sits 0.1 below the mean

    res = linearised(outputs, bl, ["far", "edge"], step_sd=0.01)
    labels, _, cov = parameter_moments(bl)
    gv = np.array([g.get(lab, 0.0) for lab in labels])
    exact = float(np.sqrt(gv @ cov @ gv))
    assert res["std"]["far"] == pytest.approx(exact, rel=1e-9)
    draws = JointSampler(bl, seed=20190101).draws(64)
    y = np.array([[outputs(d)["far"], outputs(d)["edge"]] for d in draws])
    sampled = y.std(axis=0, ddof=1)
    assert abs(res["std"]["far"] / sampled[0] - 1) < 0.25
    # at the mean the edge output is on its sloped side: the linearisation sees the full slope,
    # the draws see a kink (a part of them sits at zero)
    assert abs(res["std"]["edge"] / sampled[1] - 1) > 0.25
    assert np.mean(y[:, 1] == 0.0) > 0.25
    assert res["std"]["edge"] == pytest.approx(res["std"]["far"], rel=1e-9)


def test_interpolated_endurance_resolves_the_crossing_inside_a_step():
    h = {"t_s": [0.0, 2.0, 4.0, 6.0], "flying": [True, True, False, False],
         "net_lift_N": [0.3, 0.1, -0.3, -0.5]}
    # flying_time counts steps 0 and 1 (4 s); the net lift crosses zero a quarter into step 1
    assert interpolated_endurance(h, 8.0, 2.0) == pytest.approx(2.5)
    h2 = {**h, "flying": [False, True, True, True], "net_lift_N": [-0.1, 0.3, 0.2, 0.1]}
    assert interpolated_endurance(h2, 8.0, 2.0) == pytest.approx(6.0 + 1.5)


def test_capacity_optimum_spread():
    rows = []
    for draw in range(10):
        best = 900 if draw < 7 else 1000
        for q in (800, 900, 1000):
            rows.append({"wing": "C", "objective": "max_lift", "draw": draw, "capacity_mAh": q,
                         "endurance_s": 100.0 + (q == best)})
    opt = capacity_optimum(pd.DataFrame(rows))
    got = dict(zip(opt["capacity_mAh"], opt["fraction_optimal"], strict=True))
    assert got == {900: 0.7, 1000: 0.3}
    assert set(opt.loc[opt["in_spread"], "capacity_mAh"]) == {900, 1000}


def test_context_with_replaces_drawn_values(vehicle_ctx):
    d = {"servo": {"a1": 0.5, "not_a_servo_parameter": 1.0}, "wing/C": {"GJ_Nm2": 0.2},
         "battery": {"K1": 0.02}}
    c = context_with(vehicle_ctx, d, "C")
    assert c.servo["a1"] == 0.5 and "not_a_servo_parameter" not in c.servo
    assert c.battery["K1"] == 0.02 and c.battery["K2"] == vehicle_ctx.battery["K2"]
    assert c.wing("C").GJ_Nm2 == 0.2
    assert vehicle_ctx.wing("C").GJ_Nm2 != 0.2          # the original is unchanged


def test_design_from_config_defaults_to_the_trade_space():
    cfg = {"uncertainty": {"n_draws": 64, "propagation": {}},
           "mission": {"tradespace": {"wings": ["A", "B"], "capacities_mAh": [400, 500],
                                      "objectives": ["max_lift", "endurance"]}}}
    d = Design.from_config(cfg)
    assert (d.draws_wing, d.draws_servo, d.draws_battery, d.n_draws) == (4, 2, 8, 64)
    assert d.wings == ("A", "B") and d.capacities == (400, 500)
    with pytest.raises(ValueError, match="draws_servo"):
        Design.from_config({**cfg, "uncertainty": {"propagation": {"draws_servo": 0}}})
    with pytest.raises(ValueError, match="replaced by draws_wing"):
        Design.from_config({**cfg, "uncertainty": {"propagation": {"draws_wing_servo": 8}}})


def test_grouped_sobol_of_a_linear_output_matches_its_variance_shares():
    """Known answer: on y = g . p the grouped first-order and total indices are the groups'
    variance shares; correlations inside a block are kept."""
    from fwav_ident.uncertainty.attribution import grouped_sobol

    bl = blocks()
    labels, _, cov = parameter_moments(bl)
    g = {("wing/B", "GJ_Nm2"): 300.0, ("wing/B", "gk_k2"): 8.0, ("servo", "a1"): -50.0,
         ("servo", "i0"): 40.0, ("geartrain", "p0"): 10.0, ("battery", "K1"): 2000.0}
    rows = {r["group"]: r for r in grouped_sobol(g, labels, cov, n=2048, seed=5)}
    assert set(rows) == {"servo", "geartrain", "wing", "battery"}
    assert sum(r["share"] for r in rows.values()) == pytest.approx(1.0)
    wing = rows["wing"]
    gw = np.array([300.0, 8.0])
    cw = np.array([[0.003**2, 0.5 * 0.003 * 0.05], [0.5 * 0.003 * 0.05, 0.05**2]])
    assert wing["share"] * wing["variance"] == pytest.approx(gw @ cw @ gw)
    for r in rows.values():
        assert abs(r["S1"] - r["share"]) < max(0.05, 2 * r["S1_conf"])
        assert abs(r["ST"] - r["share"]) < max(0.05, 2 * r["ST_conf"])
    # the largest share is the wing's here: the measurement that would narrow y most
    assert max(rows.values(), key=lambda r: r["ST"])["group"] == "wing"


def test_collect_and_report_section_show_bands_optimum_and_attribution(tmp_path, monkeypatch):
    """The collect step writes the contract's columns and figures; the report's uncertainty
    section renders the bands, the capacity optimum's spread, the attribution table and the
    three figures."""
    from fwav_ident.pipeline.propagation import (
        ATTRIBUTION_COLUMNS,
        collect,
        collect_attribution,
    )
    from fwav_ident.pipeline.report import build_report
    from test_report import FIXED_INFO, fabricate_results, section, tables_of

    monkeypatch.chdir(tmp_path)
    inputs = fabricate_results(tmp_path)
    rng = np.random.default_rng(0)
    rows = [{"wing": "C", "capacity_mAh": q, "objective": "max_lift", "draw": d, "outer": d // 4,
             "inner": d % 4, "max_net_lift_N": 1.0 - q / 2000 + 0.01 * rng.normal(),
             "discharge_time_s": q * 1.1, "endurance_s": q * (1.2 - q / 1000) + rng.normal(),
             "flies": 1.0} for q in (800, 900, 1000) for d in range(16)]
    sim = Path("results/sim")
    (sim / "uncertainty/draws").mkdir(parents=True, exist_ok=True)
    pd.DataFrame(rows).to_csv(sim / "uncertainty/draws/C_0.csv", index=False)
    out = sim / "tradespace_uncertainty.csv"
    summary = collect([str(sim / "uncertainty/draws/C_0.csv")], {"uncertainty": {"seed": 1}},
                      out, sim / "tradespace_uncertainty_optimum.csv",
                      Path("results/figures/uncertainty/endurance_bands.png"),
                      Path("results/figures/uncertainty/net_lift_bands.png"))
    assert list(pd.read_csv(out).columns) == list(UNCERTAINTY_COLUMNS)
    assert len(summary) == 3 and (summary["n_draws"] == 16).all()
    v = Path("results/validation")
    (v / "variance_attribution").mkdir(parents=True, exist_ok=True)
    att = pd.DataFrame([{"wing": "C", "capacity_mAh": 900, "objective": "max_lift",
                         "output": o, "group": g, "S1": s, "S1_conf": 0.02, "ST": s,
                         "ST_conf": 0.02, "share": s, "mean": 1.0, "linearised_sd": 0.1,
                         "n_outer_models": 12, "variance": 0.01}
                        for o in ("endurance_s", "max_net_lift_N")
                        for g, s in (("wing", 0.7), ("servo", 0.2), ("battery", 0.1))])
    att.to_csv(v / "variance_attribution/C.csv", index=False)
    collect_attribution([str(v / "variance_attribution/C.csv")], v / "variance_attribution.csv",
                        Path("results/figures/uncertainty/variance_attribution.png"))
    assert list(pd.read_csv(v / "variance_attribution.csv").columns)[:len(ATTRIBUTION_COLUMNS)] \
        == list(ATTRIBUTION_COLUMNS)
    inputs.uncertainty = [str(out), str(v / "variance_attribution.csv")]
    html = build_report(inputs, tmp_path / "out", info=FIXED_INFO).read_text(encoding="utf-8")
    sec = section(html, "uncertainty")
    tables = {t["attrs"].get("id"): t for t in tables_of(sec)}
    bands = tables["bands-table"]["rows"]
    assert len(bands) == 4 and bands[1][:4] == ["C", "800", "max_lift", "16"]
    assert tables["optimum-table"]["rows"][1][:3] == ["C", "max_lift", "800"]
    att_rows = tables["attribution-table"]["rows"][1:]
    assert len(att_rows) == 6 and att_rows[0][3] == "wing"
    for name in ("endurance_bands.png", "net_lift_bands.png",
                 "variance_attribution.png"):
        assert name in sec
    assert "which measurement would narrow" in sec


def test_linearised_step_per_block():
    """A step per block: a kink within one standard deviation of a parameter is seen by a full
    step and not by a quarter step."""
    bl = blocks()

    def f(d):
        x = (d["battery"]["K1"] - 0.0123) / 2e-4          # in standard deviations
        return {"y": x + (5.0 * (x - 0.5) if x > 0.5 else 0.0)}

    full = linearised(f, bl, ["y"])["std"]["y"]
    quarter = linearised(f, bl, ["y"], step_sd={"battery": 0.25})["std"]["y"]
    assert quarter == pytest.approx(1.0, rel=1e-9)
    assert full > 2.0


def test_wing_drawn_with_the_servo():
    """``wing_with_servo``: the wing's block is drawn in the servo-and-geartrain draws (M = S
    wing-and-servo draws), the wing draw itself held; it needs ``draws_wing: 0``."""
    d = Design(0, 3, 2, ("B",), (400,), ("max_lift",), wing_with_servo=True)
    wings, outer, inner = nested_draws(JointSampler(blocks(), seed=5), "B", d)
    assert d.n_wing_tables == 1 and d.n_draws == 6 and "expanded" in d.label
    assert wings[0]["wing/B"] == {"GJ_Nm2": 0.15, "gk_k2": 2.5}
    gj = [o["wing/B"]["GJ_Nm2"] for o in outer]
    assert len(set(gj)) == 3 and all(g != 0.15 for g in gj)
    assert len({o["servo"]["a1"] for o in outer}) == 3
    # the servo columns are those of the design without the wing (common random numbers)
    _, o2, _ = nested_draws(JointSampler(blocks(), seed=5), "B",
                            Design(0, 3, 2, ("B",), (400,), ("max_lift",)))
    assert [o["servo"] for o in outer] == [o["servo"] for o in o2]
    with pytest.raises(ValueError, match="draws_wing must be 0"):
        Design(2, 3, 2, ("B",), (400,), ("max_lift",), wing_with_servo=True)
    cfg = {"mission": {"tradespace": {"wings": ["B"], "capacities_mAh": [400],
                                      "objectives": ["max_lift"]}},
           "uncertainty": {"propagation": {"wing_with_servo": True}}}
    d = Design.from_config(cfg)
    assert d.wing_with_servo and d.draws_wing == 0


def test_the_shipped_run_propagates_64_draws_of_every_trade_space_case():
    import yaml

    cfg: dict = {}
    for f in ("config.yaml", "mission.yaml"):
        cfg.update(yaml.safe_load((Path(__file__).resolve().parents[1] / "config" / f)
                                  .read_text(encoding="utf-8")))
    d = Design.from_config(cfg)
    assert d.n_draws == 64 == int(cfg["uncertainty"]["n_draws"])
    assert (d.wing_with_servo, d.draws_wing, d.draws_servo, d.draws_battery) == (True, 0, 8, 8)
    ts = cfg["mission"]["tradespace"]
    assert (d.wings, d.capacities, d.objectives) == (tuple(ts["wings"]),
                                                     tuple(ts["capacities_mAh"]),
                                                     tuple(ts["objectives"]))
    assert len(d.wings) * len(d.capacities) * len(d.objectives) == 120
