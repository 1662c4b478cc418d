"""The report's uncertainty pieces outside its own section: the Fisher check beside each fit, and
the predicted band in the flight table (also rendered in Chromium, test_report_browser.py)."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pandas as pd

from fwav_ident.pipeline.flight import validate_flight_log
from fwav_ident.pipeline.flight_band import band_options
from fwav_ident.pipeline.report import build_report
from test_report import FIXED_INFO, fabricate_results, section, tables_of

SECOND_RATE = ("a discharge at a second C-rate (at least 1.5x apart from the present ones) to "
               "separate the rate terms")


def _write_csv(path: Path, rows: list[dict]) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="", encoding="utf-8") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return str(path)


def uncertainty_inputs(root: Path, propagation: bool = True) -> list[str]:
    """identifiability.csv (the battery's one-rate design flagged) and, with ``propagation``, the
    trade space with bands and the variance attribution, as the workflow writes them."""
    from fwav_ident.pipeline.propagation import collect, collect_attribution

    v, sim = root / "results" / "validation", root / "results" / "sim"
    ident = _write_csv(v / "identifiability.csv", [
        {"model": "battery", "group": "example-2s-370", "form": "rate-kernel", "n_logs": 1,
         "n_parameters": 10, "rank": 10, "condition": 3.2e9, "identifiable": False,
         "weak_combination": "+0.71 K1 -0.70 K2", "relative_sd": 3.06, "parameters": "K1 K2",
         "suggested_test": SECOND_RATE, "note": ""},
        {"model": "servo", "group": "example-s9352", "form": "linear-bandwidth", "n_logs": 4,
         "n_parameters": 6, "rank": 6, "condition": 2.9e3, "identifiable": True,
         "weak_combination": "", "relative_sd": "", "parameters": "a0 k_tau",
         "suggested_test": "", "note": ""}])
    if not propagation:
        return [ident]
    rng = np.random.default_rng(0)
    draws = sim / "uncertainty" / "draws" / "C_0.csv"
    draws.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame([{"wing": "C", "capacity_mAh": q, "objective": "max_lift", "draw": d,
                   "outer": d // 4, "inner": d % 4,
                   "max_net_lift_N": 1.0 - q / 2000 + 0.01 * rng.normal(),
                   "discharge_time_s": q * 1.1, "endurance_s": q * 0.3 + rng.normal(),
                   "flies": 1.0} for q in (800, 900) for d in range(8)]).to_csv(draws, index=False)
    figs = root / "results" / "figures" / "uncertainty"
    hist = sim / "uncertainty" / "histories" / "C_0.csv"
    hist.parent.mkdir(parents=True, exist_ok=True)
    pd.DataFrame([{"wing": "C", "capacity_mAh": q, "objective": "max_lift", "draw": d, "t_s": t,
                   "net_lift_N": 0.3 - t / (400 + 10 * d)} for q in (800, 900) for d in range(8)
                  for t in np.arange(0.0, 300.0 + 4 * d, 2.0)]).to_csv(hist, index=False)
    collect([str(draws)], {"uncertainty": {"seed": 1}}, sim / "tradespace_uncertainty.csv",
            sim / "tradespace_uncertainty_optimum.csv", figs / "endurance_bands.png",
            figs / "net_lift_bands.png", history_csvs=[str(hist)],
            figure_history=figs / "net_lift_discharge_bands.png")
    att = _write_csv(v / "variance_attribution" / "C.csv", [
        {"wing": "C", "capacity_mAh": 900, "objective": "max_lift", "output": o, "group": g,
         "S1": s, "S1_conf": 0.02, "ST": s, "ST_conf": 0.02, "share": s, "mean": 1.0,
         "linearised_sd": 0.1, "n_outer_models": 12, "variance": 0.01}
        for o in ("endurance_s", "max_net_lift_N") for g, s in (("wing", 0.7), ("servo", 0.3))])
    collect_attribution([att], v / "variance_attribution.csv", figs / "variance_attribution.png")
    return [ident, str(sim / "tradespace_uncertainty.csv"),
            str(sim / "tradespace_uncertainty_optimum.csv"), str(v / "variance_attribution.csv")]


def flight_with_band(root: Path, inputs) -> None:
    """Overwrite the fabricated flight validation with one that carries a predicted band (a
    stand-in model; the wing identified with a 2 % spread)."""
    flight = json.loads(Path(inputs.flight[0]).read_text())
    segs = [{**s, "voltage_V": 7.8, "pitch_rad": 0.3, "current_A": 3.5, "airspeed_m_s": 5.0,
             "plunge_amplitude_rad": 0.4} for s in flight["segments"]] * 2
    fpath = root / "flight_in.json"
    fpath.write_text(json.dumps({**flight, "segments": segs}))
    files = {}
    for m, params in (("servo", {"k_tau": 0.45}), ("geartrain", {"p0": 0.6}),
                      ("wing", {"GJ_Nm2": 0.15, "gk_k2": 2.5})):
        files[m] = root / f"{m}_band.json"
        files[m].write_text(json.dumps({
            "model": m, "group": "C", "form": "f", "statistics": {"success": True},
            "parameters": {k: {"value": x, "stderr": 0.02 * x, "vary": True, "min": 0.0,
                               "max": 10.0} for k, x in params.items()}}))

    def model(conditions, *, wing_params=None, **_kw):
        lift = 3.6 * (wing_params["GJ_Nm2"] / 0.15) ** 0.4
        ph = np.arange(32) / 32
        return {"lift_N": lift, "current_A": 2.0 + 0.4 * lift, "power_W": 25.0,
                "phase": ph.tolist(), "plunge_rad": (0.4 * np.sin(2 * np.pi * ph)).tolist()}

    validate_flight_log(fpath, files["servo"], files["geartrain"], {},
                        inputs.flight_validation[0], vehicle_cfg={"v": 1}, simulate=model,
                        wing_paths=[files["wing"]],
                        band=band_options({"validation": {"band": {"draws": 16}}}, {"seed": 2}))


def test_fisher_check_is_shown_beside_each_fit(tmp_path):
    inputs = fabricate_results(tmp_path)
    inputs.uncertainty = uncertainty_inputs(tmp_path, propagation=False)
    html = build_report(inputs, tmp_path / "out", info=FIXED_INFO).read_text(encoding="utf-8")
    fits = section(html, "battery")
    start = fits.index('id="battery-example-2s-370-rate-kernel"')
    block = fits[start:fits.index("</div>", start)]
    assert 'class="fisher-check warn" data-identifiable="false"' in block
    assert "+0.71 K1 -0.70 K2" in block and "second C-rate" in block
    servo = section(html, "servo")
    start = servo.index('id="servo-example-s9352-linear-bandwidth"')
    block = servo[start:servo.index("</div>", start)]
    assert 'data-identifiable="true"' in block and "rank 6 of 6" in block
    # a fit without a Fisher row (the servo's alternative form here) shows none
    start = servo.index('id="servo-example-s9352-linear-bandwidth-i0v"')
    assert "fisher-check" not in servo[start:servo.index("</div>", start)]


def test_flight_table_shows_the_predicted_band_and_whether_each_measurement_is_inside(tmp_path):
    inputs = fabricate_results(tmp_path)
    flight_with_band(tmp_path, inputs)
    v = json.loads(Path(inputs.flight_validation[0]).read_text())
    html = build_report(inputs, tmp_path / "out", info=FIXED_INFO).read_text(encoding="utf-8")
    sec = section(html, "flight")
    table = next(t for t in tables_of(sec) if t["attrs"].get("data-model-run") == "f1_tlog")
    header, *rows = table["rows"]
    col = {h: i for i, h in enumerate(header)}
    assert len(rows) == 2 and v["wing_basis"] == "identified"
    for row, r in zip(rows, v["segments"], strict=True):
        for q, name in (("lift", "lift"), ("current", "current")):
            band = r["band"][q]
            assert row[col[f"{name} in band"]] == ("inside" if band["inside_band"] else "outside")
            assert " – " in row[col[f"{name} band [{band['unit']}]"]]
    # the stand-in's measured lift (3.6 N at GJ 0.15) is the nominal prediction: inside
    assert rows[0][col["lift in band"]] == "inside"
    assert "Predicted 90 % band: 16 seeded draws" in sec
    assert "lie inside their band" in sec


def test_uncertainty_section_shows_the_discharge_band_and_the_attribution(tmp_path, monkeypatch):
    """The section shows the net lift over the discharge with its band beside the bands table,
    and the attribution table (both produced by the shipped run)."""
    monkeypatch.chdir(tmp_path)             # the band figures are found under results/ (cwd)
    inputs = fabricate_results(tmp_path)
    inputs.uncertainty = uncertainty_inputs(tmp_path)
    html = build_report(inputs, tmp_path / "out", info=FIXED_INFO).read_text(encoding="utf-8")
    assert "net_lift_discharge_bands.png" in html
    assert "Net lift (lift minus weight) over the discharge of one max_lift case" in html
    assert 'id="attribution-table"' in html


def test_history_band_quantiles_over_the_draws_still_discharging():
    from fwav_ident.pipeline.propagation import history_band

    rows = [{"wing": "C", "capacity_mAh": 900, "objective": "max_lift", "draw": d, "t_s": t,
             "net_lift_N": 1.0 + d - 0.01 * t} for d in range(3)
            for t in np.arange(0.0, 100.0 + 50 * d + 1, 5.0)]
    b = history_band(pd.DataFrame(rows), "C", 900, n_times=11)
    assert b["t_s"].iloc[-1] == 200.0 and list(b["n_draws"][:6]) == [3] * 6
    assert b["median"].iloc[0] == 2.0 and b["q05"].iloc[0] < 1.2 and b["q95"].iloc[0] > 2.8
    assert b["n_draws"].iloc[-1] == 1 and b["median"].iloc[-1] == 3.0 - 2.0
