"""The report's summary checks (verdict against a stated tolerance) and its figure captions."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from fwav_ident.pipeline.report import build_report
from fwav_ident.report import captions, verdicts
from test_report import FIXED_INFO, _png, fabricate_results


def _write(path: Path, text: str) -> str:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return str(path)


def test_battery_checks_pass_and_fail_against_the_stated_tolerance(tmp_path):
    csv = _write(tmp_path / "g.csv",
                 "group,run_id,form,n_points,rmse_mV,rmse_mV_per_cell,time_to_cutoff_measured_s,"
                 "time_to_cutoff_model_s,time_to_cutoff_error_pct,success\n"
                 "g,r1,rate-kernel,10,5,2.5,1000,1030,3.0,True\n"
                 "g,r2,rate-kernel,10,5,2.5,1000,1080,8.0,True\n"
                 "g,r3,rate-kernel,10,5,2.5,1000,,,True\n")
    rows = verdicts.battery_checks([csv], verdicts.tolerances({}))
    assert [r["verdict"] for r in rows] == ["pass", "fail", "n/a"]
    assert rows[1]["difference"] == "+8.00 %" and rows[1]["tolerance"] == "|error| <= 5 %"
    tight = verdicts.tolerances({"report": {"tolerances": {"battery_time_to_cutoff_pct": 2}}})
    assert [r["verdict"] for r in verdicts.battery_checks([csv], tight)][:2] == ["fail", "fail"]


def test_flight_lift_check_states_the_gap():
    v = {"f1": {"segments": [{"index": 0, "status": "compared", "lift_measured_N": 3.68,
                              "lift_predicted_N": 2.22},
                             {"index": 1, "status": "compared", "lift_measured_N": 3.68,
                              "lift_predicted_N": 3.60},
                             {"index": 2, "status": "skipped", "lift_measured_N": 3.6}]}}
    rows = verdicts.flight_checks(v, verdicts.tolerances(None))
    assert [r["verdict"] for r in rows] == ["fail", "pass", "n/a"]
    assert rows[0]["difference"] == "-39.7 %" and rows[0]["anchor"] == "flight-f1"


def test_claims_and_published_rows_calibration_is_not_a_test(tmp_path):
    concl = _write(tmp_path / "driveline_conclusions.csv",
                   "claim,paper,ours,agrees,source,basis,basis_terms\n"
                   "a,p,o,yes,s,identified,t\nb,p,o,no,s,identified,t\nc,p,o,partly,s,i,t\n"
                   "d,p,o,n/a,s,i,t\n")
    pub = _write(tmp_path / "published_comparison.csv",
                 "item,quantity,unit,paper,ours,ratio,basis,assumption\n"
                 "Fig. 2,stall torque,N m,1.0,1.0,1.0,calibration,\n"
                 "Fig. 16,endurance,s,600,480,0.8,prediction,\n")
    rows = verdicts.table_checks([concl, pub], verdicts.tolerances({}), 0.01)
    assert [r["verdict"] for r in rows] == ["pass", "fail", "partly", "n/a", "fail"]
    assert rows[3]["tolerance"].startswith("calibrated")
    assert rows[4]["difference"] == "-20.0 %"


def test_unknown_tolerance_key_is_an_error():
    with pytest.raises(ValueError, match="unknown keys"):
        verdicts.tolerances({"report": {"tolerances": {"lift": 0.1}}})


def test_summary_lists_failures_first_before_the_sections(tmp_path):
    inputs = fabricate_results(tmp_path)
    val = tmp_path / "results" / "validation" / "flight" / "f1_tlog.json"
    val.parent.mkdir(parents=True, exist_ok=True)
    val.write_text(json.dumps({"run_id": "f1_tlog", "status": "compared", "segments": [
        {"index": 0, "status": "compared", "lift_measured_N": 3.68, "lift_predicted_N": 2.22}]}))
    html = build_report(inputs, tmp_path / "rep", info=FIXED_INFO,
                        config={"report": {"tolerances": {"flight_lift_rel": 0.2}}}).read_text()
    summary = re.search(r'<section id="summary">(.*?)</section>', html, re.S).group(1)
    rows = re.findall(r'<tr class="verdict-(\w+)">(.*?)</tr>', summary, re.S)
    assert rows and rows[0][0] == "fail" and "f1_tlog, segment 0" in rows[0][1]
    assert "-39.7 %" in rows[0][1] and "|diff| &lt;= 20 %" in rows[0][1]
    assert "flight lift 20.0 %" in summary  # the tolerance is stated where the verdict is
    assert html.index('id="checks-table"') < html.index('id="submodels"')
    assert '<details class="section" id="submodels">' in html  # folded below the summary


def test_each_figure_has_its_own_caption_and_fig16_names_the_wing_that_never_flies(tmp_path):
    inputs = fabricate_results(tmp_path)
    figdir = tmp_path / "results" / "sim" / "figures"
    names = ["fig13_lift_vs_strouhal_wingC", "fig14_bending_wingC", "fig15_discharge_time",
             "fig16_endurance"]
    for n in names:
        _png(figdir / f"{n}.png")
    trade = Path(inputs.vehicle_tables[0])
    trade.write_text("wing,capacity_mAh,objective,max_net_lift_N,discharge_time_s,endurance_s\n"
                     "A,500,max_lift,-0.1,900,0\nA,1300,max_lift,-0.3,1500,0\n"
                     "C,1000,max_lift,0.15,600,280\n")
    inputs.vehicle_figures = [str(figdir / f"{n}.png") for n in names]
    html = build_report(inputs, tmp_path / "rep", info=FIXED_INFO).read_text()
    caps = [re.sub(r"<[^>]+>", "", c).strip()
            for c in re.findall(r"<figcaption>(.*?)</figcaption>", html, re.S)]
    vehicle = [c for c in caps if "Roberts2019, Fig. 1" in c]
    assert len(vehicle) == 4 and len(set(vehicle)) == 4  # no caption copied under Figs. 13-16
    fig16 = next(c for c in vehicle if "[Roberts2019, Fig. 16]" in c)
    assert "Wing A sits at 0 s at every capacity" in fig16
    assert all("Look at" in c for c in vehicle)


def test_captions_fall_back_and_match_prefixes():
    assert "voltage" in captions.figure_caption("battery", "voltage_r1.png", "general").lower()
    assert captions.figure_caption("servo", "other.png", "General advice.") == \
        "other. General advice."
    c = captions.figure_caption("vehicle", "fig16_endurance.png", "",
                                zero_endurance_wings=["A", "B"])
    assert "Wings A and B sit at 0 s" in c and "with them" in c


def test_frequency_response_has_no_empty_panel_and_a_legend_naming_each_line():
    import numpy as np
    import pandas as pd

    from fwav_ident.plotting.driveline import frequency_response_figure

    pts = pd.DataFrame({"run_id": ["r1"] * 3, "frequency_Hz": [15.0, 20.0, 25.0],
                        "amplitude_rad": [0.3, 0.5, 0.4], "model_amplitude_rad": [0.31, 0.5, 0.41],
                        "near_limit": [0, 0, 0]})
    load = {"name": "example-beam1", "load_type": "inertia_beam", "points": pts,
            "curve_f_Hz": np.linspace(15, 25, 5), "curve_amplitude_rad": np.full(5, 0.4),
            "f0_Hz": 20.0, "f_peak_Hz": 19.9}
    fig = frequency_response_figure([load])
    assert len(fig.axes) == 1  # only the load type present, no "no load of this type" panel
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert "measured dwells" in labels and "model at each dwell's current" in labels
    assert len(frequency_response_figure([load, {**load, "load_type": "wing_1dof"}]).axes) == 2
