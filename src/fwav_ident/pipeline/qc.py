"""The end-of-ingest gate: counts of the inventory, and ``strict`` mode."""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from fwav_ident.exceptions import DataFormatError
from fwav_ident.fitting.paramfile import atomic_write_text


def write_summary(inventory_tsv: str, out_json: str, *, strict: bool = False) -> dict:
    """Write the status counts; with ``strict`` raise if any log was rejected.

    Raises
    ------
    DataFormatError
        In strict mode, naming every rejected log and its reason.
    """
    df = pd.read_csv(inventory_tsv, sep="\t", dtype=str, keep_default_na=False)
    counts = {s: int((df["status"] == s).sum()) for s in ("accepted", "rejected", "excluded", "ignored")}
    rejected = df[df["status"] == "rejected"]
    summary = {"counts": counts,
               "rejected": [{"run_id": r.run_id, "kind": r.kind, "path": r.path, "reason": r.reason}
                            for r in rejected.itertuples()]}
    if strict and len(rejected):
        lines = "; ".join(f"{r.path}: {r.reason}" for r in rejected.itertuples())
        raise DataFormatError(f"strict mode: {len(rejected)} log(s) rejected: {lines}")
    atomic_write_text(out_json, json.dumps(summary, indent=2) + "\n")
    Path(out_json).touch()
    return summary
