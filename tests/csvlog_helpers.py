"""Small builders of CSV logs and sidecars for the CSV-ingest and sidecar tests (not collected)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from fwav_ident.io.csvlog import read_csv_log
from fwav_ident.io.sidecar import load_sidecar

BATTERY = {"type": "turnigy-2s-370", "cells_series": 2, "capacity_mAh": 370}
DISCHARGE_META = {"kind": "discharge", "battery": dict(BATTERY)}


def discharge_columns(rng: np.random.Generator, n: int = 2000, rate_hz: float = 100.0) -> dict[str, np.ndarray]:
    """time_s, voltage_V, current_A of a plausible discharge at ``rate_hz`` with seeded noise."""
    t = np.arange(n) / rate_hz
    v = 8.2 - 0.8 * t / t[-1] + rng.normal(0.0, 0.005, n)
    i = 0.37 + rng.normal(0.0, 0.002, n)
    return {"time_s": t, "voltage_V": v, "current_A": i}


def _cell(value, decimal: str) -> str:
    text = value if isinstance(value, str) else repr(float(value))
    return text.replace(".", decimal) if decimal != "." and not isinstance(value, str) else text


def write_csv(path: Path, columns: dict[str, list | np.ndarray], *, header: bool = True, delimiter: str = ",",
              decimal: str = ".", comments: tuple[str, ...] = (), bom: bool = False,
              encoding: str = "utf-8", blank_after: tuple[int, ...] = ()) -> Path:
    """Write a CSV; ``blank_after`` inserts an empty line after those data rows (0-based)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    names = list(columns)
    n = len(columns[names[0]])
    lines = [f"# {c}" for c in comments]
    if header:
        lines.append(delimiter.join(names))
    for r in range(n):
        lines.append(delimiter.join(_cell(columns[c][r], decimal) for c in names))
        if r in blank_after:
            lines.append("")
    data = ("\ufeff" if bom else "") + "\n".join(lines) + "\n"
    path.write_bytes(data.encode(encoding))
    return path


def write_yaml(path: Path, data: dict | str) -> Path:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return path


def ingest(log: Path, kind: str, defaults: dict | None = None):
    """What the pipeline does per CSV log: sidecar, then reader. Returns (metadata, used, problems, result)."""
    meta, used, problems = load_sidecar(log, kind, defaults or {})
    result = read_csv_log(log, kind, meta)
    return meta, used, [*problems, *result.problems], result
