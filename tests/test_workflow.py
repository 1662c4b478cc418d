"""The workflow end to end: copied into a temporary project, run by `snakemake` in a subprocess.

Checks the inventory, QC records and tables by parsed values, that a bad log is rejected without
stopping the others, that `strict=true` turns a rejection into a failure, and that raw_data/ is
byte-identical before and after the run. The ingest run is shared: built once per session (shared
by the pytest-xdist workers), each test works in its own copy (results and Snakemake's metadata
included, so nothing is ingested twice).
"""

from __future__ import annotations

import hashlib
import json
import shutil
import subprocess
import sys
from pathlib import Path

import jsonschema
import pandas as pd
import pytest
import yaml

from conftest import REPO
from fwav_ident.nomenclature import MODELS
from fwav_ident.pipeline.config import load_schema
from fwav_ident.pipeline.fit import FORM_UNITS

# one xdist worker runs this module (make test: --dist loadgroup): both tests copy the session's
# ingested project, so on two workers the second would sit idle on run_once's lock while the
# first builds it
pytestmark = [pytest.mark.slow, pytest.mark.xdist_group("workflow_ingested")]

SNAKEMAKE = str(Path(sys.executable).with_name("snakemake"))


def _digests(folder: Path) -> dict[str, str]:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def _project(tmp_path: Path) -> Path:
    proj = tmp_path / "proj"
    proj.mkdir()
    shutil.copy(REPO / "Snakefile", proj / "Snakefile")
    shutil.copytree(REPO / "workflow", proj / "workflow")
    shutil.copytree(REPO / "config", proj / "config")
    shutil.copytree(REPO / "profiles", proj / "profiles")
    raw = proj / "raw_data"
    for kind in ("discharge", "dynamometer", "geartrain_sweep", "driveline_sweep"):
        shutil.copytree(REPO / "raw_data" / kind, raw / kind)
    (raw / "flight").mkdir(parents=True)
    # one bad discharge log: text in a numeric column
    bad = raw / "discharge" / "bad pack.csv"
    bad.write_text("time_s,voltage_V,current_A\n0,8.1,1.0\n1,oops,1.0\n2,8.0,1.0\n")
    (raw / "discharge" / "bad pack.yaml").write_text(
        "kind: discharge\nbattery: {type: example-turnigy-2s-370, cells_series: 2, capacity_mAh: 370}\n")
    return proj


def _run(proj: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([SNAKEMAKE, "--cores", "2", "--keep-going", *args], cwd=proj,
                          capture_output=True, text=True, timeout=900)


def _ingested(tmp_path_factory, tmp_path: Path) -> tuple[Path, dict]:
    """A copy (in ``tmp_path``) of the session's project whose logs are all ingested, with the
    ingest run's exit status, output tail and raw_data/ digests from before it."""
    import reduced_project as rp

    def build(folder: Path) -> dict:
        proj = _project(folder)
        before = _digests(proj / "raw_data")
        res = _run(proj, "results/qc/inventory.tsv", "results/qc/summary.json")
        return {"returncode": res.returncode, "output": (res.stdout + res.stderr)[-6000:],
                "before": before}

    shared, out = rp.run_once(tmp_path_factory, "workflow-ingested", build)
    proj = tmp_path / "proj"
    shutil.copytree(shared / "proj", proj, symlinks=True)   # copy2: file times kept
    return proj, out


def test_ingest_stage_rejects_the_bad_log_and_keeps_the_good_ones(tmp_path_factory, tmp_path):
    proj, out = _ingested(tmp_path_factory, tmp_path)
    assert out["returncode"] == 0, out["output"]
    assert _digests(proj / "raw_data") == out["before"]

    inv = pd.read_csv(proj / "results/qc/inventory.tsv", sep="\t", dtype=str, keep_default_na=False)
    assert list(inv.columns) == ["run_id", "kind", "path", "sha256", "status", "reason"]
    bad = inv[inv["run_id"] == "bad_pack"].iloc[0]
    assert bad["status"] == "rejected"
    assert "line 3" in bad["reason"] and "voltage_V" in bad["reason"]
    good = inv[(inv["kind"] == "discharge") & (inv["status"] == "accepted")]
    assert len(good) >= 4
    assert set(inv.loc[inv["run_id"] == "LICENSE.pybamm", "status"]) == {"ignored"}
    for row in good.itertuples():
        rec = json.loads((proj / f"results/qc/discharge/{row.run_id}.json").read_text())
        table = pd.read_parquet(proj / f"results/ingest/discharge/{row.run_id}.parquet")
        assert rec["status"] == "accepted" and rec["sha256"] == row.sha256
        assert list(table.columns[:3]) == ["time_s", "voltage_V", "current_A"]
        assert len(table) == rec["n_samples"] > 100
        assert table["time_s"].is_monotonic_increasing
    empty = pd.read_parquet(proj / "results/ingest/discharge/bad_pack.parquet")
    assert len(empty) == 0 and list(empty.columns[:3]) == ["time_s", "voltage_V", "current_A"]
    summary = json.loads((proj / "results/qc/summary.json").read_text())
    assert summary["counts"]["rejected"] == 1
    assert "1 of" in out["output"] and "bad_pack" in out["output"]

    # strict mode: the same rejection now fails the run
    (proj / "results/qc/summary.json").unlink()
    res = _run(proj, "results/qc/summary.json", "--config", "strict=true")
    assert res.returncode != 0
    assert "strict mode" in (proj / "logs/ingest/summary.log").read_text()


def test_fits_run_on_accepted_logs_and_a_new_log_reruns_only_its_dependants(tmp_path_factory,
                                                                             tmp_path):
    proj, out = _ingested(tmp_path_factory, tmp_path)
    assert out["returncode"] == 0, out["output"]
    before = _digests(proj / "raw_data")
    loads = sorted({yaml.safe_load(p.read_text())["load"]["name"]
                    for p in (proj / "raw_data/driveline_sweep").glob("*.yaml")})
    res = _run(proj, "results/params/battery/example-turnigy-2s-370.json",
               "results/params/servo.json", "results/params/geartrain.json",
               *[f"results/params/driveline/{name}.json" for name in loads])
    assert res.returncode == 0, res.stderr[-4000:]
    assert _digests(proj / "raw_data") == before
    # every parameter file validates against the contract's schema and carries every parameter of
    # its default form (docs/model-forms.md) with its unit
    schema = load_schema("paramfile.json")
    files = sorted((proj / "results/params").rglob("*.json"))
    assert len(files) >= 4 + len(loads)
    for path in files:
        d = json.loads(path.read_text())
        jsonschema.validate(d, schema)
        if d["form"] == MODELS[d["model"]][2]:
            for name, unit in FORM_UNITS[d["model"]].items():
                assert d["parameters"][name]["unit"] == unit, (path, name)
    d = json.loads((proj / "results/params/battery/example-turnigy-2s-370.json").read_text())
    assert d["statistics"]["success"] is True
    assert "bad_pack" not in d["runs"] and len(d["runs"]) >= 4
    assert {s["path"] for s in d["provenance"]["sources"]} >= {
        f"raw_data/discharge/{r}.csv" for r in d["runs"] if not r.startswith("enertech")}
    # a dry run after a new servo log lists the servo jobs but no battery job
    src = next((proj / "raw_data/dynamometer").glob("*.csv"))
    shutil.copy(src, src.with_name("new_sweep.csv"))
    shutil.copy(src.with_suffix(".yaml"), src.with_name("new_sweep.yaml"))
    # `--quiet host` replaces the profile's `quiet: [rules]`, so the dry run lists every job
    dry = _run(proj, "-n", "results/params/battery/example-turnigy-2s-370.json",
               "results/params/servo.json", "--quiet", "host")
    assert dry.returncode == 0, dry.stderr[-3000:]
    out = dry.stdout + dry.stderr
    assert "new_sweep" in out
    assert "fit_group_battery" not in out
