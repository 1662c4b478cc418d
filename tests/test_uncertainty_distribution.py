"""Joint parameter distribution and its seeded sampler (docs/uncertainty.md)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from fwav_ident.uncertainty.distribution import (
    Profile,
    UncertaintyError,
    block_from_paramfile,
    check_psd,
    prior_block,
    summary_rows,
)
from fwav_ident.uncertainty.sampler import JointSampler, unit_cube, with_values


def _file(params, correlation=None, flags=None, model="battery", profiles=None):
    d = {"model": model, "group": "g", "form": "f", "statistics": {"success": True},
         "parameters": {n: {"value": v, "stderr": se, "vary": vary, "min": lo, "max": hi}
                        for n, (v, se, vary, lo, hi) in params.items()},
         "correlation": correlation or {}, "flags": flags or []}
    if profiles:
        d["profiles"] = profiles
    return d


def test_zero_covariance_gives_identical_draws():
    d = _file({"a": (1.5, 0.0, True, 0, 10), "b": (-2.0, 0.0, True, -5, 5),
               "c": (3.0, None, False, None, None)})
    block = block_from_paramfile(d)
    assert block.drawn == [] and sorted(block.held) == ["a", "b"]
    draws = JointSampler([block], seed=1).draws(16)
    assert all(x == {"battery": {"a": 1.5, "b": -2.0, "c": 3.0}} for x in draws)


def test_draws_reproducible_from_seed_and_differ_between_seeds():
    d = _file({"a": (1.0, 0.1, True, None, None), "b": (2.0, 0.3, True, None, None)},
              {"a,b": 0.8})
    b = block_from_paramfile(d)
    x1 = JointSampler([b], seed=7).matrix(32)[1]
    x2 = JointSampler([b], seed=7).matrix(32)[1]
    x3 = JointSampler([b], seed=8).matrix(32)[1]
    np.testing.assert_array_equal(x1, x2)
    assert not np.allclose(x1, x3)
    for method in ("sobol", "lhs"):
        np.testing.assert_array_equal(unit_cube(10, 3, seed=3, method=method),
                                      unit_cube(10, 3, seed=3, method=method))


def test_normal_draws_match_mean_and_covariance():
    d = _file({"a": (1.0, 0.1, True, None, None), "b": (2.0, 0.3, True, None, None)},
              {"a,b": -0.9})
    x = JointSampler([block_from_paramfile(d)], seed=2).matrix(4096)[1]
    np.testing.assert_allclose(x.mean(axis=0), [1.0, 2.0], atol=0.01)
    np.testing.assert_allclose(x.std(axis=0), [0.1, 0.3], rtol=0.03)
    assert np.corrcoef(x.T)[0, 1] == pytest.approx(-0.9, abs=0.01)


def test_psd_roundoff_repair_and_rejection():
    ok = np.array([[1.0, 0.5], [0.5, 1.0]])
    same, note = check_psd(ok, ["a", "b"])
    assert note is None and same is ok
    # a correlation rounded past 1 by 1e-5: repaired, with a note, and PSD afterwards
    slightly = np.array([[1.0, 1.00001], [1.00001, 1.0]])
    fixed, note = check_psd(slightly, ["a", "b"])
    assert note and "repaired" in note
    assert np.linalg.eigvalsh(fixed).min() >= -1e-12
    np.testing.assert_allclose(np.diag(fixed), 1.0)
    bad = np.array([[1.0, 0.9, -0.9], [0.9, 1.0, 0.9], [-0.9, 0.9, 1.0]])
    with pytest.raises(UncertaintyError, match="not positive semi-definite"):
        check_psd(bad, ["a", "b", "c"], "results/params/x.json")


def test_non_psd_file_is_refused_and_repair_is_logged():
    bad = _file({"a": (1.0, 0.1, True, None, None), "b": (1.0, 0.1, True, None, None),
                 "c": (1.0, 0.1, True, None, None)}, {"a,b": 0.9, "a,c": -0.9, "b,c": 0.9})
    with pytest.raises(UncertaintyError, match="x.json"):
        block_from_paramfile(bad, where="x.json")
    near = _file({"a": (1.0, 0.1, True, None, None), "b": (1.0, 0.1, True, None, None)},
                 {"a,b": 1.00002})
    block = block_from_paramfile(near)
    assert any("repaired" in n for n in block.notes)


def test_profile_draws_follow_the_profile():
    # a profile that is not normal: chi^2 rising linearly, exp(-d/2) an exponential on [0, 8]
    grid = np.linspace(0.0, 8.0, 33)
    d = _file({"k": (0.0, 0.5, True, 0.0, 8.0), "m": (5.0, 0.2, True, None, None)},
              {"k,m": 0.5}, flags=[{"parameter": "k", "code": "at_bound"}],
              profiles={"k": {"values": grid.tolist(), "delta_chi2_scaled": (2 * grid).tolist()}})
    block = block_from_paramfile(d)
    assert block.method_of("k") == "profile" and block.method_of("m") == "normal"
    x = JointSampler([block], seed=5).matrix(2048)[1]
    k = x[:, block.drawn.index("k")]
    trunc = stats.truncexpon(b=8.0)   # density exp(-x) on [0, 8]
    assert stats.kstest(k, trunc.cdf).pvalue > 0.01
    assert k.mean() == pytest.approx(trunc.mean(), rel=0.03)
    # the normal parameter is drawn from its conditional normal given k: still correlated
    assert np.corrcoef(k, x[:, block.drawn.index("m")])[0, 1] > 0.3


def test_at_bound_without_profile_is_a_normal_cut_at_the_bound():
    d = _file({"tau": (2000.0, 100.0, True, 1.0, 2000.0)},
              flags=[{"parameter": "tau", "code": "at_bound"}])
    block = block_from_paramfile(d)
    assert block.profiles["tau"].source == "quadratic fallback"
    x = JointSampler([block], seed=1).matrix(1024)[1][:, 0]
    assert x.max() <= 2000.0 and x.min() >= 2000.0 - 400.0
    # half normal: mean 2000 - s*sqrt(2/pi)
    assert x.mean() == pytest.approx(2000 - 100 * np.sqrt(2 / np.pi), abs=3.0)


def test_flat_profile_without_profile_and_unidentified_wing_use_priors():
    d = _file({"GJ_Nm2": (0.05, None, False, 0.005, 2.0), "gk_k2": (1.0, 0.1, True, 0.2, 10)},
              model="wing", flags=[{"parameter": "GJ_Nm2", "code": "flat_profile"}])
    block = block_from_paramfile(d)
    assert block.key == "wing/g" and block.method_of("GJ_Nm2") == "prior"
    x = JointSampler([block], seed=1).matrix(512)[1][:, block.drawn.index("GJ_Nm2")]
    assert x.min() >= 0.005 and x.max() <= 2.0
    # log-uniform: log10 uniform on [log10 0.005, log10 2]
    lo, hi = np.log10(0.005), np.log10(2.0)
    assert stats.kstest(np.log10(x), stats.uniform(lo, hi - lo).cdf).pvalue > 0.01
    wing = prior_block("wing/D", "wing", "D", "torsion-gk", {"GJ_Nm2": 0.05, "gk_k2": 1.0},
                       {"GJ_Nm2": (0.005, 2.0), "gk_k2": (0.2, 10.0)}, "no bench logs")
    assert wing.drawn == ["GJ_Nm2", "gk_k2"]
    rows = summary_rows([block, wing])
    assert {r["method"] for r in rows} == {"prior", "normal"}


def test_blocks_are_independent_and_only_keeps_other_blocks_fixed():
    a = block_from_paramfile(_file({"x": (1.0, 0.1, True, None, None)}, model="servo"))
    b = block_from_paramfile(_file({"y": (2.0, 0.2, True, None, None)}, model="battery"))
    s = JointSampler([a, b], seed=3)
    cols, x = s.matrix(1024)
    assert cols == [("servo", "x"), ("battery", "y")]
    assert abs(np.corrcoef(x.T)[0, 1]) < 0.1
    only = s.draws(8, only=["battery"])
    assert all(d["servo"]["x"] == 1.0 for d in only)
    np.testing.assert_allclose([d["battery"]["y"] for d in only], x[:8, 1])


def test_failed_fit_refused_and_with_values_copies():
    d = _file({"a": (1.0, 0.1, True, None, None)})
    d["statistics"]["success"] = False
    with pytest.raises(UncertaintyError, match="did not succeed"):
        block_from_paramfile(d)
    d["statistics"]["success"] = True
    e = with_values(d, {"a": 3.0})
    assert e["parameters"]["a"]["value"] == 3.0 and d["parameters"]["a"]["value"] == 1.0


def test_profile_needs_two_points():
    with pytest.raises(UncertaintyError, match="two distinct"):
        Profile(np.array([1.0]), np.array([0.0]))


def test_distribution_table_states_every_draw_and_the_unidentified_wing(tmp_path):
    import json

    import pandas as pd

    from fwav_ident.pipeline.uncertainty import distribution_table

    bat = _file({"K1": (0.26, 0.02, True, 0.0, 1.0), "tau_b": (1999.95, 180.0, True, 1.0, 2000.0)},
                {"K1,tau_b": 0.97}, flags=[{"parameter": "tau_b", "code": "at_bound"},
                                           {"parameter": "K1,tau_b", "code": "high_correlation"}])
    wing = _file({"GJ_Nm2": (0.05, 0.001, True, 0.005, 2.0), "gk_k2": (2.5, 0.01, True, 0.2, 10)},
                 model="wing")
    wing["group"] = "A"
    paths = []
    for name, d in (("battery.json", bat), ("A.json", wing)):
        (tmp_path / name).write_text(json.dumps(d))
        paths.append(str(tmp_path / name))
    config = {"models": {"wing": ["A", "D"]},
              "vehicle": {"wings": {"D": {"GJ_Nm2": 0.05}}, "aero": {"gk_k2": 1.0}}}
    out = tmp_path / "dist.csv"
    distribution_table(paths, config, str(out))
    df = pd.read_csv(out, dtype=str, keep_default_na=False)
    method = {(r.block, r.parameter): r.method for r in df.itertuples() if r.parameter}
    assert method == {("battery", "K1"): "normal", ("battery", "tau_b"): "profile",
                      ("wing/A", "GJ_Nm2"): "normal", ("wing/A", "gk_k2"): "normal",
                      ("wing/D", "GJ_Nm2"): "prior", ("wing/D", "gk_k2"): "prior"}
    notes = " ".join(df[df.method == "note"].detail)
    assert "wing_not_identified" in notes and "tau_b: at_bound" in notes
    assert "K1: high_correlation and no profile" in notes
