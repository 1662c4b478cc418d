"""Turn results files into the plain dicts the report templates render.

Nothing here computes a physical result: values are read from the results files and formatted.
A file that is absent yields ``None`` (the template then says "not produced").
"""

from __future__ import annotations

import csv
import hashlib
import json
import math
import re
from pathlib import Path
from typing import Any

from fwav_ident import atomic
from fwav_ident.plotting.report_style import STATUS_COLOURS, load_colour, wing_colour

MODEL_ORDER = ("servo", "geartrain", "battery", "driveline", "wing")
FIGURE_EXTENSIONS = (".png", ".svg", ".jpg", ".jpeg")


# ------------------------------------------------------------------------------------------------
# formatting
# ------------------------------------------------------------------------------------------------


def fmt(x: Any, digits: int = 4) -> str:
    """A number with ``digits`` significant digits; text unchanged; ``None``/NaN as an en dash."""
    if x is None or x == "":
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if not math.isfinite(x):
            return "–"
        return f"{x:.{digits}g}"
    return str(x)


def fmt_pm(value: Any, stderr: Any) -> str:
    """``value ± stderr`` (stderr with two significant digits), or the value alone."""
    if isinstance(stderr, (int, float)) and not isinstance(stderr, bool) and math.isfinite(stderr):
        return f"{fmt(value)} ± {fmt(float(stderr), 2)}"
    return fmt(value)


def sha256_file(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def read_json(path: str | Path | None) -> dict | None:
    if path is None or not Path(path).is_file():
        return None
    return json.loads(Path(path).read_text(encoding="utf-8"))


def colour_of(column: str, value: Any) -> str | None:
    """Palette colour for a cell naming a wing or a drive-line load (one colour per wing/load)."""
    col = column.lower()
    if col in ("wing", "vehicle_wing") and value not in (None, ""):
        return wing_colour(str(value))
    if col in ("load", "load_name", "load.name") and value not in (None, ""):
        return load_colour(str(value))
    return None


# ------------------------------------------------------------------------------------------------
# inventory and QC
# ------------------------------------------------------------------------------------------------


def load_inventory(path: str | Path | None) -> dict | None:
    """Rows of ``results/qc/inventory.tsv``, counts per status, rejected rows first."""
    if path is None or not Path(path).is_file():
        return None
    from fwav_ident.exceptions import printable
    from fwav_ident.pipeline.ingest import read_inventory

    # shown escaped: a tab, newline or bidirectional control in a file name is seen as typed
    rows = [{k: printable(v) for k, v in r.items()} for r in read_inventory(path)]
    statuses = ("accepted", "rejected", "excluded", "ignored")
    counts = {s: sum(r.get("status") == s for r in rows) for s in statuses}
    order = {"rejected": 0, "excluded": 1, "accepted": 2, "ignored": 3}
    return {
        "rows": sorted(rows, key=lambda r: (order.get(r.get("status", ""), 9), r.get("kind", ""), r.get("run_id", ""))),
        "counts": counts,
        "rejected": [r for r in rows if r.get("status") == "rejected"],
        "excluded": [r for r in rows if r.get("status") == "excluded"],
        "warned": [r for r in rows if r.get("status") == "accepted" and r.get("reason")],
        "colours": STATUS_COLOURS,
    }


def downstream_failures(result_paths: list[str | Path], param_paths: list[str | Path]) -> list[dict]:
    """Results whose stage failed for one log or group (the stage wrote the file with the reason
    instead of stopping the run): flight analyses and comparisons with ``failed``, parameter
    files flagged ``stage_failed``."""
    from fwav_ident.exceptions import printable
    from fwav_ident.pipeline.qc import STAGE_FAILED

    out = []
    for p in result_paths:
        try:
            d = read_json(p)
        except (OSError, ValueError):
            d = {"run_id": Path(p).stem, "failed": {"stage": "?", "reason": "unreadable result file"}}
        if d and d.get("failed"):
            out.append({"run_id": printable(d.get("run_id", Path(p).stem)), "stage": d["failed"].get("stage"),
                        "reason": printable(d["failed"].get("reason", "")), "path": str(p)})
    for p in param_paths:
        try:
            d = read_json(p)
        except (OSError, ValueError):
            continue
        for flag in (d or {}).get("flags", []):
            if flag.get("code") == STAGE_FAILED:
                out.append({"run_id": printable(d.get("group") or Path(p).stem), "stage": f"fit {d.get('model')}",
                            "reason": printable(flag.get("message", "")), "path": str(p)})
    return out


def load_qc(paths: list[str | Path]) -> dict[str, dict]:
    """QC records by run id."""
    out = {}
    for p in paths:
        rec = read_json(p)
        if rec is not None:
            out[rec.get("run_id", Path(p).stem)] = {**rec, "_qc_path": str(p)}
    return out


def truth_of(model: str, runs: list[str], qc: dict[str, dict]) -> tuple[dict[str, float], list[str]]:
    """True parameters of a group from its logs' sidecars (``synthetic.truth.<model>``).

    Returns the truth and the run ids it came from; empty for real logs.
    """
    truth: dict[str, float] = {}
    sources = []
    for r in runs:
        syn = ((qc.get(r) or {}).get("metadata") or {}).get("synthetic") or {}
        t = (syn.get("truth") or {}).get(model)
        if t:
            sources.append(r)
            for k, v in t.items():
                truth.setdefault(k, v)
    return truth, sources


def real_log_checks(qc: dict[str, dict]) -> list[dict]:
    """Ingest facts of the logs that are not synthetic (real lab or third-party files)."""
    rows = []
    for run_id, rec in sorted(qc.items()):
        meta = rec.get("metadata") or {}
        if meta.get("synthetic"):
            continue
        problems = rec.get("problems") or []
        rows.append({
            "run_id": run_id, "kind": rec.get("kind"), "path": rec.get("path"), "status": rec.get("status"),
            "n_samples": fmt(rec.get("n_samples")), "duration_s": fmt(rec.get("duration_s")),
            "bad_packets": fmt(rec.get("bad_packets")),
            "signals": ", ".join(sorted((rec.get("sample_rate_Hz") or {}).keys())) or "–",
            "problems": "; ".join(f"{p.get('severity')}: {p.get('message')}" for p in problems) or "–",
        })
    return rows


# ------------------------------------------------------------------------------------------------
# figures
# ------------------------------------------------------------------------------------------------


def expand_figures(paths: list[str | Path]) -> list[Path]:
    """Figure files from a list of files and directories (directories searched recursively)."""
    out: list[Path] = []
    for p in map(Path, paths):
        if p.is_dir():
            out += sorted(q for q in p.rglob("*") if q.suffix.lower() in FIGURE_EXTENSIONS)
        elif p.is_file() and p.suffix.lower() in FIGURE_EXTENSIONS:
            out.append(p)
    return out


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_") or "x"


class FigureStore:
    """Copies figures beside the report (``<out>/figures/<section>/...``) and returns relative paths."""

    def __init__(self, out_dir: Path):
        self.out_dir = out_dir
        self.root = out_dir / "figures"
        self._used: set[str] = set()

    def add(self, path: Path, section: str, caption: str) -> dict:
        parts = [p for p in path.parts[-3:-1] if p not in ("results", "figures")]
        name = _slug("_".join([*parts, path.name]))
        rel = f"figures/{_slug(section)}/{name}"
        while rel in self._used:
            rel = rel.replace(".", "_1.", 1)
        self._used.add(rel)
        dest = self.out_dir / rel
        atomic.write_bytes(dest, Path(path).read_bytes())
        return {"src": rel, "caption": caption, "name": path.name, "source": str(path)}


# ------------------------------------------------------------------------------------------------
# tables from CSV and JSON
# ------------------------------------------------------------------------------------------------


def _cell(v: str) -> Any:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return v
    return int(f) if re.fullmatch(r"[+-]?\d+", v.strip()) else f


def unit_header(column: str) -> str:
    """A column header with its unit from the name's suffix (``endurance_s`` -> ``endurance [s]``)."""
    suffixes = {"_s": "s", "_N": "N", "_W": "W", "_V": "V", "_A": "A", "_Hz": "Hz", "_rad": "rad",
                "_m_s": "m/s", "_mAh": "mAh", "_m": "m", "_kg": "kg", "_Nm": "N m", "_deg": "deg",
                "_J": "J", "_pct": "%", "_rad_s": "rad/s", "_kg_m2": "kg m²", "_Ah": "A h"}
    for suf in sorted(suffixes, key=len, reverse=True):
        if column.endswith(suf) and len(column) > len(suf):
            return f"{column[: -len(suf)]} [{suffixes[suf]}]"
    return column


def csv_table(path: str | Path | None, max_rows: int = 150) -> dict | None:
    """A CSV results file as ``{"path", "headers", "rows": [[{"text", "colour"}]], "truncated"}``."""
    if path is None or not Path(path).is_file():
        return None
    with open(path, encoding="utf-8", newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, [])
        data = list(reader)
    rows = [[{"text": fmt(_cell(v)), "colour": colour_of(h, v)} for h, v in zip(header, r, strict=False)]
            for r in data[:max_rows]]
    return {"path": str(path), "name": Path(path).name, "headers": [unit_header(h) for h in header],
            "columns": header, "rows": rows, "truncated": max(0, len(data) - max_rows)}


def flat_items(d: Any, prefix: str = "") -> list[tuple[str, Any]]:
    """Flatten a JSON object into ``(dotted.key, scalar)`` pairs (lists of scalars joined)."""
    out: list[tuple[str, Any]] = []
    if isinstance(d, dict):
        for k, v in d.items():
            out += flat_items(v, f"{prefix}.{k}" if prefix else str(k))
    elif isinstance(d, list):
        if all(not isinstance(v, (dict, list)) for v in d):
            text = ", ".join(fmt(v) for v in d[:12]) + (" …" if len(d) > 12 else "")
            out.append((prefix, text))
        else:
            for i, v in enumerate(d[:20]):
                out += flat_items(v, f"{prefix}[{i}]")
    else:
        out.append((prefix, d))
    return out


def json_table(path: str | Path | None, max_rows: int = 80) -> dict | None:
    """A JSON results file as a two-column key/value table (scalars only, long arrays elided)."""
    d = read_json(path)
    if d is None:
        return None
    items = [(k, fmt(v)) for k, v in flat_items(d) if not k.endswith(("_rad_series", "time_s"))]
    return {"path": str(path), "name": Path(path).name, "rows": items[:max_rows],
            "truncated": max(0, len(items) - max_rows)}


def results_table(path: str | Path) -> dict | None:
    """CSV or JSON results file as a table (``kind`` tells the template which layout)."""
    p = Path(path)
    if p.suffix.lower() == ".csv":
        t = csv_table(p)
        return {**t, "kind": "csv"} if t else None
    if p.suffix.lower() == ".json":
        t = json_table(p)
        return {**t, "kind": "json"} if t else None
    return None
