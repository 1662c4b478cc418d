"""The atomic writers: content round-trips, nothing left behind on failure, one argument order."""

from __future__ import annotations

import json
import math
import re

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


#: Files that write past the atomic writers on purpose, with the reason. A job's log is streamed
#: while the job runs (a person follows it with ``tail -f``); it is not an output a reader waits on.
STREAMED = {"pipeline/joblog.py": "the job's log, written while the job runs"}

#: What writes a file without the atomic writers: savers and replacers, text/bytes writers, file
#: copies and ``open`` in a write or append mode.
WRITES = re.compile(r"\.savefig\(|\.to_parquet\(|os\.replace\(|np\.savez\(|shutil\.copy|"
                    r"(?<!atomic)\.write_text\(|(?<!atomic)\.write_bytes\(|"
                    r"\bopen\([^)]*[\"'][wax]b?\+?[\"']")


def _offenders(root, skip) -> list[str]:
    offenders = []
    for path in sorted(root.rglob("*.py")):
        rel = path.relative_to(root).as_posix()
        if rel in skip:
            continue
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if WRITES.search(line) and not line.lstrip().startswith("#"):
                offenders.append(f"{rel}:{i}: {line.strip()}")
    return offenders


def test_no_module_writes_outputs_past_the_atomic_writers():
    from pathlib import Path

    import fwav_ident

    root = Path(fwav_ident.__file__).parent
    assert _offenders(root, {"atomic.py", *STREAMED}) == []


def test_the_scan_sees_each_kind_of_direct_write(tmp_path):
    lines = ['p.write_text("x")', 'fig.savefig(p)', 'shutil.copyfile(a, b)',
             'with open(p, "w") as fh:', "with path.open('wb') as fh:", 'open(p, "a+")']
    (tmp_path / "m.py").write_text("\n".join(lines) + '\nopen(p, "rb")\n# p.write_text("x")\n')
    found = _offenders(tmp_path, set())
    assert [f.split(": ", 1)[1] for f in found] == lines


def test_a_streamed_binary_writer_replaces_only_on_success(tmp_path):
    target = tmp_path / "log.bin"
    target.write_bytes(b"old")
    with pytest.raises(RuntimeError), atomic.open_binary(target) as fh:
        fh.write(b"half")
        raise RuntimeError("writer failed")
    assert target.read_bytes() == b"old" and _leftovers(tmp_path) == []
    with atomic.open_binary(target) as fh:
        fh.write(b"new")
    assert target.read_bytes() == b"new" and _leftovers(tmp_path) == []
    assert (target.stat().st_mode & 0o777) == atomic.FILE_MODE
