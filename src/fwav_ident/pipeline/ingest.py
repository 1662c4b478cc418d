"""Ingest stage: one log -> its canonical table and QC record; all logs -> the inventory.

Failure policy (README, "A bad log never stops the others"): a bad log never stops the others. Whatever goes wrong inside a reader,
the job writes its QC record with status ``rejected`` and the reason, and an empty table with the
canonical columns, and exits normally. Outputs are written under a temporary name and renamed.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import signal
import threading
import traceback
from collections.abc import Iterable
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from fwav_ident.atomic import write_json, write_parquet, write_text
from fwav_ident.exceptions import LogRejected, Problem, printable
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


class ReadTimeout(BaseException):
    """The reader ran past the per-file time budget (a BaseException, so that no ``except
    Exception`` inside a reader swallows it)."""


@contextmanager
def time_budget(seconds: float | None):
    """Raise :class:`ReadTimeout` in the block after ``seconds`` of wall time (main thread of a
    POSIX process only; elsewhere no budget is applied)."""
    usable = (seconds and seconds > 0 and hasattr(signal, "setitimer")
              and threading.current_thread() is threading.main_thread())
    if not usable:
        yield
        return

    def _expired(signum, frame):
        raise ReadTimeout(seconds)

    previous = signal.signal(signal.SIGALRM, _expired)
    signal.setitimer(signal.ITIMER_REAL, float(seconds))
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)


def outside_raw_data(log_path: str | os.PathLike) -> list[str]:
    """The log and sidecar paths that resolve outside the ``raw_data`` folder of ``log_path``
    (``raw_data/<kind>/<name>``); only links are resolved, nothing is opened."""
    from fwav_ident.io.sidecar import sidecar_path

    log_path = Path(log_path)
    raw = Path(os.path.realpath(log_path.parent.parent))
    out = []
    for p in (log_path, sidecar_path(log_path)):
        if p.is_symlink() and not Path(os.path.realpath(p)).is_relative_to(raw):
            out.append(str(p))
    return out


_QUOTED = re.compile("'[^']*'|\"[^\"]*\"")


def _no_content(text: str) -> str:
    """An exception text without quoted parts (which may hold file content)."""
    return printable(_QUOTED.sub("'...'", " ".join(str(text).split()))[:300])


def _wing_bench_qc(table: pd.DataFrame, record: dict[str, Any], log_path: str) -> list[Problem]:
    """Dwells and rests of a wing-bench log into its record (docs/data-contract.md section 6)."""
    from fwav_ident.pipeline.wing_bench import check_wing_bench

    problems, facts = check_wing_bench(table, record["metadata"], log_path)
    record.update(facts)
    return problems


def ingest_log(log_path: str, kind: str, run_id: str, defaults: dict | None,
               out_table: str, out_qc: str, limits: dict | None = None) -> dict[str, Any]:
    """Read one log with its sidecar, write its canonical table and QC record; return the record.

    Never raises for a bad log: the record's ``status`` is ``rejected`` and ``problems`` says why.
    ``limits`` is config ``qc`` (plausible ranges, minimum samples and duration, ``read_budget_s``;
    :func:`fwav_ident.pipeline.qc.check_limits`).
    """
    from fwav_ident.io.sidecar import load_sidecar
    from fwav_ident.pipeline.qc import DEFAULT_READ_BUDGET_S, check_limits

    outside = outside_raw_data(log_path)
    record: dict[str, Any] = {"run_id": run_id, "kind": kind, "path": str(log_path),
                              "sha256": "" if str(log_path) in outside else sha256_of(log_path),
                              "status": "accepted", "problems": [],
                              "n_samples": 0, "duration_s": 0.0, "sample_rate_Hz": {}, "metadata": {},
                              "defaults_used": [], "bad_packets": 0, "info": {}}
    if kind == "wing_bench":
        record.update(dwells=[], rests=[])
    problems: list[Problem] = []
    table = empty_table(kind)
    budget = float((limits or {}).get("read_budget_s", DEFAULT_READ_BUDGET_S))
    try:
        if outside:
            raise LogRejected([Problem("error", "outside_raw_data", f"{printable(p)} is a symbolic link "
                                       "that resolves outside raw_data/ (not read: logs and sidecars must "
                                       "be inside raw_data/)", {"file": p}) for p in outside])
        with time_budget(budget):
            metadata, defaults_used, side_problems = load_sidecar(log_path, kind, defaults or {})
        record["metadata"], record["defaults_used"] = metadata, list(defaults_used)
        problems += side_problems
        if metadata.get("exclude"):
            record["status"] = "excluded"
            reason = metadata["exclude"].get("reason", "excluded in its sidecar")
            problems.append(Problem("info", "excluded", f"excluded: {reason}", {"key": "exclude"}))
        else:
            with time_budget(budget):
                result = read_log(log_path, kind, metadata)
            problems += result.problems
            table, window_problems = apply_use_window(result.table, metadata.get("use"), str(log_path))
            problems += window_problems
            problems += check_limits(table, kind, str(log_path), limits)
            info = dict(result.info)
            record["bad_packets"] = int(info.pop("bad_packets", 0) or 0)
            for key in ("n_samples", "duration_s", "sample_rate_Hz"):
                info.pop(key, None)
            record["info"] = info
            record.update(_table_facts(table, kind))
            if kind == "wing_bench":
                problems += _wing_bench_qc(table, record, log_path)
    except LogRejected as exc:
        problems += exc.problems
        table = empty_table(kind)
    except ReadTimeout:
        problems.append(Problem("error", "read_timeout", f"{printable(log_path)}: reading took longer than "
                                f"the per-file time budget of {budget:g} s (config qc.read_budget_s); "
                                "expected a log the reader gets through in that time",
                                {"file": str(log_path)}))
        table = empty_table(kind)
    except MemoryError:
        problems.append(Problem("error", "reader_crash", f"{printable(log_path)}: the reader ran out of "
                                "memory (MemoryError)", {"file": str(log_path)}))
        table = empty_table(kind)
    except Exception as exc:  # a reader bug or an unforeseen file must not stop the workflow
        problems.append(Problem("error", "reader_crash",
                                f"{printable(log_path)}: the reader failed with {type(exc).__name__}: "
                                f"{_no_content(exc)} (this is a defect of fwav-ident or a file format it "
                                "does not know; please report it with the file)",
                                {"file": str(log_path), "traceback": traceback.format_exc(limit=3)}))
        table = empty_table(kind)
    if any(p.severity == "error" for p in problems):
        record["status"] = "rejected"
        table = empty_table(kind)
        record.update(n_samples=0, duration_s=0.0, sample_rate_Hz={})
    record["problems"] = [p.to_dict() for p in problems]
    write_parquet(out_table, table)
    write_json(out_qc, record, default=str)
    return record


_TSV_ESCAPES = {"\\": "\\\\", "\t": "\\t", "\n": "\\n", "\r": "\\r"}
_TSV_UNESCAPES = {"\\": "\\", "t": "\t", "n": "\n", "r": "\r"}
_TSV_SPECIAL = re.compile(r"[\\\t\n\r]")
_TSV_ESCAPED = re.compile(r"\\(.)", re.S)


def escape_tsv(text: Any) -> str:
    """One inventory field: backslash, tab, newline and carriage return written as ``\\\\``,
    ``\\t``, ``\\n``, ``\\r`` (nothing is quoted; :func:`unescape_tsv` undoes it)."""
    return _TSV_SPECIAL.sub(lambda m: _TSV_ESCAPES[m.group(0)], str(text))


def unescape_tsv(text: str) -> str:
    """The original text of an inventory field written by :func:`escape_tsv`."""
    return _TSV_ESCAPED.sub(lambda m: _TSV_UNESCAPES.get(m.group(1), "\\" + m.group(1)), text)


def read_inventory(path: str | Path) -> list[dict[str, str]]:
    """Rows of an inventory file as dicts of the original (unescaped) texts."""
    lines = Path(path).read_text(encoding="utf-8").split("\n")
    header = lines[0].split("\t")
    return [dict(zip(header, (unescape_tsv(f) for f in line.split("\t")), strict=False))
            for line in lines[1:] if line]


def reason_of(record: dict[str, Any]) -> str:
    """Inventory reason: the problems' messages joined by ``"; "`` (empty when there are none)."""
    shown = [p for p in record.get("problems", []) if p.get("severity") in ("error", "warning")]
    if record.get("status") == "excluded":
        shown = [p for p in record.get("problems", []) if p.get("code") == "excluded"] + shown
    return "; ".join(printable(" ".join(str(p["message"]).split())) for p in shown)


def write_inventory(entries: Iterable[Entry], qc_paths: Iterable[str], root: str | Path,
                    out_tsv: str) -> pd.DataFrame:
    """Write ``results/qc/inventory.tsv``: one row per log (from its QC record) and per other entry.

    A true TSV: one header line, one line per row, fields separated by a tab and never quoted;
    :func:`escape_tsv` escapes the characters that cannot appear in a field. Entries that are not
    regular files inside ``raw_data/`` (links out of it, FIFOs, devices, folders) get no checksum.
    """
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
            digest = sha256_of(p) if getattr(e, "regular", True) and p.is_file() else ""
            rows.append((e.run_id, e.kind, e.path, digest, e.status, printable(e.reason)))
    df = pd.DataFrame([[str(v) for v in r] for r in rows], columns=list(INVENTORY_COLUMNS))
    text = "\n".join("\t".join(escape_tsv(v) for v in r) for r in [INVENTORY_COLUMNS, *df.itertuples(index=False)])
    write_text(out_tsv, text + "\n")
    return df


def rejection_summary(inventory_tsv: str | Path) -> tuple[int, int, list[str]]:
    """``(n_rejected, n_logs, rejected run ids)`` from an inventory file."""
    rows = read_inventory(inventory_tsv)
    logs = [r for r in rows if r.get("status") in ("accepted", "rejected", "excluded")]
    rejected = [r for r in logs if r["status"] == "rejected"]
    return len(rejected), len(logs), [f"{r['kind']}/{r['run_id']}" for r in rejected]
