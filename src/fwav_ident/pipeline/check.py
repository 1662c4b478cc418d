"""The ingest stage's verdict on logs, without the workflow: ``fwav-ident check``.

:func:`check_log` runs exactly what the ``ingest`` rule runs, :func:`fwav_ident.pipeline.ingest.
ingest_log`, with the sidecar and the config defaults the rule would use, but writes its table and
QC record into a temporary folder that is deleted afterwards; so the verdict, the codes and the
messages are the ingest stage's by construction. A log whose run id collides with another file of
its folder is rejected by discovery before ingest (`docs/data-contract.md` section 1); the check
runs discovery over the log's ``raw_data`` folder to give that verdict too.
"""

from __future__ import annotations

import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from fwav_ident.nomenclature import KINDS, LOG_EXTENSIONS


@dataclass
class Verdict:
    """The ingest verdict on one log.

    Attributes
    ----------
    path : str
        The log as given.
    kind : str
        Its kind.
    run_id : str
        Its run id.
    status : str
        ``accepted``, ``rejected`` or ``excluded``.
    problems : list of dict
        The QC record's problems (severity, code, message, where), in the ingest stage's order.
    """

    path: str
    kind: str
    run_id: str
    status: str
    problems: list[dict[str, Any]] = field(default_factory=list)


def config_defaults(config_path: str | Path | None, kind: str) -> dict[str, Any]:
    """``defaults.<kind>`` of a config file (empty without one), as the ingest rule passes them."""
    if config_path is None:
        return {}
    data = yaml.safe_load(Path(config_path).read_text(encoding="utf-8")) or {}
    return dict((data.get("defaults") or {}).get(kind) or {})


def expand(paths: list[str]) -> list[Path]:
    """Files as given; a folder (a kind folder or a ``raw_data`` folder) stands for its logs."""
    out: list[Path] = []
    for p in map(Path, paths):
        if not p.is_dir():
            out.append(p)
            continue
        folders = [p] if p.name in KINDS else [p / k for k in KINDS if (p / k).is_dir()]
        for folder in folders:
            out += sorted(q for q in folder.iterdir()
                          if q.is_file() and q.suffix in LOG_EXTENSIONS[folder.name])
    return out


def _collision(log: Path, kind: str) -> str | None:
    """The discovery reason when the log's run id collides with another file, else None."""
    from fwav_ident.pipeline.discover import discover

    raw = log.parent.parent
    if log.parent.name != kind:
        return None
    for entry in discover(raw, root=raw.parent):
        if entry.kind == kind and (raw.parent / entry.path).resolve() == log.resolve():
            return entry.reason if entry.status == "rejected" else None
    return None


def check_log(log_path: str | Path, kind: str | None = None,
              defaults: dict[str, Any] | None = None) -> Verdict:
    """The ingest stage's verdict on one log, writing nothing outside a temporary folder.

    Parameters
    ----------
    log_path : path
        The log; its sidecar is ``<stem>.yaml`` beside it.
    kind : str, optional
        The log kind (default: the name of the log's folder).
    defaults : dict, optional
        ``defaults.<kind>`` of the configuration, deep-merged under the sidecar.

    Returns
    -------
    Verdict
    """
    from fwav_ident.pipeline.discover import run_id_for
    from fwav_ident.pipeline.ingest import ingest_log

    log = Path(log_path)
    kind = kind or log.parent.name
    if kind not in KINDS:
        raise ValueError(f"{log}: cannot tell the kind from folder {log.parent.name!r}; give "
                         f"--kind (one of {', '.join(KINDS)})")
    run_id = run_id_for(kind, log)
    clash = _collision(log, kind)
    if clash is not None:
        return Verdict(str(log), kind, run_id, "rejected",
                       [{"severity": "error", "code": "", "message": clash, "where": {}}])
    with tempfile.TemporaryDirectory(prefix="fwav-check-") as tmp:
        rec = ingest_log(str(log), kind, run_id, defaults or {},
                         str(Path(tmp) / f"{run_id}.parquet"), str(Path(tmp) / f"{run_id}.json"))
    return Verdict(str(log), kind, run_id, rec["status"], list(rec["problems"]))


def problem_line(problem: dict[str, Any]) -> str:
    """``severity: code: message``, without repeating a code the message already starts with."""
    code, message = problem.get("code") or "", str(problem.get("message", ""))
    if code and message.startswith(f"{code}: "):
        message = message[len(code) + 2:]
    severity = problem["severity"]
    return f"{severity}: {code}: {message}" if code else f"{severity}: {message}"
