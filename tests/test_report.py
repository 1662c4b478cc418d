"""The validation report renders results files faithfully (parsed HTML against the files)."""

from __future__ import annotations

import json
import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from fwav_ident.pipeline.report import ReportInputs, build_report

FIXED_INFO = {"created": "2026-01-01T00:00:00Z", "commit": "0" * 40, "dirty": False, "versions": {"numpy": "x"}}

INVENTORY_ROWS = [
    ("s9352_a", "dynamometer", "raw_data/dynamometer/s9352_a.csv", "a" * 64, "accepted", ""),
    ("bad_pack", "discharge", "raw_data/discharge/bad_pack.csv", "b" * 64, "rejected",
     "raw_data/discharge/bad_pack.csv line 12, column current: text 'n/a' in a numeric column; expected a number"),
    ("pack_a", "discharge", "raw_data/discharge/pack_a.csv", "c" * 64, "accepted",
     "pack_a.csv: voltage_V: 12 non-finite samples dropped (longest run 0.11 s)"),
    ("old_pack", "discharge", "raw_data/discharge/old_pack.csv", "d" * 64, "excluded", "damaged cell"),
    ("LICENSE.pybamm", "discharge", "raw_data/discharge/LICENSE.pybamm", "e" * 64, "ignored", "not a log"),
]


def _png(path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    fig = Figure(figsize=(2, 1.5))
    ax = fig.add_subplot()
    ax.plot([0, 1], [0, 1])
    ax.set_xlabel("speed [rad/s]")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=40)


def _param_file(model, group, form, params, success=True, runs=(), comparison=()):
    return {
        "schema_version": 1, "model": model, "form": form, "group": group,
        "parameters": {k: {"value": v, "stderr": s, "unit": u, "vary": True, "min": 0, "max": 100}
                       for k, (v, s, u) in params.items()},
        "constants": {"n_s": {"value": 2, "unit": "-"}},
        "statistics": {"n_points": 1000, "rmse": 0.01, "r2": 0.99, "aic": -100.0, "bic": -90.0, "nfev": 40,
                       "success": success},
        "correlation": {}, "flags": [{"parameter": "tau_b", "code": "at_bound", "message": "tau_b at its bound"}],
        "comparison": list(comparison), "runs": list(runs),
        "provenance": {"sources": [], "package_version": "0", "config_sha256": "f" * 64, "created": "x"},
    }


def fabricate_results(root: Path) -> ReportInputs:
    """Small results tree: inventory with a rejected log, QC records with truth, two parameter files,
    a figure, a vehicle CSV and one flight analysis."""
    res = root / "results"
    inv = res / "qc" / "inventory.tsv"
    inv.parent.mkdir(parents=True, exist_ok=True)
    inv.write_text("run_id\tkind\tpath\tsha256\tstatus\treason\n"
                   + "".join("\t".join(r) + "\n" for r in INVENTORY_ROWS), encoding="utf-8")
    qc_paths = []
    for run_id, kind, truth in (("s9352_a", "dynamometer", {"servo": {"a0": 0.5, "k_tau": 0.9}}),
                                ("pack_a", "discharge", {"battery": {"K1": 0.04}}),
                                ("f1_tlog", "flight", {"flight": {"flap_frequency_Hz": 4.0, "airspeed_m_s": 5.0}})):
        p = res / "qc" / kind / f"{run_id}.json"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(json.dumps({"run_id": run_id, "kind": kind, "status": "accepted", "problems": [],
                                 "metadata": {"synthetic": {"generator": "test", "seed": 1, "truth": truth}}}))
        qc_paths.append(str(p))
    real = res / "qc" / "flight" / "ardusub-small_tlog.json"
    real.parent.mkdir(parents=True, exist_ok=True)
    real.write_text(json.dumps({"run_id": "ardusub-small_tlog", "kind": "flight", "status": "accepted",
                                "n_samples": 10, "duration_s": 263.0, "bad_packets": 0,
                                "sample_rate_Hz": {"voltage_V": 1.0},
                                "problems": [{"severity": "warning", "code": "missing_signals",
                                              "message": "plunge_left_rad missing"}], "metadata": {}}))
    qc_paths.append(str(real))
    servo = res / "params" / "servo" / "example-s9352.json"
    battery = res / "params" / "battery" / "example-2s-370.json"
    servo.parent.mkdir(parents=True, exist_ok=True)
    battery.parent.mkdir(parents=True, exist_ok=True)
    servo.write_text(json.dumps(_param_file("servo", "example-s9352", "linear-bandwidth",
                                            {"a0": (0.52, 0.01, "N m"), "k_tau": (0.88, 0.03, "N m/A")},
                                            runs=["s9352_a"])))
    battery.write_text(json.dumps(_param_file("battery", "example-2s-370", "rate-kernel",
                                              {"K1": (0.041, 0.002, "V"), "tau_b": (30.0, 4.0, "s")},
                                              success=False, runs=["pack_a"],
                                              comparison=[{"form": "kibam", "aic": -80.0, "bic": -70.0,
                                                           "path": "results/params/battery/example-2s-370.kibam.json"}])))
    fig = res / "figures" / "servo" / "example-s9352" / "bandwidth.png"
    _png(fig)
    trade = res / "sim" / "tradespace.csv"
    trade.parent.mkdir(parents=True, exist_ok=True)
    trade.write_text("wing,capacity_mAh,objective,max_net_lift_N,discharge_time_s,endurance_s,strouhal_min,strouhal_max\n"
                     "B,1300,max_lift,0.32,900,700,0.31,0.39\nC,1000,max_lift,0.15,600,280,0.30,0.35\n")
    flight = res / "flight" / "f1_tlog.json"
    flight.parent.mkdir(parents=True, exist_ok=True)
    flight.write_text(json.dumps({"run_id": "f1_tlog", "wing": "C", "mass_kg": 0.375, "status": "accepted",
                                  "segments": [{"t_start_s": 1.0, "t_end_s": 20.0, "flap_frequency_Hz": 4.0,
                                                "plunge_amplitude_rad": 0.4, "airspeed_m_s": 5.0, "strouhal": 0.37,
                                                "lift_N": 3.6, "power_W": 25.0}],
                                  "missing": ["yaw_rad"], "notes": []}))
    cfg = root / "config" / "config.yaml"
    cfg.parent.mkdir(parents=True, exist_ok=True)
    cfg.write_text("strict: false\n")
    selected = res / "params" / "servo.json"
    selected.write_text(servo.read_text())
    servo_alt = res / "params" / "servo" / "example-s9352.linear-bandwidth-i0v.json"
    servo_alt.write_text(json.dumps(_param_file("servo", "example-s9352", "linear-bandwidth-i0v",
                                                {"a0": (0.51, 0.01, "N m")}, runs=["s9352_a"])))
    return ReportInputs(inventory=str(inv), qc=qc_paths, params=[str(servo), str(servo_alt), str(battery)],
                        selected_params=[str(selected)],
                        fit_figures=[str(fig.parent)], vehicle_tables=[str(trade), str(res / "sim" / "table2.csv")],
                        flight=[str(flight)], flight_validation=[str(res / "validation" / "flight" / "f1_tlog.json")],
                        config_files=[str(cfg)])


class _Tables(HTMLParser):
    """Collect every <table> as its attributes and rows of cell texts."""

    def __init__(self):
        super().__init__()
        self.tables: list[dict] = []
        self._stack: list[dict] = []
        self._row: list[str] | None = None
        self._cell: list[str] | None = None

    def handle_starttag(self, tag, attrs):
        if tag == "table":
            self._stack.append({"attrs": dict(attrs), "rows": []})
        elif tag == "tr" and self._stack:
            self._row = []
        elif tag in ("td", "th") and self._row is not None:
            self._cell = []

    def handle_endtag(self, tag):
        if tag in ("td", "th") and self._cell is not None and self._row is not None:
            self._row.append(" ".join("".join(self._cell).split()))
            self._cell = None
        elif tag == "tr" and self._row is not None and self._stack:
            self._stack[-1]["rows"].append(self._row)
            self._row = None
        elif tag == "table" and self._stack:
            self.tables.append(self._stack.pop())

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def tables_of(html: str) -> list[dict]:
    p = _Tables()
    p.feed(html)
    return p.tables


def section(html: str, section_id: str) -> str:
    m = re.search(rf'<section id="{re.escape(section_id)}">(.*?)</section>', html, re.S)
    assert m, f"section {section_id} not found"
    return m.group(1)


@pytest.fixture
def built(tmp_path):
    inputs = fabricate_results(tmp_path)
    index = build_report(inputs, tmp_path / "reports" / "validation", info=FIXED_INFO)
    return inputs, index, index.read_text(encoding="utf-8")


def test_rejected_table_matches_inventory(built):
    _, _, html = built
    summary = section(html, "summary")
    rejected = [t for t in tables_of(summary) if t["attrs"].get("id") == "rejected-table"]
    assert len(rejected) == 1
    body = rejected[0]["rows"][1:]
    expected = [r for r in INVENTORY_ROWS if r[4] == "rejected"]
    assert [(r[0], r[1], r[2], r[3]) for r in body] == [(e[0], e[1], e[2], e[5]) for e in expected]
    counts = next(t for t in tables_of(summary) if t["attrs"].get("id") == "status-counts")
    assert dict(zip(counts["rows"][0], map(int, counts["rows"][1]), strict=True)) == {
        "accepted": 2, "rejected": 1, "excluded": 1, "ignored": 1}
    # the rejected table comes before any sub-model section
    assert html.index('id="rejected-table"') < html.index('<section id="servo">')


@pytest.mark.parametrize("model", ["servo", "battery"])
def test_parameter_tables_match_files(built, model):
    inputs, _, html = built
    path = next(p for p in inputs.params if f"/{model}/" in p)
    d = json.loads(Path(path).read_text())
    table = next(t for t in tables_of(section(html, model))
                 if t["attrs"].get("data-model") == model and t["attrs"].get("data-form") == d["form"])
    assert table["attrs"]["data-group"] == d["group"]
    header, *rows = table["rows"]
    assert header[:3] == ["parameter", "value ± 1σ", "unit"]
    assert "true" in header  # synthetic logs: truth beside the fit
    truth = {"servo": {"a0": 0.5, "k_tau": 0.9}, "battery": {"K1": 0.04}}[model]
    assert [r[0] for r in rows] == list(d["parameters"])
    for r in rows:
        e = d["parameters"][r[0]]
        value, stderr = (float(x) for x in r[1].split("±"))
        assert value == pytest.approx(e["value"], rel=1e-3)
        assert stderr == pytest.approx(e["stderr"], rel=2e-2)
        assert r[2] == e["unit"]
        t = r[header.index("true")]
        assert (float(t) == pytest.approx(truth[r[0]])) if r[0] in truth else t == "–"


def test_failed_fit_is_red_and_missing_inputs_say_not_produced(built):
    _, index, html = built
    battery = section(html, "battery")
    assert 'class="group failed"' in battery and "fit did not converge" in battery
    assert 'class="group failed"' not in section(html, "servo")
    assert "not produced" in section(html, "geartrain")
    assert "table2.csv" in section(html, "vehicle") and "not produced" in section(html, "vehicle")
    # the figure was copied beside the report and is referenced relatively
    srcs = re.findall(r'<img src="([^"]+)"', html)
    assert srcs and all((index.parent / s).is_file() for s in srcs)
    # one colour per wing: the trade-space wing cells carry the palette colour
    from fwav_ident.plotting.report_style import wing_colour

    assert f"background:{wing_colour('B')}" in section(html, "vehicle")


def test_changing_a_discharge_result_changes_only_the_battery_section(tmp_path):
    inputs = fabricate_results(tmp_path)
    out = tmp_path / "reports" / "validation"
    before = build_report(inputs, out, info=FIXED_INFO).read_text(encoding="utf-8")
    battery = next(p for p in inputs.params if "/battery/" in p)
    d = json.loads(Path(battery).read_text())
    d["parameters"]["K1"]["value"] = 0.0525
    Path(battery).write_text(json.dumps(d))
    after = build_report(inputs, out, info=FIXED_INFO).read_text(encoding="utf-8")
    assert section(before, "battery") != section(after, "battery")
    assert "0.0525" in section(after, "battery")
    for unchanged in ("servo", "geartrain", "driveline", "vehicle", "flight", "provenance"):
        assert section(before, unchanged) == section(after, unchanged), unchanged


def test_report_renders_with_no_inputs(tmp_path):
    index = build_report(ReportInputs(), tmp_path / "out", info=FIXED_INFO)
    html = index.read_text(encoding="utf-8")
    for sid in ("summary", "servo", "geartrain", "battery", "driveline", "realdata", "vehicle",
                "driveline-analyses", "flight", "provenance"):
        assert "not produced" in section(html, sid), sid


def test_standalone_copy_inlines_every_figure(tmp_path):
    inputs = fabricate_results(tmp_path)
    single = tmp_path / "standalone.html"
    index = build_report(inputs, tmp_path / "out", info=FIXED_INFO, standalone=single)
    html, one = index.read_text(encoding="utf-8"), single.read_text(encoding="utf-8")
    n_figures = len(re.findall(r'<img src="figures/', html))
    assert n_figures >= 1
    assert 'src="figures/' not in one and len(re.findall(r'<img src="data:image/png;base64,', one)) == n_figures
    assert section(one, "battery") == section(html, "battery")


def test_other_stages_results_are_sorted_into_sections():
    from fwav_ident.pipeline.report import classify_results

    out = classify_results(
        ["results/validation/published_comparison.csv", "results/sim/tradespace.csv", "results/sim/cases/A_400_max_lift.json",
         "results/figures/vehicle/fig09_net_lift_wingA.png", "results/validation/battery/enertech.json"],
        ["results/sim/driveline/power_curves.csv", "results/validation/driveline_conclusions.csv",
         "results/figures/driveline/power.png"])
    assert out["vehicle_tables"] == ["results/sim/tradespace.csv",
                                     "results/validation/published_comparison.csv"]
    assert out["vehicle_figures"] == ["results/figures/vehicle/fig09_net_lift_wingA.png"]
    assert out["driveline_tables"] == ["results/validation/driveline_conclusions.csv",
                                       "results/sim/driveline/power_curves.csv"]
    assert out["driveline_figures"] == ["results/figures/driveline/power.png"]
    assert out["battery_validation"] == ["results/validation/battery/enertech.json"]


def test_flight_section_shows_segments_and_truth(built):
    inputs, _, html = built
    flight = section(html, "flight")
    table = next(t for t in tables_of(flight) if t["attrs"].get("data-run") == "f1_tlog")
    header, seg, truth = table["rows"]
    seg_file = json.loads(Path(inputs.flight[0]).read_text())["segments"][0]
    col = {h: i for i, h in enumerate(header)}
    assert float(seg[col["flap frequency [Hz]"]]) == seg_file["flap_frequency_Hz"]
    assert float(seg[col["Strouhal [-]"]]) == seg_file["strouhal"]
    assert truth[0] == "true" and float(truth[2]) == 4.0 and float(truth[6]) == 5.0  # colspan shifts columns
    assert "not produced" in flight or "skipped" in flight  # no validation file was fabricated


def test_palette_one_colour_per_wing_and_load():
    from fwav_ident.plotting.report_style import load_colour, wing_colour

    wings = [wing_colour(w) for w in "ABCD"]
    loads = [load_colour(n) for n in ("beam1", "beam2", "beam3", "wing1", "wing2", "wing3", "wing4", "wing5")]
    assert len(set(wings)) == 4 and len(set(loads)) == 8
    assert wing_colour("c") == wing_colour("C")
    assert load_colour("example-beam1") == load_colour("Beam 1") == load_colour("beam1")
    assert load_colour("a new load") == load_colour("A New Load")  # stable, not order-dependent


def test_only_the_selected_form_is_marked_used_downstream(built):
    _, _, html = built
    servo = section(html, "servo")
    assert servo.count("used downstream") == 1
    marked = servo.index("used downstream")
    assert servo.rfind("form linear-bandwidth<", 0, marked) > servo.rfind("form linear-bandwidth-i0v", 0, marked)


def test_summary_lists_warned_logs_and_flagged_fits(built):
    inputs, _, html = built
    summary = section(html, "summary")
    tables = {t["attrs"].get("id"): t for t in tables_of(summary)}
    warned = [r for r in INVENTORY_ROWS if r[4] == "accepted" and r[5]]
    assert [tuple(r) for r in tables["warned-table"]["rows"][1:]] == \
        [(w[0], w[1], w[2], w[5]) for w in warned]
    flagged = tables["flagged-table"]["rows"][1:]
    expected = []
    for p in sorted(inputs.params):
        d = json.loads(Path(p).read_text(encoding="utf-8"))
        if d["flags"] or not d["statistics"]["success"]:
            expected.append((d["model"], d["group"], d["form"],
                             "yes" if d["statistics"]["success"] else "no"))
    assert sorted(tuple(r[:4]) for r in flagged) == sorted(expected)
    assert all("at_bound" in r[4] for r in flagged)
    assert html.index('id="flagged-table"') < html.index('<section id="servo">')
