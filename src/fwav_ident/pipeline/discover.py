"""Find the logs under ``raw_data/`` and give each its run id (docs/data-contract.md section 1).

Called by the workflow at parse time, so it must be cheap and must survive any file: it lists the
folders with one ``lstat`` per entry and, for grouping, reads each sidecar once (bounded: size,
depth and alias limits of :func:`fwav_ident.io.sidecar.parse_bounded`); it never opens a log and
never follows a symbolic link out of ``raw_data/``. Nothing under ``raw_data/`` is written.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fwav_ident.exceptions import printable
from fwav_ident.nomenclature import KINDS, LOG_EXTENSIONS, MODELS, OWN_RULE_MODELS

_RUN_ID_BAD = re.compile(r"[^A-Za-z0-9._-]")
_GROUP_BAD = re.compile(r"[^A-Za-z0-9_-]")
_REPEAT = re.compile(r"(.)\1{7,}")
RESERVED_GROUPS = frozenset({"runs"})
#: A sanitised id longer than this is shortened (docs/data-contract.md section 1).
MAX_ID_CHARS = 80
#: Characters of the sanitised id kept before the hash when an id is shortened.
ID_PREFIX_CHARS = 40
#: Fewest letters or digits an id keeps without a hash.
MIN_ID_ALNUM = 3


def _hash8(full_name: str) -> str:
    return hashlib.sha256(full_name.encode("utf-8", "surrogateescape")).hexdigest()[:8]


def _needs_hash(sid: str) -> bool:
    alnum = sum(c.isascii() and c.isalnum() for c in sid)
    return len(sid) > MAX_ID_CHARS or alnum < MIN_ID_ALNUM or _REPEAT.search(sid) is not None


def sanitize_id(name: str, full_name: str | None = None) -> str:
    """Run id: every character outside ``[A-Za-z0-9._-]`` becomes ``_``; shortened when needed.

    A sanitised id longer than 80 characters, with fewer than 3 letters or digits, or holding a run
    of 8 or more of one character becomes its first 40 characters + ``_`` + the first 8 hex digits
    of the sha256 of ``full_name`` (the file's full name, UTF-8; default ``name``)
    (docs/data-contract.md section 1). The hash suffix makes the id unique and keeps it from
    ending in a periodic repeat, which Snakemake refuses as a wildcard value.
    """
    sid = _RUN_ID_BAD.sub("_", name)
    if not _needs_hash(sid):
        return sid
    return f"{sid[:ID_PREFIX_CHARS]}_{_hash8(name if full_name is None else full_name)}"


def sanitize_group(name: str) -> str:
    """Group id: every character outside ``[A-Za-z0-9_-]`` becomes ``_``; ``runs`` is reserved.

    A group id longer than 80 characters, without any letter or digit, or holding a run of 8 or
    more of one character is shortened like a run id (first 40 characters + ``_`` + 8 hex digits
    of the sha256 of the name).
    """
    text = str(name)
    gid = _GROUP_BAD.sub("_", text)
    if (len(gid) > MAX_ID_CHARS or not any(c.isascii() and c.isalnum() for c in gid)
            or _REPEAT.search(gid)):
        gid = f"{gid[:ID_PREFIX_CHARS]}_{_hash8(text)}"
    return f"{gid}_" if gid in RESERVED_GROUPS else gid


def is_skipped(name: str) -> bool:
    """Hidden files, temporary and editor lock files are skipped silently."""
    return (name.startswith((".", "~")) or name.endswith(("~", ".swp", ".swo", ".tmp"))
            or name.startswith(".#"))


@dataclass(frozen=True)
class Entry:
    """One directory entry found under ``raw_data/``.

    ``status`` is ``log`` for a log to ingest, ``ignored`` for a non-log entry, or ``rejected`` for
    a log that cannot be ingested (run-id collision, a link out of ``raw_data/``); ``reason`` says
    why. ``regular`` is False for entries whose content must not be read (links out of
    ``raw_data/``, FIFOs, devices, folders): the inventory gives them no checksum.
    """

    kind: str
    path: str
    run_id: str
    status: str
    reason: str = ""
    sidecar: str | None = None
    regular: bool = True

    @property
    def is_log(self) -> bool:
        return self.status == "log"


def run_id_for(kind: str, path: Path) -> str:
    """The run id of a log (CSV kinds: stem; flight: stem + ``_`` + lower-case extension)."""
    if kind == "flight":
        return sanitize_id(f"{path.stem}_{path.suffix[1:].lower()}", path.name)
    return sanitize_id(path.stem, path.name)


def _is_log(kind: str, path: Path) -> bool:
    return path.suffix in LOG_EXTENSIONS[kind]


_TYPE_NAMES = ((stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISCHR, "a character device"),
               (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"),
               (stat.S_ISDIR, "a folder (sub-folders are not searched)"))


def _type_name(mode: int) -> str:
    for test, name in _TYPE_NAMES:
        if test(mode):
            return name
    return "not a regular file"


def classify(path: Path, raw_real: Path) -> tuple[str, str]:
    """``("file", "")`` for a regular file inside ``raw_data/`` (directly or through a link that
    stays inside), else ``(what, reason)`` with ``what`` one of ``outside``, ``special``,
    ``dangling``, ``loop``, ``unreadable``. Only ``lstat``/``stat`` are called; nothing is opened.
    """
    try:
        st = path.lstat()
    except OSError as exc:
        return "unreadable", f"cannot be listed ({exc.strerror or exc})"
    if stat.S_ISLNK(st.st_mode):
        try:
            target = Path(os.path.realpath(path, strict=True))
        except FileNotFoundError:
            return "dangling", "a symbolic link whose target does not exist (dangling link)"
        except (OSError, RuntimeError) as exc:
            if getattr(exc, "errno", None) == 40 or isinstance(exc, RuntimeError):
                return "loop", "a symbolic link loop (the link never reaches a file)"
            return "unreadable", f"a symbolic link that cannot be resolved ({exc})"
        if not target.is_relative_to(raw_real):
            return "outside", ("a symbolic link that resolves outside raw_data/ (not read: logs and "
                               "sidecars must be inside raw_data/)")
        try:
            st = target.stat()
        except OSError as exc:
            return "unreadable", f"cannot be listed ({exc.strerror or exc})"
    if not stat.S_ISREG(st.st_mode):
        return "special", f"{_type_name(st.st_mode)}, not a regular file (not read)"
    return "file", ""


def _utf8(name: str) -> bool:
    """Whether a file name decoded from UTF-8 without loss (undecodable bytes become surrogates)."""
    return not any("\udc80" <= c <= "\udcff" for c in name)


def _shown(text: str) -> str:
    """A path as text that can be written: undecodable bytes of a name shown as ``\\xff``."""
    if _utf8(text):
        return text
    return os.fsencode(text).decode("utf-8", "backslashreplace")


def discover(raw_dir: str | Path, root: str | Path | None = None) -> list[Entry]:
    """List every entry of every kind folder of ``raw_dir``, sorted by kind then path.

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
            text = p.relative_to(root).as_posix()
        except ValueError:
            text = p.as_posix()
        return _shown(text)

    if not raw_dir.is_dir():
        return entries
    raw_real = Path(os.path.realpath(raw_dir))
    for top in sorted(raw_dir.iterdir()):
        if is_skipped(top.name):
            continue
        if top.name in KINDS and top.is_dir():
            continue
        what, why = classify(top, raw_real)
        if top.is_dir() and not top.is_symlink():
            entries.append(Entry("-", rel(top) + "/", sanitize_id(top.name), "ignored",
                                 f"folder {printable(top.name)!r} is not a log kind (expected one of "
                                 f"{', '.join(KINDS)})", regular=False))
        else:
            entries.append(Entry("-", rel(top), sanitize_id(top.name), "ignored",
                                 "not inside a kind folder (expected raw_data/<kind>/<log>)"
                                 + (f"; {why}" if why else ""), regular=what == "file"))
    for kind in KINDS:
        folder = raw_dir / kind
        if not folder.is_dir():
            continue
        names = sorted(p for p in folder.iterdir() if not is_skipped(p.name))
        kinds = {p: classify(p, raw_real) for p in names}
        files = [p for p in names if kinds[p][0] == "file" and _utf8(p.name)]
        logs = [p for p in files if _is_log(kind, p)]
        side_of = {p.stem: p for p in names if p.suffix == ".yaml"}
        log_stems = {p.stem for p in names if _is_log(kind, p)}
        by_id: dict[str, list[Path]] = defaultdict(list)
        for p in logs:
            by_id[run_id_for(kind, p)].append(p)
        for p in names:
            what, why = kinds[p]
            if not _utf8(p.name):
                entries.append(Entry(kind, rel(p), sanitize_id(_shown(p.name)),
                                     "rejected" if _is_log(kind, p) else "ignored",
                                     "the file name is not UTF-8 text (not read; rename it)", regular=False))
            elif _is_log(kind, p):
                rid = run_id_for(kind, p)
                side_path = side_of.get(p.stem)
                side_what, side_why = kinds[side_path] if side_path is not None else ("none", "")
                side = rel(side_path) if side_what == "file" else None
                others = [q for q in by_id[rid] if q != p]
                if what != "file":
                    status = "rejected" if what == "outside" else "ignored"
                    entries.append(Entry(kind, rel(p), rid, status, why, regular=False))
                elif side_what in ("outside", "special", "loop", "unreadable"):
                    entries.append(Entry(kind, rel(p), rid, "rejected",
                                         f"its sidecar {printable(side_path.name)!r} is {side_why}"))
                elif others:
                    entries.append(Entry(kind, rel(p), rid, "rejected",
                                         f"run id {rid!r} is also the id of "
                                         f"{', '.join(printable(rel(q)) for q in others)}: "
                                         "rename one of them so that their sanitised names differ", side))
                else:
                    entries.append(Entry(kind, rel(p), rid, "log", "", side))
            elif p.suffix == ".yaml" and p.stem in log_stems and what in ("file", "dangling"):
                continue  # a sidecar belongs to its log's row (a dangling one: the log has none)
            elif what != "file":
                entries.append(Entry(kind, rel(p), sanitize_id(p.name), "ignored", why, regular=False))
            else:
                reason = ("sidecar without a log" if p.suffix == ".yaml" else
                          f"not a {kind} log (extension {printable(p.suffix) or 'none'!s}; expected "
                          f"{' or '.join(LOG_EXTENSIONS[kind])})")
                entries.append(Entry(kind, rel(p), sanitize_id(p.name), "ignored", reason))
    return entries


def _dig(d: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        if not isinstance(d, dict) or part not in d:
            return None
        d = d[part]
    return d


def read_sidecar_for_grouping(entry: Entry, root: str | Path) -> dict | None:
    """The sidecar of a log as parsed YAML (not validated), or ``None`` whatever goes wrong.

    Bounded like the ingest's own parse (size, depth, aliases); any exception puts the log in no
    group, and its ingest job then rejects it with the reason.
    """
    if not entry.sidecar:
        return None
    try:
        from fwav_ident.io.sidecar import parse_bounded

        side = parse_bounded(Path(root) / entry.sidecar)
    except Exception:  # noqa: BLE001 - parse time must survive any file
        return None
    return side if isinstance(side, dict) else None


#: Longest group value taken from a sidecar or the defaults (a longer one puts the log in no group).
MAX_GROUP_CHARS = 200


def _found(side: dict | None, key: str) -> list[str] | None:
    """What a parsed sidecar holds at a grouping key: ``None`` when it is absent (the config
    default applies), ``[text]`` for a value that can name a group, ``[]`` for one that cannot
    (a mapping, a list, an empty or over-long text: the log is then in no group)."""
    value = _dig(side, key) if isinstance(side, dict) else None
    if value is None:
        return None
    return _as_text(value)


def _as_text(value: Any) -> list[str]:
    if isinstance(value, (dict, list)):
        return []
    try:
        text = str(value)
    except Exception:  # noqa: BLE001
        return []
    return [text] if text.strip() != "" and len(text) <= MAX_GROUP_CHARS else []


def _group_of(found: list[str] | None, defaults: dict | None, key: str) -> str | None:
    if found is None:
        value = _dig(defaults or {}, key)
        found = None if value is None else _as_text(value)
    return sanitize_group(found[0]) if found else None


def read_group(entry: Entry, root: str | Path, defaults: dict | None, key: str,
               side: dict | None | bool = False) -> str | None:
    """The sanitised group id a log belongs to (``servo.model``, ``battery.type``, ``load.name``).

    Reads the sidecar (falling back to the config defaults) without validating it: an invalid
    sidecar rejects the log at ingest, and the group fit then leaves it out. ``None`` when the
    group cannot be read. ``side``: the already parsed sidecar (``False``: read it here).
    """
    if side is False:
        side = read_sidecar_for_grouping(entry, root)
    return _group_of(_found(side, key), defaults, key)


#: Format of the grouping cache (a cache of another version is ignored).
CACHE_VERSION = 1
#: A cache file larger than this is ignored (it holds a few short strings per sidecar).
MAX_CACHE_BYTES = 64 * 1024 * 1024


def _stamp(path: Path) -> list[int] | None:
    """Size, modification and change times [ns] and inode of a file: its cache key."""
    try:
        st = path.stat()
    except OSError:
        return None
    return [st.st_size, st.st_mtime_ns, st.st_ctime_ns, st.st_ino]


def _read_cache(path: Path | None) -> dict:
    if path is None:
        return {}
    try:
        if path.stat().st_size > MAX_CACHE_BYTES:
            return {}
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    if not isinstance(data, dict) or data.get("version") != CACHE_VERSION:
        return {}
    sidecars = data.get("sidecars")
    return sidecars if isinstance(sidecars, dict) else {}


def _write_cache(path: Path, sidecars: dict) -> None:
    from fwav_ident.atomic import write_text

    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text(path, json.dumps({"version": CACHE_VERSION, "sidecars": sidecars},
                                    sort_keys=True))
    except OSError:  # a read-only working directory: the next run parses again
        pass


def groups(entries: list[Entry], root: str | Path, defaults: dict | None,
           cache: str | Path | None = None) -> dict[str, dict[str, list[str]]]:
    """``{model: {group: [run_id, ...]}}`` over the logs of each model's kind.

    Covers the models of ``MODELS`` and of ``OWN_RULE_MODELS`` (the wing, grouped by ``wing.name``).
    Each sidecar is parsed at most once per call. ``cache``: a JSON file (the workflow's is under
    ``.snakemake/``, never under ``raw_data/``) keeping, per sidecar, the values of its grouping
    keys with the sidecar's size, modification and change times and inode; a sidecar whose stamp
    is unchanged is not parsed again. The cache holds only what the sidecar said, so the config
    defaults apply afresh on every call; an unreadable, foreign or stale cache is ignored.
    """
    keys_of: dict[str, list[str]] = defaultdict(list)
    for _model, (kind, key, _form) in {**MODELS, **OWN_RULE_MODELS}.items():
        keys_of[kind].append(key)
    cache_path = Path(cache) if cache is not None else None
    old = _read_cache(cache_path)
    new: dict[str, dict] = {}
    found: dict[str, dict[str, list[str] | None]] = {}
    for e in entries:
        if not e.is_log or e.kind not in keys_of or e.path in found:
            continue
        keys = keys_of[e.kind]
        if not e.sidecar:
            found[e.path] = dict.fromkeys(keys)
            continue
        stamp = _stamp(Path(root) / e.sidecar)
        hit = old.get(e.sidecar)
        if (stamp is not None and isinstance(hit, dict) and hit.get("stamp") == stamp
                and isinstance(hit.get("keys"), dict)
                and all(k in hit["keys"] and _valid_found(hit["keys"][k]) for k in keys)):
            values = {k: hit["keys"][k] for k in keys}
        else:
            side = read_sidecar_for_grouping(e, root)
            values = {k: _found(side, k) for k in keys}
        found[e.path] = values
        if stamp is not None:
            new[e.sidecar] = {"stamp": stamp, "keys": values}
    if cache_path is not None and new != old:
        _write_cache(cache_path, new)
    out: dict[str, dict[str, list[str]]] = {}
    for model, (kind, key, _form) in {**MODELS, **OWN_RULE_MODELS}.items():
        by_group: dict[str, list[str]] = defaultdict(list)
        for e in entries:
            if e.kind == kind and e.is_log:
                g = _group_of(found[e.path][key], (defaults or {}).get(kind), key)
                if g is not None:
                    by_group[g].append(e.run_id)
        out[model] = dict(sorted(by_group.items()))
    return out


def _valid_found(value: Any) -> bool:
    """A cached value has the shape :func:`_found` gives (a cache file edited by hand is not
    trusted further than that)."""
    return value is None or (isinstance(value, list) and len(value) <= 1
                             and all(isinstance(v, str) and len(v) <= MAX_GROUP_CHARS
                                     for v in value))
