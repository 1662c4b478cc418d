"""Leave-one-log-out predictive checks and the uncertainty section of the report."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from fwav_ident.pipeline import uncertainty as stage
from fwav_ident.pipeline.report import build_report
from fwav_ident.uncertainty.heldout import form_summary, leave_one_out, refit
from fwav_ident.uncertainty.problems import FitProblem
from test_report import FIXED_INFO, fabricate_results, section, tables_of


def _line_problem(quadratic_truth=0.0, seed=4):
    """Three 'logs' of y = 1 + 2 x (+ c x^2) at different x ranges, noise 0.05; model a + b x."""
    rng = np.random.default_rng(seed)
    logs = {}
    for k, (lo, hi) in enumerate([(0, 1), (1, 2), (2, 3)]):
        x = np.linspace(lo, hi, 40)
        logs[f"log{k}"] = (x, 1 + 2 * x + quadratic_truth * x**2 + rng.normal(0, 0.05, x.size))

    def residual(vals, ids):
        return np.concatenate([vals["a"] + vals["b"] * logs[i][0] - logs[i][1] for i in ids])

    def metrics(vals, i):
        r = residual(vals, [i])
        return {"rmse": float(np.sqrt(np.mean(r**2))), "n_points": r.size}

    X = np.concatenate([logs[i][0] for i in logs])
    Y = np.concatenate([logs[i][1] for i in logs])
    b, a = np.polyfit(X, Y, 1)
    return FitProblem("geartrain", "line", "g", list(logs), {"a": a, "b": b}, ["a", "b"],
                      ["a", "b"], {"a": (-10, 10), "b": (-10, 10)}, residual, metrics, "W"), logs


def test_refit_without_a_log_reaches_the_least_squares_optimum_of_the_others():
    pr, logs = _line_problem()
    values, facts = refit(pr, ["log0", "log1"], max_nfev=20)
    X = np.concatenate([logs[i][0] for i in ("log0", "log1")])
    Y = np.concatenate([logs[i][1] for i in ("log0", "log1")])
    b, a = np.polyfit(X, Y, 1)
    assert values["a"] == pytest.approx(a, abs=1e-6) and values["b"] == pytest.approx(b, abs=1e-6)
    assert facts["converged"] and facts["cost_end"] <= facts["cost_start"]


def test_heldout_error_exposes_a_misspecified_form():
    good, _ = _line_problem()
    rows = leave_one_out(good, max_nfev=20, statistics={"aic": -1.0, "bic": 2.0})
    assert [r["left_out"] for r in rows] == ["log0", "log1", "log2"]
    assert all(r["n_fit_logs"] == 2 and r["aic"] == -1.0 for r in rows)
    # a correct form: held-out error close to the noise (0.05), a little above in-sample
    h = np.array([r["rmse_heldout"] for r in rows])
    assert np.all(h < 0.08) and np.all(h >= np.array([r["rmse_joint"] for r in rows]) - 1e-3)
    bad, _ = _line_problem(quadratic_truth=0.5)
    rows_bad = leave_one_out(bad, max_nfev=20)
    # a straight line through a parabola: extrapolating to the outer logs fails far beyond noise
    assert rows_bad[0]["rmse_heldout"] > 2 * rows_bad[0]["rmse_joint"]
    assert rows_bad[0]["rmse_heldout"] > 10 * 0.05
    summary = form_summary(rows + rows_bad)
    assert len(summary) == 1 and summary[0]["n_logs"] == 6


def test_a_single_log_group_has_nothing_to_leave_out():
    pr, _ = _line_problem()
    pr.run_ids = ["log0"]
    assert leave_one_out(pr) == []


def test_stage_writes_a_note_for_groups_it_cannot_check(tmp_path):
    qc = tmp_path / "a.json"
    qc.write_text(json.dumps({"run_id": "a", "status": "rejected", "metadata": {}, "path": "x",
                              "sha256": ""}))
    ident, held = tmp_path / "ident.json", tmp_path / "held.csv"
    stage.check_group("battery", "g", [str(qc)], [str(tmp_path / "a.parquet")], [], {},
                      str(ident), str(held))
    assert json.loads(ident.read_text())["rows"][0]["note"].startswith("not checked")
    assert "no accepted logs" in pd.read_csv(held)["note"][0]
    off = {"uncertainty": {"heldout": {"wing": False}}}
    stage.check_group("wing", "A", [str(qc)], [], [], off, str(ident), str(held))
    assert "switched off" in pd.read_csv(held)["note"][0]


def test_linearised_refit_is_exact_on_a_linear_problem_and_costs_no_evaluation():
    from fwav_ident.uncertainty.fisher import jacobian_blocks

    pr, _ = _line_problem()
    blocks = jacobian_blocks(pr)
    calls = []
    inner = pr.residual_fn
    pr.residual_fn = lambda v, ids: calls.append(ids) or inner(v, ids)
    lin = leave_one_out(pr, blocks=blocks)
    full = leave_one_out(pr, max_nfev=20)
    for a, b in zip(lin, full, strict=True):
        assert a["refit"] == "gauss-newton" and b["refit"] == "trust-region"
        assert a["rmse_heldout"] == pytest.approx(b["rmse_heldout"], rel=1e-5)
    assert len(calls) > 0           # the trust-region refits evaluate the residual ...
    calls.clear()
    leave_one_out(pr, blocks=blocks)
    assert calls == []              # ... the linearised ones do not (metrics use their own)


def _write_csv(path: Path, rows: list[dict]) -> str:
    with open(path, "w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return str(path)


def test_report_section_shows_fisher_table_and_heldout_errors(tmp_path):
    inputs = fabricate_results(tmp_path)
    v = tmp_path / "results" / "validation"
    v.mkdir(parents=True, exist_ok=True)
    ident = _write_csv(v / "identifiability.csv", [
        {"model": "battery", "group": "pack", "form": "rate-kernel", "n_logs": 1,
         "n_parameters": 10, "rank": 10, "condition": 3.2e9, "identifiable": False,
         "weak_combination": "+0.71 K1 -0.70 K2", "relative_sd": 3.06,
         "parameters": "K1 K2", "suggested_test": "a discharge at a second C-rate", "note": ""}])
    held = _write_csv(v / "heldout_battery.csv", [
        {"model": "battery", "group": "pack", "form": f, "left_out": lo, "n_fit_logs": 1,
         "unit": "V", "rmse_heldout": h, "rmse_joint": 0.004, "n_points": 100,
         "dt_100pct_s_heldout": dt, "dt_100pct_s_joint": 1.0, "converged": True,
         "evaluations": 40, "aic": aic, "bic": aic + 10, "largest_shift": "K1 +1.0%", "note": ""}
        for f, aic, h, dt in (("rate-kernel", -100.0, 0.010, -6.5), ("kibam", -50.0, 0.030, 9.0))
        for lo in ("a", "b")])
    dist = _write_csv(v / "parameter_distribution.csv", [
        {"block": "battery", "group": "pack", "form": "rate-kernel", "parameter": "tau_b",
         "method": "profile", "value": 2000.0, "sd": 180.0, "detail": "quadratic fallback"},
        {"block": "battery", "group": "pack", "form": "rate-kernel", "parameter": "",
         "method": "note", "value": "", "sd": "", "detail": "tau_b: at_bound, no profile"}])
    inputs.uncertainty = [ident, held, dist]
    html = build_report(inputs, tmp_path / "out", info=FIXED_INFO).read_text(encoding="utf-8")
    sec = section(html, "uncertainty")
    tables = {t["attrs"].get("id"): t for t in tables_of(sec)}
    fisher = tables["fisher-table"]["rows"][1]
    assert fisher[:4] == ["battery", "pack", "rate-kernel", "1"]
    assert fisher[6] == "no" and "K1" in fisher[7] and "second C-rate" in fisher[8]
    forms = {r[2]: r for r in tables["heldout-forms"]["rows"][1:]}
    assert forms["rate-kernel"][5] == "0.01" and forms["kibam"][5] == "0.03"
    assert forms["kibam"][8] == "9"
    assert len(tables["heldout-table"]["rows"]) == 5
    assert tables["distribution-table"]["rows"][1][:3] == ["battery", "tau_b", "profile"]
    assert "tau_b at its 2000 s upper bound" in sec     # fabricated files flag tau_b at_bound
    assert "lowest held-out error rate-kernel, lowest AIC rate-kernel" in sec


def test_report_section_says_not_produced_without_inputs(tmp_path):
    inputs = fabricate_results(tmp_path)
    html = build_report(inputs, tmp_path / "out", info=FIXED_INFO).read_text(encoding="utf-8")
    assert "not produced" in section(html, "uncertainty")
