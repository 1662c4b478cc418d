"""Test helpers of the battery tests: read discharge logs through the project's own readers."""

from __future__ import annotations

from pathlib import Path

from fwav_ident.fitting.paramfile import RunData
from fwav_ident.io.csvlog import read_csv_log
from fwav_ident.io.sidecar import load_sidecar


def load_run(csv_path: Path) -> RunData:
    """One discharge log as the fit stage would hand it over (sidecar + canonical table)."""
    meta, _, problems = load_sidecar(csv_path, "discharge", {})
    errors = [p for p in problems if p.severity == "error"]
    assert not errors, errors
    res = read_csv_log(csv_path, "discharge", meta)
    return RunData(csv_path.stem, res.table, meta, str(csv_path), "")
