"""Find the logs under ``raw_data/`` and give each its run id (data-contract.md section 1).

Called by the workflow at parse time, so it must be cheap: it lists folders and, for grouping,
reads sidecars; it never opens a log. Nothing under ``raw_data/`` is written.
"""

from __future__ import annotations

import re
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fwav_ident.nomenclature import KINDS, LOG_EXTENSIONS, MODELS

_RUN_ID_BAD = re.compile(r"[^A-Za-z0-9._-]")
_GROUP_BAD = re.compile(r"[^A-Za-z0-9_-]")
RESERVED_GROUPS = frozenset({"runs"})


def sanitize_id(name: str) -> str:
    """Run id: every character outside ``[A-Za-z0-9._-]`` becomes ``_``."""
    return _RUN_ID_BAD.sub("_", name)


def sanitize_group(name: str) -> str:
    """Group id: every character outside ``[A-Za-z0-9_-]`` becomes ``_``; ``runs`` is reserved."""
    gid = _GROUP_BAD.sub("_", str(name))
    return f"{gid}_" if gid in RESERVED_GROUPS else gid


def is_skipped(name: str) -> bool:
    """Hidden files, temporary and editor lock files are skipped silently."""
    return (name.startswith((".", "~")) or name.endswith(("~", ".swp", ".swo", ".tmp"))
            or name.startswith(".#"))


@dataclass(frozen=True)
class Entry:
    """One file found under ``raw_data/``.

    ``status`` is ``log`` for a log to ingest, ``ignored`` for a non-log file, or ``rejected`` for a
    log that cannot get its own run id (collision); ``reason`` says why.
    """

    kind: str
    path: str
    run_id: str
    status: str
    reason: str = ""
    sidecar: str | None = None

    @property
    def is_log(self) -> bool:
        return self.status == "log"


def run_id_for(kind: str, path: Path) -> str:
    """The run id of a log (CSV kinds: stem; flight: stem + ``_`` + lower-case extension)."""
    if kind == "flight":
        return sanitize_id(f"{path.stem}_{path.suffix[1:].lower()}")
    return sanitize_id(path.stem)


def _is_log(kind: str, path: Path) -> bool:
    return path.suffix in LOG_EXTENSIONS[kind]


def discover(raw_dir: str | Path, root: str | Path | None = None) -> list[Entry]:
    """List every file of every kind folder of ``raw_dir``, sorted by kind then path.

    Parameters
    ----------
    raw_dir : path
        The ``raw_data`` folder.
    root : path, optional
        Paths in the entries are written relative to it (default: the parent of ``raw_dir``).
    """
    raw_dir = Path(raw_dir)
    root = Path(root) if root is not None else raw_dir.parent
    entries: list[Entry] = []

    def rel(p: Path) -> str:
        try:
            return p.relative_to(root).as_posix()
        except ValueError:
            return p.as_posix()

    if not raw_dir.is_dir():
        return entries
    for top in sorted(raw_dir.iterdir()):
        if is_skipped(top.name):
            continue
        if top.is_file():
            entries.append(Entry("-", rel(top), sanitize_id(top.name), "ignored",
                                 "not inside a kind folder (expected raw_data/<kind>/<log>)"))
        elif top.is_dir() and top.name not in KINDS:
            entries.append(Entry("-", rel(top) + "/", sanitize_id(top.name), "ignored",
                                 f"folder {top.name!r} is not a log kind (expected one of {', '.join(KINDS)})"))
    for kind in KINDS:
        folder = raw_dir / kind
        if not folder.is_dir():
            continue
        files = sorted(p for p in folder.iterdir() if p.is_file() and not is_skipped(p.name))
        logs = [p for p in files if _is_log(kind, p)]
        stems = {p.stem for p in logs}
        by_id: dict[str, list[Path]] = defaultdict(list)
        for p in logs:
            by_id[run_id_for(kind, p)].append(p)
        for p in files:
            if _is_log(kind, p):
                rid = run_id_for(kind, p)
                sidecar = p.with_suffix(".yaml")
                side = rel(sidecar) if sidecar.is_file() else None
                others = [q for q in by_id[rid] if q != p]
                if others:
                    entries.append(Entry(kind, rel(p), rid, "rejected",
                                         f"run id {rid!r} is also the id of {', '.join(rel(q) for q in others)}: "
                                         "rename one of them so that their sanitised names differ", side))
                else:
                    entries.append(Entry(kind, rel(p), rid, "log", "", side))
            elif p.suffix == ".yaml" and p.stem in stems:
                continue  # a sidecar belongs to its log's row
            else:
                reason = ("sidecar without a log" if p.suffix == ".yaml" else
                          f"not a {kind} log (extension {p.suffix or 'none'!s}; expected "
                          f"{' or '.join(LOG_EXTENSIONS[kind])})")
                entries.append(Entry(kind, rel(p), sanitize_id(p.name), "ignored", reason))
    return entries


def _dig(d: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        if not isinstance(d, dict) or part not in d:
            return None
        d = d[part]
    return d


def read_group(entry: Entry, root: str | Path, defaults: dict | None, key: str) -> str | None:
    """The sanitised group id a log belongs to (``servo.model``, ``battery.type``, ``load.name``).

    Reads the sidecar (falling back to the config defaults) without validating it: an invalid
    sidecar rejects the log at ingest, and the group fit then leaves it out. ``None`` when the
    group cannot be read.
    """
    import yaml

    value = None
    if entry.sidecar:
        try:
            side = yaml.safe_load((Path(root) / entry.sidecar).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, yaml.YAMLError):
            side = None
        value = _dig(side, key) if isinstance(side, dict) else None
    if value is None:
        value = _dig(defaults or {}, key)
    if value is None or isinstance(value, (dict, list)) or str(value).strip() == "":
        return None
    return sanitize_group(str(value))


def groups(entries: list[Entry], root: str | Path, defaults: dict | None) -> dict[str, dict[str, list[str]]]:
    """``{model: {group: [run_id, ...]}}`` over the logs of each model's kind."""
    out: dict[str, dict[str, list[str]]] = {}
    from fwav_ident.nomenclature import OWN_RULE_MODELS  # the wing, grouped by wing.name

    for model, (kind, key, _form) in {**MODELS, **OWN_RULE_MODELS}.items():
        by_group: dict[str, list[str]] = defaultdict(list)
        for e in entries:
            if e.kind == kind and e.is_log:
                g = read_group(e, root, (defaults or {}).get(kind), key)
                if g is not None:
                    by_group[g].append(e.run_id)
        out[model] = dict(sorted(by_group.items()))
    return out
