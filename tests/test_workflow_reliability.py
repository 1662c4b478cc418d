"""The workflow on hostile input, end to end in a reduced temporary project (slow).

- A 3 kB stub flight log (the first 3000 bytes of the shipped tlog, 0.14 s of data) and hostile
  file names and sidecars: `snakemake` exits 0, the report is rebuilt and names the stub.
- Incremental reruns on Snakemake's dry-run job list: a new discharge log plans its ingest, its
  battery group's fit and what depends on it; a new flight log plans no fit.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from conftest import REPO
from fwav_ident.pipeline.ingest import read_inventory

pytestmark = pytest.mark.slow

SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))

REDUCED_SNAKEFILE = """\
configfile: "config/config.yaml"
configfile: "config/vehicle.yaml"
configfile: "config/mission.yaml"
configfile: "config/driveline.yaml"
configfile: "config/flight.yaml"


include: "workflow/rules/common.smk"
include: "workflow/rules/vehicle_common.smk"
include: "workflow/rules/ingest.smk"
include: "workflow/rules/fit.smk"
include: "workflow/rules/flight.smk"
include: "workflow/rules/validation.smk"
include: "workflow/rules/report.smk"


rule all:
    input:
        "results/qc/inventory.tsv",
        "results/qc/summary.json",
        fit_targets(),
        flight_targets(),
        "reports/validation/index.html",
    default_target: True
"""


def _reduced_project(tmp_path: Path) -> Path:
    """Fit, flight and report stages only; no selected groups (so no vehicle model is needed)."""
    proj = tmp_path / "proj"
    proj.mkdir()
    (proj / "Snakefile").write_text(REDUCED_SNAKEFILE)
    shutil.copytree(REPO / "workflow", proj / "workflow")
    shutil.copytree(REPO / "config", proj / "config")
    cfg = proj / "config" / "config.yaml"
    text = cfg.read_text()
    text = re.sub(r"^models:\n(  .*\n)+", "models: {}\n", text, flags=re.M)
    cfg.write_text(text)
    assert yaml.safe_load(cfg.read_text())["models"] == {}
    raw = proj / "raw_data"
    (raw / "discharge").mkdir(parents=True)
    (raw / "flight").mkdir(parents=True)
    side = "kind: discharge\nbattery: {type: hostile-pack, cells_series: 2, capacity_mAh: 370}\n"
    # hostile names and sidecars that used to stop the DAG build (each rejected on its own)
    for name in (
        "fz_wildcard_{run_id}",
        "电池放电试验数据二〇二六年十二月十七日第一回目",
        "q" * 240,
        "rtl\u202eexe",
        "tab\tname",
    ):
        (raw / "discharge" / f"{name}.csv").write_text(
            "time_s,voltage_V,current_A\n0,8,n/a\n1,8,1\n"
        )
        (raw / "discharge" / f"{name}.yaml").write_text(side)
    (raw / "discharge" / "deep.csv").write_text("time_s,voltage_V,current_A\n0,8,1\n1,8,1\n")
    (raw / "discharge" / "deep.yaml").write_text(
        "kind: discharge\nnotes: " + "[" * 20000 + "]" * 20000
    )
    return proj


def _run(proj: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [SNAKEMAKE, "--cores", "2", "--keep-going", *args],
        cwd=proj,
        capture_output=True,
        text=True,
        timeout=1500,
    )


def test_a_stub_flight_log_and_hostile_names_do_not_stop_the_run(tmp_path):
    proj = _reduced_project(tmp_path)
    src = REPO / "raw_data" / "flight" / "rr2_example_f1.tlog"
    (proj / "raw_data" / "flight" / "stub.tlog").write_bytes(src.read_bytes()[:3000])
    shutil.copy(src.with_suffix(".yaml"), proj / "raw_data" / "flight" / "stub.yaml")
    report = proj / "reports" / "validation" / "index.html"
    report.parent.mkdir(parents=True)
    report.write_text("a stale report of an earlier run")
    os.utime(report, (1.0e9, 1.0e9))
    res = _run(proj)
    assert res.returncode == 0, res.stderr[-4000:]
    assert report.stat().st_mtime > 1.0e9 + 1  # the report was rebuilt
    html = report.read_text()
    assert "stub_tlog" in html and "\u202e" not in html and "stale" not in html
    rows = {r["path"]: r for r in read_inventory(proj / "results" / "qc" / "inventory.tsv")}
    assert len([r for r in rows.values() if r["kind"] == "discharge"]) == 6
    assert all(r["status"] == "rejected" for r in rows.values())
    assert "not a number" in rows["raw_data/discharge/rtl\u202eexe.csv"]["reason"]
    assert "depth limit" in rows["raw_data/discharge/deep.csv"]["reason"]
    stub = rows["raw_data/flight/stub.tlog"]
    assert (
        stub["run_id"] == "stub_tlog"
        and stub["status"] == "rejected"
        and "too short" in stub["reason"]
    )
    assert (proj / "results" / "flight" / "stub_tlog.json").is_file()


def _dry_jobs(proj: Path) -> dict[str, int]:
    res = _run(proj, "-n")
    assert res.returncode == 0, res.stderr[-3000:]
    out = res.stdout + res.stderr
    table = out.split("Job stats:", 1)[1].split("Reasons:", 1)[0] if "Job stats:" in out else ""
    jobs = {}
    for line in table.splitlines():
        m = re.match(r"^([\w.-]+)\s+(\d+)$", line.strip())
        if m and m.group(1) not in ("job", "total"):
            jobs[m.group(1)] = int(m.group(2))
    return jobs


def _mark_done(proj: Path) -> None:
    """Create every missing output (listed by ``snakemake --summary``) empty, then let
    ``snakemake --touch`` order their times as if the workflow had run."""
    res = _run(proj, "--summary")
    assert res.returncode == 0, res.stderr[-3000:]
    lines = res.stdout.splitlines()
    start = next(i for i, line in enumerate(lines) if line.startswith("output_file"))
    for line in lines[start + 1 :]:
        fields = line.split("\t")
        if len(fields) < 5 or fields[4] != "missing":
            continue
        out = proj / fields[0]
        if fields[2] == "fit_figures":  # a directory() output
            out.mkdir(parents=True, exist_ok=True)
        else:
            out.parent.mkdir(parents=True, exist_ok=True)
            out.touch()
    touched = _run(proj, "--touch", "--quiet", "all")
    assert touched.returncode == 0, touched.stderr[-3000:]


def test_incremental_reruns_plan_only_what_a_new_log_changes(tmp_path):
    proj = tmp_path / "proj"
    proj.mkdir()
    shutil.copy(REPO / "Snakefile", proj / "Snakefile")
    for d in ("workflow", "config", "profiles"):
        shutil.copytree(REPO / d, proj / d)
    for kind in ("discharge", "dynamometer", "geartrain_sweep", "driveline_sweep", "flight"):
        shutil.copytree(REPO / "raw_data" / kind, proj / "raw_data" / kind)
    # mark every output up to date without computing it, then plan against that state; the
    # flight case below starts from a copy of this state (copy2: file times kept), not from a
    # second --summary/--touch after the discharge log is taken out again
    _mark_done(proj)
    assert _dry_jobs(proj) == {}
    done = tmp_path / "done"
    shutil.copytree(proj, done, symlinks=True)

    folder = proj / "raw_data" / "discharge"
    src = folder / "example-turnigy-2s-370_flap-2.0A"
    time.sleep(1.1)
    shutil.copy(f"{src}.csv", folder / "added_pack.csv")
    shutil.copy(f"{src}.yaml", folder / "added_pack.yaml")
    jobs = _dry_jobs(proj)
    print(f"jobs planned for one added discharge log: {sum(jobs.values())} {jobs}")
    # the per-run fits of its battery type (one job per group) and the group fit
    runs = [r for r in jobs if r.startswith("fit_runs_")]
    assert runs and all(r.startswith("fit_runs_battery") for r in runs), jobs
    assert jobs["ingest"] == 1 and sum(jobs[r] for r in runs) == 1
    assert jobs["fit_group_battery"] == 1
    for rule in ("fit_group_servo", "fit_group_geartrain", "fit_group_driveline", "flight_analyse"):
        assert rule not in jobs, jobs
    assert jobs.get("ingest_inventory") == 1 and jobs.get("report") == 1

    proj = done
    flight = proj / "raw_data" / "flight" / "rr2_example_f1"
    time.sleep(1.1)
    shutil.copy(flight.with_suffix(".tlog"), flight.with_name("added_flight.tlog"))
    shutil.copy(flight.with_suffix(".yaml"), flight.with_name("added_flight.yaml"))
    jobs = _dry_jobs(proj)
    print(f"jobs planned for one added flight log: {sum(jobs.values())} {jobs}")
    assert jobs["ingest"] == 1 and jobs["flight_analyse"] == 1
    assert not any(rule.startswith("fit_") for rule in jobs), jobs
