"""Write synthetic lab logs as instruments do: a CSV with ``#`` comment lines and a YAML sidecar.

Shared by the synthetic-lab generators of every CSV kind (dynamometer, geartrain sweep, discharge,
drive-line sweep). The CSV dialect is the default one of docs/data-contract.md section 2 (comma,
``.`` decimal point, one header row, UTF-8); the sidecar is ``<stem>.yaml`` beside the CSV.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from fwav_ident.atomic import write_text

#: Top-level sidecar keys in the order a technician reads them; unknown keys follow in insertion
#: order (the sidecar schema, not this writer, decides which keys are allowed).
SIDECAR_KEY_ORDER: tuple[str, ...] = (
    "kind", "recorded", "rig", "operator", "notes",
    "servo", "wing", "stand", "encoder", "command", "idle_power_W",
    "battery", "load", "drive", "excitation", "air", "vehicle", "signals",
    "columns", "csv", "use", "exclude", "synthetic",
)


def plain(value: Any) -> Any:
    """Convert numpy scalars/arrays and tuples, recursively, into YAML-safe Python values."""
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if isinstance(value, np.ndarray):
        return [plain(v) for v in value.tolist()]
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, Path):
        return str(value)
    return value


def ordered_sidecar(sidecar: Mapping[str, Any]) -> dict[str, Any]:
    """Return ``sidecar`` as plain values with its top-level keys in :data:`SIDECAR_KEY_ORDER`."""
    data = plain(sidecar)
    first = [k for k in SIDECAR_KEY_ORDER if k in data]
    rest = [k for k in data if k not in SIDECAR_KEY_ORDER]
    return {k: data[k] for k in first + rest}


def sidecar_path(csv_path: str | os.PathLike) -> Path:
    """The sidecar belonging to a log: ``<stem>.yaml`` in the same folder."""
    p = Path(csv_path)
    return p.with_suffix(".yaml")


def write_log(
    csv_path: str | os.PathLike,
    df: pd.DataFrame,
    sidecar: Mapping[str, Any],
    comments: Iterable[str] = (),
    *,
    float_format: str | None = "%.7g",
) -> tuple[Path, Path]:
    """Write ``df`` as a CSV log with ``# ...`` comment lines, and its YAML sidecar.

    Parameters
    ----------
    csv_path : path-like
        Target ``.csv`` path; the folder is created if missing.
    df : pandas.DataFrame
        The table as the instrument would export it (its own column names and units; the
        sidecar's ``columns:`` maps them). Written without the index; NaN as an empty field.
    sidecar : mapping
        Sidecar content; numpy values are converted, top-level keys ordered by
        :data:`SIDECAR_KEY_ORDER`.
    comments : iterable of str
        Comment lines written before the header, each prefixed by ``"# "`` (no newlines inside).
    float_format : str or None, optional
        ``printf``-style format of floats (``None``: full precision).

    Returns
    -------
    (Path, Path)
        The CSV path and the sidecar path.

    Raises
    ------
    ValueError
        If a comment holds a newline, or ``csv_path`` does not end in ``.csv``.
    """
    csv_path = Path(csv_path)
    if csv_path.suffix != ".csv":
        raise ValueError(f"write_log: {csv_path} must end in .csv")
    lines = []
    for c in comments:
        if "\n" in c or "\r" in c:
            raise ValueError(f"write_log: comment {c!r} holds a newline; give one line per item")
        lines.append(f"# {c}".rstrip() + "\n")
    csv_path.parent.mkdir(parents=True, exist_ok=True)
    body = df.to_csv(index=False, float_format=float_format, lineterminator="\n")
    write_text(csv_path, "".join(lines) + body)
    yaml_path = sidecar_path(csv_path)
    text = yaml.safe_dump(ordered_sidecar(sidecar), sort_keys=False, default_flow_style=None,
                          allow_unicode=True, width=100)
    write_text(yaml_path, text)
    return csv_path, yaml_path
