"""Workflow stage of the wing fit (pipeline/wing.py): parameter files from parquet + QC records."""

import json
from pathlib import Path

import jsonschema
import numpy as np
import pytest
import yaml

from fwav_ident.pipeline.config import load_schema
from fwav_ident.pipeline.wing import fit_wing_group
from fwav_ident.synth import wing_bench as wb

ROOT = Path(__file__).resolve().parents[1]
CFG = yaml.safe_load((ROOT / "config" / "vehicle.yaml").read_text())


def _run(tmp_path, run_id, speed, status="accepted"):
    truth = wb.wing_truth("A", CFG)
    df = wb.bench_log(wb.truth_wing("A", CFG, truth),
                      wb.truth_options(CFG, truth, n_strips=8, n_steps=48), speed,
                      np.random.default_rng(5), dwells=[(4.0, 0.4), (5.0, 0.3)])
    pq = tmp_path / f"{run_id}.parquet"
    df.to_parquet(pq)
    qc = tmp_path / f"{run_id}.qc.json"
    meta = {"kind": "wing_bench", "wing": {"name": "A"},
            "stand": {"airspeed_m_s": speed, "mount_angle_rad": wb.MOUNT_ANGLE_RAD,
                      "tare": "rests"}}
    qc.write_text(json.dumps({"run_id": run_id, "status": status, "metadata": meta,
                              "path": f"raw_data/wing_bench/{run_id}.csv", "sha256": "0" * 64}))
    return str(pq), str(qc)


@pytest.mark.slow
def test_fit_wing_group_writes_joint_and_per_run_files(tmp_path):
    a = _run(tmp_path, "wingA_tunnel_5ms", 5.0)
    b = _run(tmp_path, "wingA_still_air", 0.0)
    out = tmp_path / "params" / "A.json"
    out.parent.mkdir()
    d = fit_wing_group([a[0], b[0]], [a[1], b[1]], CFG, str(out),
                       options={"n_strips": 6, "n_steps": 32, "profile_points": 3},
                       per_run_dir=str(tmp_path / "runs"))
    saved = json.loads(out.read_text())
    jsonschema.validate(saved, load_schema("paramfile.json"))
    assert saved["model"] == "wing" and saved["group"] == "A" and saved["form"] == "torsion-gk"
    assert saved["runs"] == ["wingA_tunnel_5ms", "wingA_still_air"]
    assert saved["statistics"]["success"] is True
    assert {r["role"] for r in saved["dwells"]} == {"calibration", "prediction"}
    assert set(saved["profiles"]) == {"GJ_Nm2", "gk_k2"}
    assert d["parameters"]["GJ_Nm2"]["value"] == saved["parameters"]["GJ_Nm2"]["value"]
    # per-run fits: every log of the group, started from the joint optimum
    assert sorted(p.name for p in (tmp_path / "runs").iterdir()) == [
        "wingA_still_air.json", "wingA_tunnel_5ms.json"]
    tunnel = json.loads((tmp_path / "runs" / "wingA_tunnel_5ms.json").read_text())
    still = json.loads((tmp_path / "runs" / "wingA_still_air.json").read_text())
    for one, rid in ((tunnel, "wingA_tunnel_5ms"), (still, "wingA_still_air")):
        jsonschema.validate(one, load_schema("paramfile.json"))
        assert one["group"] == rid and one["runs"] == [rid] and one["model"] == "wing"
    assert tunnel["statistics"]["success"] is True
    assert {r["role"] for r in tunnel["dwells"]} == {"calibration"}
    assert "still_air_only" in {f["code"] for f in still["flags"]}


def test_fit_wing_group_without_accepted_logs_writes_a_failed_file(tmp_path):
    a = _run(tmp_path, "wingA_tunnel_5ms", 5.0, status="rejected")
    out = tmp_path / "A.json"
    d = fit_wing_group([a[0]], [a[1]], CFG, str(out), per_run_dir=str(tmp_path / "runs"))
    one = json.loads((tmp_path / "runs" / "wingA_tunnel_5ms.json").read_text())
    jsonschema.validate(one, load_schema("paramfile.json"))
    assert one["statistics"]["success"] is False
    assert "log rejected" in one["flags"][0]["message"]
    assert d["statistics"]["success"] is False
    jsonschema.validate(json.loads(out.read_text()), load_schema("paramfile.json"))
    assert d["flags"][0]["code"] == "fit_setup_failed"
    assert "no accepted wing_bench logs" in json.loads(out.read_text())["flags"][0]["message"]
