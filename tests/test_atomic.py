"""The atomic writers: content round-trips, nothing left behind on failure, one argument order."""

from __future__ import annotations

import json
import math

import numpy as np
import pandas as pd
import pytest

from fwav_ident import atomic


def _leftovers(d):
    return [p.name for p in d.iterdir() if p.name.startswith(".")]


def test_json_csv_parquet_round_trip_and_conventions(tmp_path):
    obj = {"a": np.float64(1.5), "b": [np.int64(2), math.nan], "c": np.array([1.0, np.inf])}
    p = atomic.write_json(tmp_path / "sub" / "x.json", obj)
    text = p.read_text()
    assert text.endswith("\n") and '\n  "a": 1.5' in text  # indent 2
    assert json.loads(text) == {"a": 1.5, "b": [2, None], "c": [1.0, None]}
    df = pd.DataFrame({"t_s": [0.0, 0.1], "V": [3.7, 3.6]})
    c = atomic.write_csv(tmp_path / "x.csv", df)
    assert c.read_bytes() == b"t_s,V\n0.0,3.7\n0.1,3.6\n"
    q = atomic.write_parquet(tmp_path / "x.parquet", df)
    pd.testing.assert_frame_equal(pd.read_parquet(q), df)
    assert _leftovers(tmp_path) == [] and _leftovers(tmp_path / "sub") == []


def test_failed_write_keeps_the_old_file_and_leaves_no_temporary(tmp_path):
    target = tmp_path / "x.json"
    atomic.write_json(target, {"old": 1})
    with pytest.raises(TypeError):
        atomic.write_json(target, {"new": object()})
    assert json.loads(target.read_text()) == {"old": 1}
    assert _leftovers(tmp_path) == []
    with pytest.raises(ValueError):  # a bad payload of a figure
        atomic.save_figure(tmp_path / "f.png", _Broken())
    assert not (tmp_path / "f.png").exists() and _leftovers(tmp_path) == []


class _Broken:
    def savefig(self, *a, **k):
        raise ValueError("cannot draw")


def test_figure_format_from_suffix_and_mode_follows_umask(tmp_path):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(1, 1))
    fig.add_subplot().plot([0, 1])
    png = atomic.save_figure(tmp_path / "f.png", fig)
    svg = atomic.save_figure(tmp_path / "f.svg", fig)
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert b"<svg" in svg.read_bytes()[:500]
    assert (png.stat().st_mode & 0o777) == atomic.FILE_MODE


def test_every_writer_takes_the_path_first():
    import inspect

    for name in ("write_bytes", "write_text", "write_json", "write_csv", "write_parquet",
                 "save_figure"):
        first = next(iter(inspect.signature(getattr(atomic, name)).parameters))
        assert first == "path", name


#: Files that still write without fwav_ident.atomic: the ones being rewritten by other work now
#: (moved to the atomic writers when that work lands), the docs generator (it rewrites tracked
#: docs in place, not pipeline outputs) and the synthetic lab's README of the Enertech files.
NOT_YET_ATOMIC = {"synth/flight.py", "docs_gen.py",
                  "synth/enertech.py"}


def test_no_module_writes_outputs_past_the_atomic_writers():
    import re
    from pathlib import Path

    import fwav_ident

    root = Path(fwav_ident.__file__).parent
    pattern = re.compile(r"\.savefig\(|\.to_parquet\(|os\.replace\(|np\.savez\(|\.write_text\(|"
                         r"\.write_bytes\(")
    offenders = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if rel == "atomic.py" or rel in NOT_YET_ATOMIC:
            continue
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if pattern.search(line) and not line.lstrip().startswith("#"):
                offenders.append(f"{rel}:{i}: {line.strip()}")
    assert offenders == []
