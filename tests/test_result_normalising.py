"""The comparison the determinism and interrupted-run tests rely on (tests/reduced_project.py):
timestamps and figure metadata are dropped, everything else still counts."""

from __future__ import annotations

import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import reduced_project as rp  # noqa: E402


def _png(path, y, meta):
    fig, ax = plt.subplots(figsize=(2, 2))
    ax.plot([0, 1], [0, y])
    fig.savefig(path, metadata=meta)
    plt.close(fig)


def test_figure_metadata_is_dropped_but_pixels_count(tmp_path):
    _png(tmp_path / "a.png", 1.0, {"Software": "x 1.0"})
    _png(tmp_path / "b.png", 1.0, {"Software": "x 2.0", "Author": "someone"})
    _png(tmp_path / "c.png", 0.5, {"Software": "x 1.0"})
    assert (tmp_path / "a.png").read_bytes() != (tmp_path / "b.png").read_bytes()
    assert rp.normalised(tmp_path / "a.png") == rp.normalised(tmp_path / "b.png")
    assert rp.normalised(tmp_path / "a.png") != rp.normalised(tmp_path / "c.png")


def test_time_fields_are_dropped_but_values_count(tmp_path):
    base = {
        "parameters": {"K1": 0.012},
        "statistics": {"time_to_cutoff_model_s": 280.5},
        "provenance": {"created": "2026-12-17T21:00:00Z", "wall_time_s": 1.5},
    }
    later = json.loads(json.dumps(base))
    later["provenance"].update(created="2026-12-18T08:00:00Z", wall_time_s=9.0)
    other = json.loads(json.dumps(base))
    other["parameters"]["K1"] = 0.0120000001
    data_time = json.loads(json.dumps(base))
    data_time["statistics"]["time_to_cutoff_model_s"] = 280.6
    for name, d in (("a", base), ("b", later), ("c", other), ("d", data_time)):
        (tmp_path / f"{name}.json").write_text(json.dumps(d))
    assert rp.normalised(tmp_path / "a.json") == rp.normalised(tmp_path / "b.json")
    assert rp.normalised(tmp_path / "a.json") != rp.normalised(tmp_path / "c.json")
    assert rp.normalised(tmp_path / "a.json") != rp.normalised(tmp_path / "d.json")
    (tmp_path / "t1.csv").write_text("run,when,v\nx,2026-12-17T21:00:00Z,1.5\n")
    (tmp_path / "t2.csv").write_text("run,when,v\nx,2026-12-18T08:30:00Z,1.5\n")
    (tmp_path / "t3.csv").write_text("run,when,v\nx,2026-12-18T08:30:00Z,1.6\n")
    assert rp.normalised(tmp_path / "t1.csv") == rp.normalised(tmp_path / "t2.csv")
    assert rp.normalised(tmp_path / "t1.csv") != rp.normalised(tmp_path / "t3.csv")


def test_the_project_folder_is_replaced(tmp_path):
    a, b = tmp_path / "p1", tmp_path / "p2"
    for p in (a, b):
        (p / "results").mkdir(parents=True)
        (p / "results" / "x.json").write_text(json.dumps({"source": str(p / "raw_data" / "x.csv")}))
    assert rp.digests(a) == rp.digests(b)
