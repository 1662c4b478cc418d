"""Ingest stage: one log -> its canonical table and QC record; all logs -> the inventory.

Failure policy (design.md): a bad log never stops the others. Whatever goes wrong inside a reader,
the job writes its QC record with status ``rejected`` and the reason, and an empty table with the
canonical columns, and exits normally. Outputs are written under a temporary name and renamed.
"""

from __future__ import annotations

import hashlib
import json
import os
import tempfile
import traceback
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident.exceptions import LogRejected, Problem
from fwav_ident.fitting.paramfile import _FILE_MODE, atomic_write_text, json_safe
from fwav_ident.nomenclature import FLIGHT_TABLE_COLUMNS
from fwav_ident.pipeline.discover import Entry

INVENTORY_COLUMNS = ("run_id", "kind", "path", "sha256", "status", "reason")


def sha256_of(path: str | os.PathLike, chunk: int = 1 << 20) -> str:
    """Hex SHA-256 of a file, streamed."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while block := fh.read(chunk):
            h.update(block)
    return h.hexdigest()


def empty_table(kind: str) -> pd.DataFrame:
    """The table a rejected or excluded log gets: canonical columns, no rows."""
    if kind == "flight":
        return pd.DataFrame({"time_s": pd.Series(dtype="float64"),
                             "signal": pd.Series(dtype="string"),
                             "value": pd.Series(dtype="float64")})[list(FLIGHT_TABLE_COLUMNS)]
    from fwav_ident.io.csvlog import empty_table as empty_csv_table

    return empty_csv_table(kind)


def atomic_write_parquet(df: pd.DataFrame, path: str | os.PathLike) -> None:
    """Write a parquet table to a temporary name beside ``path`` and rename it into place."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    os.close(fd)
    try:
        df.to_parquet(tmp, index=False)
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def read_log(path: str, kind: str, metadata: dict[str, Any]):
    """Dispatch to the reader of the log's format; returns an :class:`fwav_ident.io.ReadResult`."""
    if kind != "flight":
        from fwav_ident.io.csvlog import read_csv_log

        return read_csv_log(path, kind, metadata)
    suffix = Path(path).suffix.lower()
    signals = metadata.get("signals")
    if suffix == ".tlog":
        from fwav_ident.io.mavlink import read_tlog

        return read_tlog(path, signals=signals)
    if suffix == ".bin":
        from fwav_ident.io.dataflash import read_dataflash

        return read_dataflash(path, signals=signals)
    if suffix == ".mcap":
        from fwav_ident.io.mcap_reader import read_mcap

        return read_mcap(path, signals=signals)
    raise LogRejected(Problem("error", "unknown_format", f"{path}: extension {suffix!r} is not a "
                              "flight log format (expected .tlog, .bin, .BIN or .mcap)", {"file": path}))


def apply_use_window(table: pd.DataFrame, use: dict | None, path: str) -> tuple[pd.DataFrame, list[Problem]]:
    """Keep the samples with ``start_s <= time_s <= end_s`` (times of the canonical table)."""
    if not use or table.empty:
        return table, []
    start = use.get("start_s", -np.inf)
    end = use.get("end_s", np.inf)
    if start is not None and end is not None and end <= start:
        raise LogRejected(Problem("error", "bad_use_window", f"{path}: use window end_s={end} is not "
                                  f"after start_s={start} (expected start_s < end_s)", {"key": "use"}))
    t = table["time_s"].to_numpy()
    keep = (t >= (start if start is not None else -np.inf)) & (t <= (end if end is not None else np.inf))
    problems = [Problem("info", "use_window", f"use window {start}..{end} s kept {int(keep.sum())} of "
                        f"{len(t)} samples", {"key": "use"})]
    if not keep.any():
        raise LogRejected([*problems, Problem("error", "empty_use_window", f"{path}: the use window "
                           f"{start}..{end} s holds no samples (log spans {t.min():.3f}..{t.max():.3f} s)",
                           {"key": "use"})])
    return table.loc[keep].reset_index(drop=True), problems


def _table_facts(table: pd.DataFrame, kind: str) -> dict[str, Any]:
    """n_samples, duration_s and sample_rate_Hz of a (possibly windowed) table."""
    if table.empty:
        return {"n_samples": 0, "duration_s": 0.0, "sample_rate_Hz": {}}
    rates: dict[str, float] = {}
    if kind == "flight":
        groups = table.groupby("signal", sort=True, observed=True)["time_s"]
        for name, t in groups:
            dt = np.diff(np.sort(t.to_numpy()))
            rates[str(name)] = float(1.0 / np.median(dt)) if dt.size and np.median(dt) > 0 else 0.0
        n = int(table["time_s"].size)
    else:
        dt = np.diff(table["time_s"].to_numpy())
        rate = float(1.0 / np.median(dt)) if dt.size and np.median(dt) > 0 else 0.0
        rates = {c: rate for c in table.columns if c != "time_s"}
        n = len(table)
    t = table["time_s"].to_numpy()
    return {"n_samples": n, "duration_s": float(np.nanmax(t) - np.nanmin(t)), "sample_rate_Hz": rates}


def ingest_log(log_path: str, kind: str, run_id: str, defaults: dict | None,
               out_table: str, out_qc: str) -> dict[str, Any]:
    """Read one log with its sidecar, write its canonical table and QC record; return the record.

    Never raises for a bad log: the record's ``status`` is ``rejected`` and ``problems`` says why.
    """
    from fwav_ident.io.sidecar import load_sidecar

    record: dict[str, Any] = {"run_id": run_id, "kind": kind, "path": str(log_path),
                              "sha256": sha256_of(log_path), "status": "accepted", "problems": [],
                              "n_samples": 0, "duration_s": 0.0, "sample_rate_Hz": {}, "metadata": {},
                              "defaults_used": [], "bad_packets": 0, "info": {}}
    problems: list[Problem] = []
    table = empty_table(kind)
    try:
        metadata, defaults_used, side_problems = load_sidecar(log_path, kind, defaults or {})
        record["metadata"], record["defaults_used"] = metadata, list(defaults_used)
        problems += side_problems
        if metadata.get("exclude"):
            record["status"] = "excluded"
            reason = metadata["exclude"].get("reason", "excluded in its sidecar")
            problems.append(Problem("info", "excluded", f"excluded: {reason}", {"key": "exclude"}))
        else:
            result = read_log(log_path, kind, metadata)
            problems += result.problems
            table, window_problems = apply_use_window(result.table, metadata.get("use"), str(log_path))
            problems += window_problems
            info = dict(result.info)
            record["bad_packets"] = int(info.pop("bad_packets", 0) or 0)
            for key in ("n_samples", "duration_s", "sample_rate_Hz"):
                info.pop(key, None)
            record["info"] = info
            record.update(_table_facts(table, kind))
    except LogRejected as exc:
        problems += exc.problems
        table = empty_table(kind)
    except Exception as exc:  # a reader bug or an unforeseen file must not stop the workflow
        problems.append(Problem("error", "reader_crash",
                                f"{log_path}: the reader failed with {type(exc).__name__}: {exc} "
                                "(this is a defect of fwav-ident or a file format it does not know; "
                                "please report it with the file)",
                                {"file": str(log_path), "traceback": traceback.format_exc(limit=3)}))
        table = empty_table(kind)
    if any(p.severity == "error" for p in problems):
        record["status"] = "rejected"
        table = empty_table(kind)
        record.update(n_samples=0, duration_s=0.0, sample_rate_Hz={})
    record["problems"] = [p.to_dict() for p in problems]
    atomic_write_parquet(table, out_table)
    atomic_write_text(out_qc, json.dumps(json_safe(record), indent=2, default=str) + "\n")
    return record


def _clean(text: Any) -> str:
    return " ".join(str(text).replace("\t", " ").split())


def reason_of(record: dict[str, Any]) -> str:
    """Inventory reason: the problems' messages joined by ``"; "`` (empty when there are none)."""
    shown = [p for p in record.get("problems", []) if p.get("severity") in ("error", "warning")]
    if record.get("status") == "excluded":
        shown = [p for p in record.get("problems", []) if p.get("code") == "excluded"] + shown
    return "; ".join(_clean(p["message"]) for p in shown)


def write_inventory(entries: Iterable[Entry], qc_paths: Iterable[str], root: str | Path,
                    out_tsv: str) -> pd.DataFrame:
    """Write ``results/qc/inventory.tsv``: one row per log (from its QC record) and per other file."""
    records = {}
    for qp in qc_paths:
        rec = json.loads(Path(qp).read_text(encoding="utf-8"))
        records[(rec["kind"], rec["run_id"])] = rec
    rows = []
    for e in entries:
        if e.is_log:
            rec = records.get((e.kind, e.run_id))
            if rec is None:
                rows.append((e.run_id, e.kind, e.path, sha256_of(Path(root) / e.path), "rejected",
                             "no QC record was produced for this log"))
            else:
                rows.append((e.run_id, e.kind, e.path, rec["sha256"], rec["status"], reason_of(rec)))
        else:
            p = Path(root) / e.path.rstrip("/")
            digest = sha256_of(p) if p.is_file() else ""
            rows.append((e.run_id, e.kind, e.path, digest, e.status, e.reason))
    df = pd.DataFrame([[_clean(v) for v in r] for r in rows], columns=list(INVENTORY_COLUMNS))
    atomic_write_text(out_tsv, df.to_csv(sep="\t", index=False, lineterminator="\n"))
    return df


def rejection_summary(inventory_tsv: str | Path) -> tuple[int, int, list[str]]:
    """``(n_rejected, n_logs, rejected run ids)`` from an inventory file."""
    df = pd.read_csv(inventory_tsv, sep="\t", dtype=str, keep_default_na=False)
    logs = df[df["status"].isin(["accepted", "rejected", "excluded"])]
    rejected = logs[logs["status"] == "rejected"]
    return len(rejected), len(logs), [f"{k}/{r}" for k, r in zip(rejected["kind"], rejected["run_id"], strict=True)]
